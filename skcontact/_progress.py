"""Small progress reporting helper used by long-running protocols.

``tqdm`` is an optional extra (``pip install skcontact[progress]``); it is never required.
"""

import sys

__all__ = ["make_progress"]


class _Silent:
    """Progress reporter that does nothing."""

    def update(self, n=1):
        pass

    def close(self):
        pass


class _Callback:
    """Progress reporter that calls ``func(n_done, total)`` after every update."""

    def __init__(self, func, total):
        self.func = func
        self.total = total
        self.n = 0

    def update(self, n=1):
        self.n += n
        self.func(self.n, self.total)

    def close(self):
        pass


class _TextProgress:
    """Plain-text fallback that prints roughly every 10 % to ``stream``."""

    def __init__(self, total, desc, stream):
        self.total = total
        self.desc = desc
        self.stream = stream
        self.n = 0
        self._next = 0

    def update(self, n=1):
        self.n += n
        if self.total <= 0:
            return
        percent = 100 * self.n // self.total
        if percent >= self._next or self.n >= self.total:
            self.stream.write(f"{self.desc}: {self.n}/{self.total} ({percent}%)\n")
            self.stream.flush()
            self._next = (percent // 10 + 1) * 10

    def close(self):
        pass


def _tqdm():
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm


def _isatty(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def make_progress(progress, total, desc="progress"):
    """Return a progress reporter with ``update(n=1)`` and ``close()`` methods.

    Parameters
    ----------
    progress : None, bool or callable
        ``None``: a ``tqdm`` bar if ``tqdm`` is installed and standard error is a terminal,
        otherwise silent. ``True``: a ``tqdm`` bar if ``tqdm`` is installed, otherwise a
        plain-text line on standard error about every 10 %. ``False``: silent. A callable is
        called as ``progress(n_done, total)`` after each completed unit of work.
    total : int
        Number of units of work.
    desc : str, default="progress"
        Label shown next to the bar.

    Returns
    -------
    reporter : object
        Object with ``update(n=1)`` and ``close()``.

    Examples
    --------
    >>> from skcontact._progress import make_progress
    >>> seen = []
    >>> bar = make_progress(lambda done, total: seen.append((done, total)), total=2)
    >>> bar.update(); bar.update(); bar.close()
    >>> seen
    [(1, 2), (2, 2)]
    """
    if progress is None:
        tqdm = _tqdm()
        if tqdm is not None and _isatty(sys.stderr):
            return tqdm(total=total, desc=desc)
        return _Silent()
    if callable(progress) and not isinstance(progress, bool):
        return _Callback(progress, total)
    if progress is True:
        tqdm = _tqdm()
        if tqdm is not None:
            return tqdm(total=total, desc=desc)
        return _TextProgress(total, desc, sys.stderr)
    if progress is False:
        return _Silent()
    raise TypeError(f"progress must be None, True, False or a callable, got {progress!r}.")
