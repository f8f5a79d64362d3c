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
    restore the limit in the wrong order and leave BLAS single-threaded for good).
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._depth = 0
        self._context = None
        self._controller = None  # created on first use (inspecting the BLAS libraries is slow)

    def __enter__(self):
        with self._lock:
            if self._depth == 0:
                if self._controller is None:
                    from threadpoolctl import ThreadpoolController

                    self._controller = ThreadpoolController()
                self._context = self._controller.limit(limits=1, user_api="blas")
                self._context.__enter__()
            self._depth += 1
        return self

    def __exit__(self, *exc):
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                context, self._context = self._context, None
                context.__exit__(None, None, None)
        return False


_ONE_BLAS_THREAD = _OneBlasThread()


def small_problem_blas_limit(n):
    """Context limiting BLAS to one thread for small Newton systems (no-op otherwise)."""
    if n >= _SINGLE_THREAD_BLAS_BELOW:
        return contextlib.nullcontext()
    return _ONE_BLAS_THREAD
