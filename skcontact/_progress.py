"""Progress reporting for long-running protocols: what is running, how far it has got.

* On a terminal, a ``tqdm`` bar (``tqdm`` is an optional extra, ``pip install
  skcontact[progress]``) whose label names the experiment and method and whose postfix names
  the current step (training size, fold, resample).
* Elsewhere (output piped or redirected: CI logs, ``nohup``, notebooks), with
  ``progress=True``: a plain log line about every 10 s, and one when the work is done.

Labels come from :func:`progress_label` blocks (e.g. ``with progress_label("stacking",
"ISO"):``), so the protocols need no extra parameter to say what they are part of.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys
import time

from ._optional import is_available

__all__ = ["make_progress", "progress_label"]

#: Seconds between two log lines when the output is not a terminal.
LOG_INTERVAL = 10.0

_LABELS = contextvars.ContextVar("skcontact_progress_labels", default=())


@contextlib.contextmanager
def progress_label(*parts):
    """Name the work done inside the block in every progress report made in it.

    Parameters
    ----------
    *parts : str
        Labels appended to the enclosing ones (experiment, then method, ...).

    Examples
    --------
    >>> from skcontact._progress import make_progress, progress_label
    >>> with progress_label("stacking", "ISO"):
    ...     make_progress(False, 3, desc="learning curve").desc
    'stacking | ISO | learning curve'
    """
    token = _LABELS.set((*_LABELS.get(), *(str(p) for p in parts)))
    try:
        yield
    finally:
        _LABELS.reset(token)


def _labelled(desc):
    return " | ".join([*_LABELS.get(), desc])


class _Silent:
    """Progress reporter that does nothing."""

    def __init__(self, desc=""):
        self.desc = desc

    def describe(self, text):
        pass

    def update(self, n=1):
        pass

    def close(self):
        pass


class _Callback(_Silent):
    """Progress reporter that calls ``func(n_done, total)`` after every update."""

    def __init__(self, func, total, desc=""):
        super().__init__(desc)
        self.func = func
        self.total = total
        self.n = 0

    def update(self, n=1):
        self.n += n
        self.func(self.n, self.total)


class _LogProgress(_Silent):
    """Plain log lines on ``stream``: at most one per ``interval`` seconds, and one at the end.

    ``clock`` returns seconds (``time.monotonic`` by default; tests pass a fake one).
    """

    def __init__(self, total, desc, stream, *, clock=None, interval=LOG_INTERVAL):
        super().__init__(desc)
        self.total = total
        self.stream = stream
        self.clock = time.monotonic if clock is None else clock
        self.interval = interval
        self.n = 0
        self.detail = ""
        self._start = self.clock()
        self._last = self._start

    def describe(self, text):
        self.detail = str(text)

    def update(self, n=1):
        self.n += n
        now = self.clock()
        done = self.total > 0 and self.n >= self.total
        if done or now - self._last >= self.interval:
            self._last = now
            self._write(now)

    def _write(self, now):
        percent = 100 * self.n // self.total if self.total > 0 else 100
        line = f"{self.desc}: {self.n}/{self.total} ({percent}%)"
        if self.detail:
            line += f" [{self.detail}]"
        line += f", {now - self._start:.0f} s"
        self.stream.write(line + "\n")
        self.stream.flush()


class _Bar(_Silent):
    """A ``tqdm`` bar whose postfix names the current step."""

    def __init__(self, total, desc, stream):
        super().__init__(desc)
        from tqdm.auto import tqdm

        self.bar = tqdm(total=total, desc=desc, file=stream)

    def describe(self, text):
        self.bar.set_postfix_str(str(text), refresh=False)

    def update(self, n=1):
        self.bar.update(n)

    def close(self):
        self.bar.close()


def _have_tqdm():
    return is_available("tqdm")


def _isatty(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def make_progress(progress, total, desc="progress", *, stream=None, clock=None):
    """Return a progress reporter with ``describe(text)``, ``update(n=1)`` and ``close()``.

    Parameters
    ----------
    progress : None, bool or callable
        ``None``: a ``tqdm`` bar if ``tqdm`` is installed and ``stream`` is a terminal,
        otherwise silent. ``True``: the bar on a terminal; otherwise (or without ``tqdm``)
        a plain log line about every 10 s and one when the work is done. ``False``: silent.
        A callable is called as ``progress(n_done, total)`` after each unit of work.
    total : int
        Number of units of work.
    desc : str, default="progress"
        What is being done; the enclosing :func:`progress_label` names are put before it.
    stream : file-like, default=None
        Where reports go; None means standard error.
    clock : callable, default=None
        Seconds for the log lines' spacing; None means :func:`time.monotonic`.

    Returns
    -------
    reporter : object
        Object with ``desc``, ``describe(text)`` (the current step, e.g. ``"size 30, fold
        2/5"``), ``update(n=1)`` and ``close()``.

    Examples
    --------
    >>> from skcontact._progress import make_progress
    >>> seen = []
    >>> bar = make_progress(lambda done, total: seen.append((done, total)), total=2)
    >>> bar.update(); bar.update(); bar.close()
    >>> seen
    [(1, 2), (2, 2)]
    """
    desc = _labelled(desc)
    stream = sys.stderr if stream is None else stream
    if progress is False:
        return _Silent(desc)
    if callable(progress) and not isinstance(progress, bool):
        return _Callback(progress, total, desc)
    if progress is None or progress is True:
        if _isatty(stream) and _have_tqdm():
            return _Bar(total, desc, stream)
        if progress is True:
            return _LogProgress(total, desc, stream, clock=clock)
        return _Silent(desc)
    raise TypeError(f"progress must be None, True, False or a callable, got {progress!r}.")
