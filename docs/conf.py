"""Sphinx configuration of the skcontact documentation.

Build (warnings are errors, the example gallery is executed)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Set ``SKCONTACT_DOCS_NO_GALLERY=1`` to skip executing the examples (the gallery pages are
then built from the scripts' text only), e.g. while editing the user guide, and
``SKCONTACT_DOCS_MATHJAX`` to load MathJax from a local file instead of its CDN.
"""

import os
import re
import sys
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

import skcontact  # noqa: E402

# -- project -------------------------------------------------------------------------------
project = "skcontact"
author = "skcontact developers"
copyright = "skcontact developers, BSD 3-Clause"
release = skcontact.__version__
version = re.sub(r"(\d+\.\d+)\..*", r"\1", release)

# -- general -------------------------------------------------------------------------------
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints"]
# ``code`` in reST is rendered as inline code, like in the docstrings.
default_role = "literal"
pygments_style = "sphinx"

# -- autodoc / autosummary / numpydoc ------------------------------------------------------
autosummary_generate = True
autodoc_default_options = {"members": False, "inherited-members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
# Docstrings cite scikit-learn, NumPy and SciPy objects that cannot be linked without
# intersphinx (the build has no network); leave unresolved references as plain text.
nitpicky = False

# MathJax is loaded from its CDN by default. For reading the pages offline, point
# SKCONTACT_DOCS_MATHJAX at a local copy, e.g. Debian's libjs-mathjax:
# SKCONTACT_DOCS_MATHJAX="file:///usr/share/javascript/mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML"
if os.environ.get("SKCONTACT_DOCS_MATHJAX"):
    mathjax_path = os.environ["SKCONTACT_DOCS_MATHJAX"]

# -- sphinx-gallery ------------------------------------------------------------------------
_run_gallery = os.environ.get("SKCONTACT_DOCS_NO_GALLERY", "") in ("", "0")
os.environ.setdefault("SKCONTACT_DOCS_QUICK", "1")

sphinx_gallery_conf = {
    "examples_dirs": [str(ROOT / "examples")],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"__init__\.py",
    "plot_gallery": "True" if _run_gallery else "False",
    "download_all_examples": False,
    "within_subsection_order": "FileNameSortKey",
    "doc_module": ("skcontact",),
    "backreferences_dir": str(HERE / "gen_modules" / "backreferences"),
    "reference_url": {"skcontact": None},
    "remove_config_comments": True,
    "show_memory": False,
    "matplotlib_animations": False,
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
}

# matplotlib must not try to open windows while the gallery runs.
os.environ.setdefault("MPLBACKEND", "Agg")
warnings.filterwarnings(
    "ignore",
    category=UserWarning,
    message="Matplotlib is currently using agg, which is a non-GUI backend",
)

# -- HTML ------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"skcontact {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_show_sourcelink = False
html_theme_options = {
    "logo": {"text": "skcontact"},
    "navbar_align": "left",
    "header_links_before_dropdown": 5,
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"index": [], "auto_examples/index": []}
html_context = {"default_mode": "light"}


# -- completeness check of the API reference -----------------------------------------------
#: Modules whose ``__all__`` must be documented in ``api.rst``.
PUBLIC_MODULES = (
    "skcontact",
    "skcontact.kernels",
    "skcontact.datasets",
    "skcontact.model_selection",
    "skcontact.plotting",
    "skcontact.utils",
    "skcontact.io",
    "skcontact.frames",
    "skcontact.extraction",
    "skcontact.linear_model",
    "skcontact.pipeline",
    "skcontact.cluster",
    "skcontact.kernel_approximation",
    "skcontact.gaussian_process",
    "skcontact.placement",
)


def public_names():
    """Return ``{module: [names in __all__]}`` for the public modules that exist."""
    import importlib

    out = {}
    for modname in PUBLIC_MODULES:
        try:
            module = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name == modname:
                continue
            raise
        out[modname] = [n for n in getattr(module, "__all__", []) if not n.startswith("_")]
    return out


def _documented_names(api_text):
    """Fully qualified names listed in autosummary blocks of ``api.rst``."""
    names, current = set(), None
    for line in api_text.splitlines():
        stripped = line.strip()
        m = re.match(r"\.\. (?:currentmodule|module|py:module|py:currentmodule):: (\S+)", stripped)
        if m:
            current = m.group(1)
            continue
        if not stripped or stripped.startswith((".. ", ":")) or line[:1] not in (" ", "\t"):
            continue
        if re.fullmatch(r"[A-Za-z_][\w.]*", stripped) and current is not None:
            names.add(f"{current}.{stripped}")
    return names


def _resolve(qualname):
    """The object a dotted name refers to (None if it cannot be imported)."""
    import importlib

    parts = qualname.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def check_api_reference(app):
    """Warn (an error under ``-W``) for every public name missing from ``api.rst``."""
    from sphinx.util import logging

    logger = logging.getLogger("skcontact.api")
    documented = _documented_names((HERE / "api.rst").read_text(encoding="utf-8"))
    documented_ids = {id(obj) for obj in map(_resolve, documented) if obj is not None}
    for modname, names in public_names().items():
        for name in names:
            qual = f"{modname}.{name}"
            obj = _resolve(qual)
            if qual in documented:
                continue
            if obj is not None and not isinstance(obj, (str, int, float, tuple, dict)):
                # Re-exports (skcontact.frames.ContactFrameAligner is skcontact.ContactFrameAligner)
                # count as documented once one of their names is.
                if id(obj) in documented_ids:
                    continue
            logger.warning("public name %s is not listed in docs/api.rst", qual, type="skcontact")


_PARAM_LINE = re.compile(r"^(\s*[\w*][\w, *]* : )(.+)$")
_TRAILING_UNDERSCORE = re.compile(r"(?<![`\w])([A-Za-z]\w*_)(?![`\w])")


def quote_fitted_names_in_types(app, what, name, obj, options, lines):
    """Quote fitted-attribute names in numpydoc type specs, e.g. ``(n_features_in_,)``.

    In reST a bare word ending in ``_`` is a hyperlink reference, so a type such as
    ``ndarray of shape (n_features_in_,)`` would be an "Unknown target name" error. This runs
    before numpydoc parses the docstring and only touches ``name : type`` lines.
    """
    for i, line in enumerate(lines):
        m = _PARAM_LINE.match(line)
        if m and "`" not in m.group(2):
            lines[i] = m.group(1) + _TRAILING_UNDERSCORE.sub(r"``\1``", m.group(2))


def setup(app):
    app.connect("builder-inited", check_api_reference)
    app.connect("autodoc-process-docstring", quote_fitted_names_in_types, priority=100)
    return {"parallel_read_safe": True}
