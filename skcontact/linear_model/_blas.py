"""One process-wide "one BLAS thread" section for the many small Newton systems of KLR.

The BLAS thread count is a process-wide setting, so it is controlled in one place, by a
reference-counted context safe to enter from several threads at once.
"""

import contextlib
import threading

__all__ = ["small_problem_blas_limit"]

# Below this many training samples the Newton systems are too small for a multithreaded BLAS
# to help, and on a busy machine its threads slow each factorisation down by up to 10x (the
# paper's protocol fits ~10^5 such models); they are solved on one BLAS thread.
_SINGLE_THREAD_BLAS_BELOW = 512


class _OneBlasThread:
    """Reference-counted "one BLAS thread" section, safe when entered from several threads.

    The BLAS thread count is process-wide: the first thread to enter limits it, the last one
    to leave restores the previous setting (a plain ``threadpoolctl`` context per thread could
    restore the limit in the wrong order and leave BLAS single-threaded for good). The last
    thread to leave is often not the first one that entered, but ``threadpoolctl`` lets only
    one "controlling" thread change OpenBLAS's shared pool and silently ignores the others;
    so the section hands that control back after every change. It talks to the libraries'
    controllers directly (a few C calls per fit instead of building a limiter).
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._depth = 0
        self._saved = ()
        self._libs = None  # found on first use (inspecting the loaded libraries is slow)
        self._release = None

    def _set(self, counts):
        """Set every BLAS library's thread count (None: leave it) from whichever thread."""
        self._release()
        try:
            for lib, n_threads in zip(self._libs, counts):
                if n_threads is not None and lib.get_num_threads() != n_threads:
                    lib.set_num_threads(n_threads)
        finally:
            self._release()

    def __enter__(self):
        with self._lock:
            if self._depth == 0:
                if self._libs is None:
                    import threadpoolctl

                    controller = threadpoolctl.ThreadpoolController()
                    self._libs = controller.select(user_api="blas").lib_controllers
                    clear = getattr(
                        getattr(threadpoolctl, "OpenBLASController", None),
                        "clear_controlling_thread",
                        None,
                    )
                    # (threadpoolctl < 3.6 has no controlling thread: nothing to release)
                    self._release = (lambda: clear(force=True)) if clear else (lambda: None)
                self._saved = tuple(lib.get_num_threads() for lib in self._libs)
                self._set([1] * len(self._libs))
            self._depth += 1
        return self

    def __exit__(self, *exc):
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self._set(self._saved)
        return False


_ONE_BLAS_THREAD = _OneBlasThread()


def small_problem_blas_limit(n):
    """Context limiting BLAS to one thread for small Newton systems (no-op otherwise)."""
    if n >= _SINGLE_THREAD_BLAS_BELOW:
        return contextlib.nullcontext()
    return _ONE_BLAS_THREAD
