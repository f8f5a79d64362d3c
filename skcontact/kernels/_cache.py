"""The kernels' view of the library's cache layer (:mod:`skcontact._cache`).

The Gram-matrix cache, the derived-roots cache and the per-dataset set statistics live in
the layer-0 module :mod:`skcontact._cache`, behind one :func:`clear_cache` /
:func:`set_cache_limit` / :func:`cache_info` API; the names are re-exported here (and by
:mod:`skcontact.kernels`) so that existing imports keep working.
"""

from __future__ import annotations

from .._cache import (
    DEFAULT_CACHE_BYTES,
    GRAM_CACHE,
    SET_STATISTICS,
    GramCache,
    cache_info,
    clear_cache,
    set_cache_limit,
)

__all__ = [
    "DEFAULT_CACHE_BYTES",
    "GRAM_CACHE",
    "SET_STATISTICS",
    "GramCache",
    "cache_info",
    "clear_cache",
    "set_cache_limit",
]
