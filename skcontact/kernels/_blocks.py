"""Row-block execution of kernel matrices: joblib dispatch, memory bounds and streaming.

Kernel matrices are computed as independent *row-block tasks* (or column-block tasks) that
joblib dispatches to the active backend (``Parallel(prefer="threads")``: threads over the
compiled ``nogil`` loops by default, a ``dask.distributed`` cluster, loky or multiprocessing
workers inside a :func:`joblib.parallel_config` context). A task that runs in the calling
process (threads, or dask workers living in this process) writes its block straight into
the output array; a task that runs in another process *returns* its block, which the caller
places into the output as the results arrive. Either way every kernel value is produced by
the same compiled code, so results are bitwise identical for every backend, thread count
and tiling.

Memory bounds follow scikit-learn's ``working_memory`` setting
(:func:`sklearn.config_context`, 1024 MiB by default): ``transform`` works on row blocks
whose float64 temporaries stay below it, and :func:`iter_gram_blocks` streams kernel
matrices larger than memory block by block.
"""

from __future__ import annotations

import numbers
import os
import threading
import uuid

import numpy as np

__all__ = ["iter_gram_blocks"]

# Output arrays of the calls running in this process, for tasks that run here (see
# ``dispatch``). Tasks in other processes do not find their token and return their block.
_LOCAL_OUTPUTS = {}
_LOCAL_LOCK = threading.Lock()

# Upper bound on the bytes of one block returned by a task running in another process.
TASK_BYTES = 64 * 2**20


def working_memory_bytes():
    """scikit-learn's ``working_memory`` (MiB) in bytes, at least 1 MiB."""
    from sklearn import get_config

    return max(1, int(get_config()["working_memory"] * 2**20))


