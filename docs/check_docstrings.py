"""Validate the numpydoc docstrings of every public name of skcontact.

Run from the repository root::

    python docs/check_docstrings.py            # all public names; exit status 1 on violations
    python docs/check_docstrings.py -v         # also list every object checked
    python docs/check_docstrings.py skcontact.kernels.BhattacharyyaKernel   # selected names

The public names are the ``__all__`` entries of the modules in :data:`PUBLIC_MODULES` (the
modules of the API reference, ``docs/api.rst``). For classes, their public methods and
properties defined in skcontact (not the ones inherited from scikit-learn) are checked too.
Each object is validated with :func:`numpydoc.validate.validate`; the checks in
:data:`CHECKS` are enforced (see :data:`numpydoc.validate.ERROR_MSGS` for all codes), the
Examples-section check ``EX01`` only for classes and functions, not for methods. A known,
deliberate exception is listed in :data:`IGNORE` with its reason.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import sys

from numpydoc.validate import validate

#: Modules whose ``__all__`` is public (same list as the completeness check in docs/conf.py).
PUBLIC_MODULES = (
    "skcontact",
    "skcontact.utils",
    "skcontact.io",
    "skcontact.extraction",
    "skcontact.frames",
    "skcontact.features",
    "skcontact.kernels",
    "skcontact.linear_model",
    "skcontact.cluster",
    "skcontact.kernel_approximation",
    "skcontact.classifier",
    "skcontact.pipeline",
    "skcontact.gaussian_process",
    "skcontact.placement",
    "skcontact.model_selection",
    "skcontact.datasets",
    "skcontact.plotting",
    "skcontact.cli",
)

#: Enforced numpydoc checks.
CHECKS = {
    "GL08": "the object has no docstring",
    "GL02": "closing quotes on their own line / opening line",
    "GL03": "double line break found",
    "SS01": "no summary line",
    "SS03": "summary does not end with a period",
    "SS06": "summary must fit on one line",
    "PR01": "a parameter of the signature is not documented",
    "PR02": "a documented parameter is not in the signature",
    "PR03": "parameters are documented in the wrong order",
    "PR07": "a parameter has no description",
    "PR10": "a parameter needs a space before the colon",
    "RT01": "no Returns section",
    "RT03": "a return value has no description",
    "YD01": "no Yields section",
    "EX01": "no Examples section (classes and functions only)",
}

#: Checks not applied to methods and properties.
NOT_FOR_MEMBERS = {"EX01"}

#: ``{qualified name: {code: reason}}`` of deliberate exceptions.
IGNORE: dict[str, dict[str, str]] = {}


def _public_objects():
    """Yield ``(qualified name, object, is_member)`` for every public object, without repeats."""
    seen = set()
    for modname in PUBLIC_MODULES:
        try:
            module = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name == modname:
                continue
            raise
        names = getattr(module, "__all__", None)
        if names is None:  # no __all__: the public functions and classes defined in the module
            names = [
                n
                for n, v in vars(module).items()
                if not n.startswith("_") and getattr(v, "__module__", None) == modname
            ]
        for name in names:
            if name.startswith("_"):
                continue
            obj = getattr(module, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj) or callable(obj)):
                continue  # constants are documented in api.rst, not by docstrings
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            qual = f"{getattr(obj, '__module__', modname)}.{getattr(obj, '__qualname__', name)}"
            yield qual, obj, False
            if inspect.isclass(obj):
                yield from _members(obj, qual)


def _members(cls, qual):
    """Public methods and properties of ``cls`` defined in skcontact (not inherited)."""
    for klass in cls.__mro__:
        if not klass.__module__.startswith("skcontact"):
            continue
        for name, member in vars(klass).items():
            if name.startswith("_"):
                continue
            if isinstance(member, (staticmethod, classmethod)):
                member = member.__func__
            if not (inspect.isfunction(member) or isinstance(member, property)):
                continue
            if klass is not cls and name in vars(cls):
                continue
            yield f"{qual}.{name}", member, True


def _is_member(qualname):
    """Whether a dotted name refers to an attribute of a class."""
    parent, _, _ = qualname.rpartition(".")
    parts = parent.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr, None)
        return inspect.isclass(obj)
    return False


def check(name, is_member):
    """Return the list of ``(code, message)`` violations of one object."""
    result = validate(name)
    skip = IGNORE.get(name, {})
    out = []
    for code, message in result["errors"]:
        if code not in CHECKS or code in skip:
            continue
        if is_member and code in NOT_FOR_MEMBERS:
            continue
        out.append((code, message))
    return out


def main(argv=None):
    """Validate docstrings and print the violations.

    Parameters
    ----------
    argv : list of str, default=None
        Command-line arguments (defaults to ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when every checked docstring passes, 1 otherwise.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="qualified names to check (default: all)")
    parser.add_argument("-v", "--verbose", action="store_true", help="list every object")
    args = parser.parse_args(argv)

    if args.names:
        targets = [(n, None, _is_member(n)) for n in args.names]
    else:
        targets = list(_public_objects())
    n_bad = 0
    for qual, _obj, is_member in targets:
        try:
            errors = check(qual, is_member)
        except Exception as exc:  # an object numpydoc cannot import or parse is a violation
            errors = [("ERR", f"could not validate: {type(exc).__name__}: {exc}")]
        if errors:
            n_bad += len(errors)
            for code, message in errors:
                print(f"{qual}: {code} {message}")
        elif args.verbose:
            print(f"{qual}: ok")
    print(
        f"checked {len(targets)} objects with {len(CHECKS)} numpydoc checks "
        f"({', '.join(sorted(CHECKS))}): {n_bad} violation(s)",
        file=sys.stderr,
    )
    return 1 if n_bad else 0


if __name__ == "__main__":
    sys.exit(main())
