"""The one helper that imports optional dependencies (extras) with a clear message."""

from __future__ import annotations

import importlib
import importlib.util

__all__ = ["import_optional", "is_available"]


def import_optional(name, *, extra, purpose, package=None):
    """Import an optional dependency, or raise an ImportError that says what to install.

    Parameters
    ----------
    name : str
        Module to import, e.g. ``"matplotlib.pyplot"`` or ``"mujoco"``.
    extra : str
        The skcontact extra that installs it, e.g. ``"plot"``.
    purpose : str
        What needs it, as the start of a sentence, e.g. ``"Plotting"``.
    package : str, optional
        The name to ``pip install`` when it differs from the top-level module name
        (``"dm-control"`` for ``dm_control``).

    Returns
    -------
    module : module
        The imported module.

    Raises
    ------
    ImportError
        When the module cannot be imported; the message names the extra and the package.

    Examples
    --------
    >>> from skcontact._optional import import_optional
    >>> import_optional("math", extra="none", purpose="Arithmetic").sqrt(4.0)
    2.0
    """
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        top = name.split(".", 1)[0]
        pip_name = package or top
        raise ImportError(
            f"{purpose} requires the optional package {pip_name!r}: "
            f'pip install "skcontact[{extra}]" (or pip install {pip_name}).'
        ) from exc


def is_available(name):
    """Whether an optional module can be imported, without importing it.

    Parameters
    ----------
    name : str
        Top-level module name, e.g. ``"matplotlib"``.

    Returns
    -------
    available : bool
        True when the module is installed.
    """
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False