def rows_per_block(row_bytes, n_rows, *, memory=None):
    """Number of rows of ``row_bytes`` each that fit the working memory (1 to ``n_rows``)."""
    memory = working_memory_bytes() if memory is None else memory
    return int(min(max(n_rows, 1), max(1, memory // max(int(row_bytes), 1))))


def _run_task(func, token, pid, args):
    if pid == os.getpid():
        out = _LOCAL_OUTPUTS.get(token)
        if out is not None:
            func(out, *args)
            return None
    return func(None, *args)


def dispatch(func, arg_list, out, place, n_jobs):
    """Run ``func(out, *args)`` for every ``args`` of ``arg_list`` with joblib.

    ``func`` must be a module-level (picklable) function. Called with the output array it
    writes its part in place and returns None (threads, or workers in this process); called
    with ``None`` (a worker in another process) it returns its block, and
    ``place(out, result)`` is called here with it. Results are consumed as they arrive
    (``return_as="generator_unordered"`` where the backend supports it), so at most the
    blocks in flight are held besides ``out``.
    """
    from joblib import Parallel, delayed

    token = uuid.uuid4().hex
    pid = os.getpid()
    with _LOCAL_LOCK:
        _LOCAL_OUTPUTS[token] = out
    try:
        calls = [delayed(_run_task)(func, token, pid, tuple(args)) for args in arg_list]
        try:
            results = Parallel(n_jobs=n_jobs, prefer="threads", return_as="generator_unordered")(
                calls
            )
        except ValueError as exc:
            # Backends without result generators (multiprocessing) return a list.
            if "return_as" not in str(exc):
                raise
            results = Parallel(n_jobs=n_jobs, prefer="threads")(calls)
        for result in results:
            if result is not None:
                place(out, result)
    finally:
        with _LOCAL_LOCK:
            _LOCAL_OUTPUTS.pop(token, None)
    return out


def _streaming_clone(kernel, dtype):
    """A clone of ``kernel`` with its Gram cache off (and its ``dtype`` set, if it has one)."""
    from sklearn.base import clone

    kernel = clone(kernel)
    if hasattr(kernel, "get_params"):
        params = kernel.get_params(deep=True)
        new = {k: False for k, v in params.items() if k.split("__")[-1] == "cache" and v is True}
        if dtype is not None and "dtype" in params:
            # Kernels that cast per strip then hold one block in ``dtype`` only.
            new["dtype"] = dtype.type
        if new:
            kernel.set_params(**new)
    return kernel


def iter_gram_blocks(kernel, X, Y=None, *, block_rows=None, dtype=None):
    """Stream the kernel matrix ``K(X, Y)`` in row blocks (for matrices larger than memory).

    A clone of ``kernel`` (with its Gram cache switched off) is fitted on ``Y`` (``X`` when
    ``Y`` is None) and ``K(X[rows], Y)`` is yielded for consecutive row blocks, so only one
    block is held at a time. Each block equals the corresponding rows of
    ``kernel.fit(Y).transform(X)`` (bit for bit for the kernels of :mod:`skcontact.kernels`);
    write them to a memory map, HDF5 or zarr array, or reduce them on the fly.

    For ``Y=None`` every row block holds full rows of the symmetric Gram matrix, so each
    off-diagonal pair is evaluated twice (once per triangle); ``fit_transform`` computes the
    upper triangle only when the matrix fits in memory.

    Parameters
    ----------
    kernel : kernel transformer
        An estimator with ``fit(X)`` and ``transform(X)`` returning ``K(X, X_fit)``, e.g.
        :class:`~skcontact.kernels.BhattacharyyaKernel`; it is not modified. Its ``n_jobs``
        and the active :func:`joblib.parallel_config` apply within each block.
    X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
        Row sets.
    Y : same types as X, default=None
        Column sets; ``None`` means ``X``.
    block_rows : int, default=None
        Rows per block. ``None`` chooses blocks of about scikit-learn's ``working_memory``
        (:func:`sklearn.config_context`; 1024 MiB by default) in float64.
    dtype : {None, numpy.float32, numpy.float64}, default=None
        Output dtype of the blocks; ``None`` keeps the kernel's (float64 unless its
        ``dtype`` parameter says otherwise). Values are computed in float64 and cast.

    Yields
    ------
    rows : slice
        The rows ``X[rows]`` of the block.
    block : ndarray of shape (rows.stop - rows.start, n_samples_Y)
        ``K(X[rows], Y)``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernels import iter_gram_blocks
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(4, 3)) for _ in range(10)]
    >>> K = np.empty((10, 10), dtype=np.float32)
    >>> for rows, block in iter_gram_blocks(BhattacharyyaKernel(sigma_p=1.0), X, block_rows=4,
    ...                                     dtype=np.float32):
    ...     K[rows] = block
    >>> bool(np.array_equal(K, BhattacharyyaKernel(sigma_p=1.0).fit_transform(X).astype(np.float32)))
    True
    """
    from .._contact_sets import check_contact_sets

    X = check_contact_sets(X)
    Y = X if Y is None else check_contact_sets(Y, n_features=X.n_features, name="Y")
    if block_rows is not None and (
        isinstance(block_rows, bool) or not isinstance(block_rows, numbers.Integral)
    ):
        raise TypeError(f"block_rows must be a positive integer or None, got {block_rows!r}.")
    if block_rows is not None and block_rows < 1:
        raise ValueError(f"block_rows must be a positive integer or None, got {block_rows}.")
    if dtype is not None:
        try:
            resolved = np.dtype(dtype)
        except TypeError:
            resolved = None
        if resolved is None or resolved.name not in ("float64", "float32"):
            raise ValueError(f"dtype must be float32, float64 or None, got {dtype!r}.")
        dtype = resolved
    fitted = _streaming_clone(kernel, dtype).fit(Y)
    n = len(X)
    if block_rows is None:
        block_rows = rows_per_block(8 * max(len(Y), 1), n)
    for r0 in range(0, n, block_rows):
        r1 = min(r0 + block_rows, n)
        block = np.asarray(fitted.transform(X.take(np.arange(r0, r1))))
        if dtype is not None and block.dtype != dtype:
            block = block.astype(dtype)
        yield slice(r0, r1), block
