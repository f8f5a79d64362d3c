"""Contact extraction from tactile arrays and from pairs of point-cloud models.

Section 2.1 of Kroemer et al. (2018). Both extractors return world-frame (or hand-frame)
:class:`~skcontact.ContactSets` of positions and normals (``d = 6``), ready for
:class:`~skcontact.ContactFrameAligner`.

- :class:`TactileContactExtractor` keeps the taxels whose reading reaches a threshold.
- :class:`PointCloudContactExtractor` classifies the points of a primary object's cloud as in
  contact with a secondary object, using a logistic regression over two proximity features
  (:func:`proximity_features`).
- :func:`estimate_normals` gives point clouds their surface normals (local PCA).
"""

from __future__ import annotations

import itertools
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import joblib
import numpy as np
from joblib import Parallel, delayed
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context, clone
from sklearn.linear_model import LogisticRegression
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions, validate_params
from sklearn.utils.validation import check_is_fitted

from ._contact_sets import check_contact_sets
from ._estimator import CachedParamNamesMixin
from ._geometry import _check_unit_directions, _unit, check_cloud
from ._normals import estimate_normals

__all__ = [
    "PointCloudContactExtractor",
    "Scene",
    "TactileContactExtractor",
    "estimate_normals",
    "label_points_by_distance",
    "proximity_features",
]

_GRAVITY = np.array([0.0, 0.0, -1.0])
_N_TAXEL_FEATURES = 7


# ============================================================================ tactile


class TactileContactExtractor(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Contacts from tactile sensor arrays: the taxels whose reading reaches a threshold.

    **Input convention.** Each sample is the full taxel array of one interaction as an
    ``(n_taxels, 7)`` array, one row per taxel: position ``(x, y, z)``, unit surface normal
    ``(u_x, u_y, u_z)`` (both from the forward kinematics, in the world or hand frame) and the
    sensor reading ``s`` (zeroed before the interaction). The arrays are passed as a
    :class:`~skcontact.ContactSets` with ``d = 7`` (its metadata, e.g. a palm pose, passes
    through to the output), a list of ``(n_taxels, 7)`` arrays, or an ``(n, n_taxels, 7)``
    array; samples may have different numbers of taxels.

    **Output.** The contact set of sample ``i`` holds the taxels with ``s >= threshold``
    (Section 2.1 of Kroemer et al., 2018, with ``tau = 15``) as ``(n_i, 6)`` rows: position
    followed by

    - ``representation="normal"``: the unit normal;
    - ``representation="force"``: the normal scaled by the standardised reading
      ``s' = (s - median_) / scale_ + 1`` (Section 3.1.3: "scaled by the inverse of their
      standard deviation and offset to get a median value of one"). ``median_`` and
      ``scale_`` are the median and (population) standard deviation of the readings of all
      contact taxels in the training data. A reading far below the median can give
      ``s' <= 0``, i.e. a force vector pointing along ``-u``; this is the paper's mapping, kept
      as is.

    Parameters
    ----------
    threshold : float, default=15.0
        Contact threshold ``tau`` on the sensor reading (inclusive).
    representation : {"normal", "force"}, default="normal"
        Whether contacts carry unit normals or normals scaled by the standardised reading.

    Attributes
    ----------
    reading_median_ : float
        Median reading of the contact taxels seen in :meth:`fit` (NaN if there were none,
        which is only allowed with ``representation="normal"``).
    reading_scale_ : float
        Their standard deviation (``ddof=0``); 1.0 when it is zero (a single contact taxel or
        equal readings), NaN if there were no contact taxels.
    n_contact_features_ : int
        Always 7 (features per taxel of the input; the output has 6). There is no
        ``n_features_in_``: the input is sets of taxels, not a 2-D array.

    See Also
    --------
    ContactFrameAligner : Expresses the contacts in an interaction frame (e.g. the palm).

    Notes
    -----
    Normals of contact taxels that are not unit length are renormalised with a warning; a zero
    normal raises. The output keeps the input's provenance (:meth:`ContactSets.map`, tagged by
    the parameters and, for ``"force"``, the fitted statistics).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.extraction import TactileContactExtractor
    >>> taxels = np.array([[0.0, 0, 0, 0, 0, 1, 20.0],
    ...                    [0.1, 0, 0, 0, 0, 1, 3.0],
    ...                    [0.2, 0, 0, 0, 0, 1, 40.0]])
    >>> Xt = TactileContactExtractor(threshold=15).fit_transform([taxels])
    >>> Xt[0][:, 0]
    array([0. , 0.2])
    >>> ext = TactileContactExtractor(representation="force").fit([taxels])
    >>> ext.reading_median_, ext.reading_scale_
    (30.0, 10.0)
    >>> ext.transform([taxels])[0][:, 5]
    array([0., 2.])
    """

    _parameter_constraints: ClassVar[dict] = {
        "threshold": [Interval(numbers.Real, None, None, closed="neither")],
        "representation": [StrOptions({"normal", "force"})],
    }

    def __init__(self, threshold=15.0, representation="normal"):
        self.threshold = threshold
        self.representation = representation

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        return tags

    def _validate(self, X):
        X = check_contact_sets(X)
        if len(X) == 0 and X.n_features != _N_TAXEL_FEATURES:
            # No sample at all ([] or an empty array): an empty dataset of taxel arrays.
            X = X.derive(np.empty((0, _N_TAXEL_FEATURES)), tag="TactileContactExtractor:input")
        if X.n_features != _N_TAXEL_FEATURES:
            raise ValueError(
                f"Taxel arrays must have {_N_TAXEL_FEATURES} columns (x, y, z, u_x, u_y, u_z, "
                f"reading), got {X.n_features}."
            )
        contact = X.points[:, 6] >= self.threshold
        if np.any(contact):
            sample = np.repeat(np.arange(len(X)), X.counts)
            for i in np.unique(sample[contact]):
                a, b = X.offsets[i], X.offsets[i + 1]
                rows = np.flatnonzero(contact[a:b])
                _check_unit_directions(X.points[a:b][rows, 3:6], "contact taxel", sample=int(i))
        return X, contact

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Learn the reading statistics of the contact taxels.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_taxels, 7) or ndarray (n, n_taxels, 7)
            Taxel arrays, see the class docstring.
        y : None
            Ignored.

        Returns
        -------
        self : TactileContactExtractor
            The fitted extractor.
        """
        X, contact = self._validate(X)
        readings = X.points[contact, 6]
        if readings.size == 0:
            if self.representation == "force":
                raise ValueError(
                    f"No taxel reading reaches threshold={self.threshold} in the training data; "
                    "the force representation needs contact readings to standardise."
                )
            median, scale = np.nan, np.nan
        else:
            median = float(np.median(readings))
            scale = float(np.std(readings))
            if not scale > 0:
                scale = 1.0
        self.reading_median_ = median
        self.reading_scale_ = scale
        self.n_contact_features_ = _N_TAXEL_FEATURES
        return self

    def transform(self, X):
        """Extract the contact sets.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_taxels, 7) or ndarray (n, n_taxels, 7)
            Taxel arrays, see the class docstring.

        Returns
        -------
        ContactSets
            ``(n_i, 6)`` contacts per sample (possibly empty), metadata passed through,
            provenance-linked to ``X``.
        """
        check_is_fitted(self)
        self._validate_params()
        X, _ = self._validate(X)
        if len(X) == 0:
            return X.derive(np.empty((0, 6)), tag="TactileContactExtractor:empty")
        force = self.representation == "force"
        stats = (self.reading_median_, self.reading_scale_) if force else None
        tag = "TactileContactExtractor:" + joblib.hash((self.get_params(), stats))
        threshold = float(self.threshold)

        def extract(sets):
            pts = sets.points
            keep = pts[:, 6] >= threshold
            sample = np.repeat(np.arange(len(sets)), sets.counts)
            counts = np.bincount(sample[keep], minlength=len(sets))
            offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
            normals = _unit(pts[keep, 3:6])
            if force:
                scaled = (pts[keep, 6] - stats[0]) / stats[1] + 1.0
                normals = normals * scaled[:, None]
            return np.hstack([pts[keep, :3], normals]), offsets, None

        return X.map(extract, tag=tag)


# ============================================================================ point clouds


@dataclass(eq=False)
class Scene:
    """One interaction scene: the primary object's point cloud and the secondary one's.

    Parameters
    ----------
    primary : array-like of shape (n_points, 6)
        Points of the object of interest: position and unit outward normal per row, world
        frame. Contacts are selected from these points.
    secondary : array-like of shape (m_points, 6)
        Points (and normals) of the object the primary one interacts with.
    origin : array-like of shape (3,), default=None
        Interaction-frame origin for this scene; None means the mean of the primary points.
    axis : array-like of shape (3,), default=None
        First interaction-frame axis; None means gravity ``(0, 0, -1)``.

    Notes
    -----
    Wherever a scene is expected, a mapping with the keys ``"primary"``, ``"secondary"`` and
    optionally ``"origin"``, ``"axis"``, or a ``(primary, secondary)`` tuple is accepted too.
    The input ``X`` of :class:`PointCloudContactExtractor` is a list of scenes.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.extraction import Scene
    >>> s = Scene(np.zeros((4, 6)), np.zeros((2, 6)), axis=[0, 0, -1])
    >>> s.primary.shape, s.origin
    ((4, 6), None)
    """

    primary: np.ndarray
    secondary: np.ndarray
    origin: np.ndarray | None = None
    axis: np.ndarray | None = None

    def __post_init__(self):
        self.primary = np.asarray(self.primary, dtype=np.float64)
        self.secondary = np.asarray(self.secondary, dtype=np.float64)
        if self.origin is not None:
            self.origin = np.asarray(self.origin, dtype=np.float64)
        if self.axis is not None:
            self.axis = np.asarray(self.axis, dtype=np.float64)


#: Largest extent (metres) of a scene's two clouds: squared distances between its points must
#: stay finite in the KD-tree's neighbour search (scipy raises "value of p too large" beyond).
_MAX_EXTENT = 1e150


def _check_extent(primary, secondary, i):
    pts = np.vstack([primary[:, :3], secondary[:, :3]])
    if pts.shape[0] == 0:
        return
    extent = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    if not extent <= _MAX_EXTENT:
        raise ValueError(
            f"Scene {i}: the primary and secondary clouds span {extent:.3g} m; distances beyond "
            f"{_MAX_EXTENT:.0e} overflow float64 in the neighbour search. Positions are in "
            "metres: rescale them (or drop far-away points)."
        )


def _check_scenes(X):
    if isinstance(X, Scene | Mapping) or not isinstance(X, Sequence) or isinstance(X, str):
        raise TypeError(
            "X must be a list of scenes (Scene objects, dicts with 'primary' and 'secondary', "
            f"or (primary, secondary) tuples); got {type(X).__name__}."
        )
    scenes = []
    for i, item in enumerate(X):
        if isinstance(item, Scene):
            parts = (item.primary, item.secondary, item.origin, item.axis)
        elif isinstance(item, Mapping):
            if "primary" not in item or "secondary" not in item:
                raise ValueError(
                    f"Scene {i}: a scene dict needs the keys 'primary' and 'secondary'."
                )
            parts = (item["primary"], item["secondary"], item.get("origin"), item.get("axis"))
        elif isinstance(item, tuple) and len(item) == 2:
            parts = (item[0], item[1], None, None)
        else:
            raise TypeError(
                f"Scene {i}: expected a Scene, a dict or a (primary, secondary) tuple, got "
                f"{type(item).__name__}."
            )
        primary = check_cloud(parts[0], i, "primary")
        secondary = check_cloud(parts[1], i, "secondary")
        _check_extent(primary, secondary, i)
        origin, axis = parts[2], parts[3]
        if origin is not None:
            origin = np.asarray(origin, dtype=np.float64)
            if origin.shape != (3,) or not np.all(np.isfinite(origin)):
                raise ValueError(f"Scene {i}: origin must be a finite (3,) array.")
        if axis is not None:
            axis = np.asarray(axis, dtype=np.float64)
            if axis.shape != (3,) or not np.all(np.isfinite(axis)) or not np.any(axis):
                raise ValueError(f"Scene {i}: axis must be a finite non-zero (3,) array.")
        scenes.append(Scene(primary, secondary, origin, axis))
    return scenes


def _features(primary, secondary, sigma, cutoff):
    n = primary.shape[0]
    out = np.zeros((n, 2))
    if n == 0 or secondary.shape[0] == 0:
        return out
    tree_p = cKDTree(primary[:, :3])
    tree_s = cKDTree(secondary[:, :3])
    pairs = tree_p.sparse_distance_matrix(tree_s, cutoff * sigma, output_type="ndarray")
    if pairs.size == 0:
        return out
    i, j, dist = pairs["i"], pairs["j"], pairs["v"]
    w = np.exp(-((dist / sigma) ** 2))
    dots = np.sum(primary[i, 3:] * secondary[j, 3:], axis=1)
    out[:, 0] = np.bincount(i, weights=w, minlength=n)
    out[:, 1] = np.bincount(i, weights=dots * w, minlength=n)
    return out


@validate_params(
    {
        "primary": ["array-like"],
        "secondary": ["array-like"],
        "sigma": [Interval(numbers.Real, 0, None, closed="neither")],
        "cutoff": [Interval(numbers.Real, 0, None, closed="neither")],
    },
    prefer_skip_nested_validation=True,
)
def proximity_features(primary, secondary, *, sigma=0.005, cutoff=4.0):
    r"""Proximity features of each primary point with respect to a secondary cloud.

    Section 2.1 of Kroemer et al. (2018):

    .. math::

        \phi_1(j) = \sum_k \exp(-\|p_j - p_k\|^2 / \sigma^2), \qquad
        \phi_2(j) = \sum_k (u_j^T u_k) \exp(-\|p_j - p_k\|^2 / \sigma^2),

    with ``j`` over the primary and ``k`` over the secondary points. The sums run over the
    secondary points within ``cutoff * sigma`` of ``p_j`` (found with a
    :class:`scipy.spatial.cKDTree`); every dropped term is smaller than
    ``exp(-cutoff**2)`` in magnitude (``1.1e-7`` for the default ``cutoff=4``), so each
    feature is off by less than ``m * exp(-cutoff**2)`` for ``m`` secondary points, and in
    practice by far less because the terms decay fast with distance.

    Parameters
    ----------
    primary : array-like of shape (n_points, 6)
        Primary points: positions and unit normals.
    secondary : array-like of shape (m_points, 6)
        Secondary points: positions and unit normals.
    sigma : float, default=0.005
        Length scale (metres; the paper's 0.5 cm).
    cutoff : float, default=4.0
        Neighbourhood radius in units of ``sigma``.

    Returns
    -------
    ndarray of shape (n_points, 2)
        ``[phi_1, phi_2]`` per primary point (zeros without neighbours). The bias feature
        ``phi_3 = 1`` is the classifier's intercept.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.extraction import proximity_features
    >>> up, down = [0, 0, 1], [0, 0, -1]
    >>> primary = np.array([[0, 0, 0.0, *down]])
    >>> secondary = np.array([[0, 0, -0.005, *up]])
    >>> np.round(proximity_features(primary, secondary, sigma=0.005), 4)
    array([[ 0.3679, -0.3679]])
    """
    primary = check_cloud(primary, 0, "primary")
    secondary = check_cloud(secondary, 0, "secondary")
    _check_extent(primary, secondary, 0)
    return _features(primary, secondary, float(sigma), float(cutoff))


def _parse_point_labels(y, scenes):
    """Return (scene_index, point_index, label) arrays of the labelled points."""
    n_points = [s.primary.shape[0] for s in scenes]
    if isinstance(y, np.ndarray) and y.ndim == 2:
        if y.shape[1] != 3:
            raise ValueError(
                "A 2-D array of point labels must hold (scene_index, point_index, label) rows, "
                f"got shape {y.shape}; pass per-scene labels as a list of 1-D arrays."
            )
        if y.size and not np.all(y == np.round(y)):
            raise ValueError("Label triples must be integers.")
        trip = y.astype(np.int64)
        si, pi, lab = trip[:, 0], trip[:, 1], trip[:, 2]
        for r in range(trip.shape[0]):
            if not 0 <= si[r] < len(scenes):
                raise ValueError(f"Label row {r}: scene index {si[r]} is out of range.")
            if not 0 <= pi[r] < n_points[si[r]]:
                raise ValueError(
                    f"Label row {r}: point index {pi[r]} is out of range for scene {si[r]} "
                    f"({n_points[si[r]]} primary points)."
                )
        if np.any((lab != 0) & (lab != 1)):
            raise ValueError("Label triples must have label 0 or 1.")
        return si, pi, lab
    if not isinstance(y, Sequence | np.ndarray) or isinstance(y, str):
        raise TypeError(
            "y must be a list with one label array per scene, or an (n_labels, 3) array of "
            f"(scene_index, point_index, label) rows; got {type(y).__name__}."
        )
    if len(y) != len(scenes):
        raise ValueError(f"y has label arrays for {len(y)} scenes, but X has {len(scenes)}.")
    si, pi, lab = [], [], []
    for i, labels in enumerate(y):
        labels = np.asarray(labels)
        if labels.shape != (n_points[i],):
            raise ValueError(
                f"Scene {i}: expected {n_points[i]} point labels (one per primary point), got "
                f"shape {labels.shape}."
            )
        if labels.size and not np.all(np.isin(labels, (-1, 0, 1))):
            raise ValueError(f"Scene {i}: point labels must be 1 (contact), 0 or -1 (unlabelled).")
        idx = np.flatnonzero(labels >= 0)
        si.append(np.full(idx.size, i, dtype=np.int64))
        pi.append(idx)
        lab.append(labels[idx].astype(np.int64))
    return np.concatenate(si), np.concatenate(pi), np.concatenate(lab)


def label_points_by_distance(X, threshold, *, n_per_class=None, random_state=None):
    """Label primary points as contacts by their distance to the secondary cloud.

    A point is a contact (1) if its distance to the nearest secondary point is at most
    ``threshold``, else 0. Meant for simulated scenes with known geometry, to train
    :class:`PointCloudContactExtractor`.

    Parameters
    ----------
    X : list of Scene
        The scenes (or scene dicts / ``(primary, secondary)`` tuples).
    threshold : float
        Contact distance (metres).
    n_per_class : int, default=None
        If given, keep at most this many randomly chosen points of each class over all
        scenes labelled and mark the others -1 (unlabelled), like the paper's ten hand-labelled
        points.
    random_state : int, RandomState instance or None, default=None
        Randomness of the subset when ``n_per_class`` is given.

    Returns
    -------
    list of ndarray of int64
        Per scene, one label per primary point: 1, 0 or -1 (the format of ``y`` in
        :meth:`PointCloudContactExtractor.fit`).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.extraction import label_points_by_distance
    >>> p = np.array([[0, 0, 0.0, 0, 0, -1], [0, 0, 0.1, 0, 0, 1]])
    >>> s = np.array([[0, 0, -0.001, 0, 0, 1]])
    >>> label_points_by_distance([(p, s)], threshold=0.002)[0]
    array([1, 0])
    """
    threshold = float(threshold)
    if not np.isfinite(threshold) or threshold < 0:
        raise ValueError(f"threshold must be a non-negative number, got {threshold!r}.")
    scenes = _check_scenes(X)
    labels = []
    for s in scenes:
        if s.secondary.shape[0] == 0 or s.primary.shape[0] == 0:
            labels.append(np.zeros(s.primary.shape[0], dtype=np.int64))
            continue
        dist, _ = cKDTree(s.secondary[:, :3]).query(s.primary[:, :3], k=1)
        labels.append((dist <= threshold).astype(np.int64))
    if n_per_class is not None:
        if (
            isinstance(n_per_class, bool)
            or not isinstance(n_per_class, numbers.Integral)
            or (n_per_class < 1)
        ):
            raise ValueError(f"n_per_class must be a positive integer, got {n_per_class!r}.")
        rng = check_random_state(random_state)
        flat = np.concatenate(labels) if labels else np.empty(0, dtype=np.int64)
        keep = np.zeros(flat.size, dtype=bool)
        for cls in (0, 1):
            idx = np.flatnonzero(flat == cls)
            keep[rng.choice(idx, size=min(n_per_class, idx.size), replace=False)] = True
        flat = np.where(keep, flat, -1)
        bounds = np.cumsum([0] + [lab.size for lab in labels])
        labels = [flat[a:b] for a, b in itertools.pairwise(bounds)]
    return labels


class PointCloudContactExtractor(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Contacts from point-cloud models: classify primary points as touching the secondary.

    Section 2.1 of Kroemer et al. (2018). Every primary point gets the two proximity features
    of :func:`proximity_features` (plus a bias, the intercept), and a logistic-regression point
    classifier trained on a few labelled points decides which primary points are contacts.
    The paper trained it on ten labelled points of one scene and applied it to all scenes.

    **Input.** ``X`` is a list of scenes (:class:`Scene`, or dicts / tuples as described
    there): per scene a primary cloud ``(n, 6)`` and a secondary cloud ``(m, 6)`` of
    positions and unit normals in the world frame.

    **Labels** (``y`` in :meth:`fit`) in either of two forms: a list with one int array per
    scene, holding for each primary point 1 (contact), 0 (no contact) or -1 (unlabelled); or a
    2-D ``(n_labels, 3)`` NumPy array of ``(scene_index, point_index, label)`` rows.
    :func:`label_points_by_distance` produces the first form for simulated scenes.

    **Output** of :meth:`transform`: a new :class:`~skcontact.ContactSets` of the primary
    points classified as contacts (``(n_i, 6)``, world frame, possibly empty sets), with
    metadata ``"origin"`` (the scene's origin, else the mean of its primary points) and
    ``"axis"`` (the scene's axis, else gravity ``(0, 0, -1)``), which
    :class:`~skcontact.ContactFrameAligner` uses by default.

    Parameters
    ----------
    sigma : float, default=0.005
        Feature length scale in metres (the paper's 0.5 cm).
    cutoff : float, default=4.0
        Neighbour search radius in units of ``sigma``; each neglected term of a feature is
        below ``exp(-cutoff**2)`` (1.1e-7 by default).
    classifier : estimator, default=None
        Point classifier (cloned in :meth:`fit`); None means
        ``sklearn.linear_model.LogisticRegression()``. It is trained on the two features
        ``[phi_1, phi_2]`` with labels {0, 1}.
    n_jobs : int, default=None
        Number of joblib jobs computing the features of different scenes.

    Attributes
    ----------
    classifier_ : estimator
        The fitted point classifier.
    n_labelled_ : int
        Number of labelled points used in :meth:`fit`.

    See Also
    --------
    label_points_by_distance : Labels for simulated scenes.
    proximity_features : The point features as a plain function.

    Notes
    -----
    The scenes are not a ``ContactSets``, so the output starts a new dataset (fresh
    :attr:`~skcontact.ContactSets.source`). For cross-validation, extract the contacts of all
    scenes once (the point classifier is trained on separately labelled points anyway) and
    cross-validate on the resulting ``ContactSets``; or wrap the fitted extractor in
    :class:`sklearn.frozen.FrozenEstimator` to put it at the head of a pipeline.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.extraction import PointCloudContactExtractor, Scene
    >>> g = np.linspace(0, 0.04, 9)
    >>> xy = np.column_stack([np.repeat(g, 9), np.tile(g, 9)])
    >>> face = lambda z, nz: np.column_stack([xy, np.full(81, z), np.zeros((81, 2)),
    ...                                       np.full(81, nz)])
    >>> top = np.vstack([face(0.0, -1.0), face(0.03, 1.0)])    # a slab: bottom and top face
    >>> table = face(-0.001, 1.0)
    >>> scene = Scene(top, table)
    >>> labels = [np.r_[np.ones(81, int), np.zeros(81, int)]]
    >>> ext = PointCloudContactExtractor().fit([scene], labels)
    >>> contacts = ext.transform([scene])
    >>> contacts.counts.tolist(), bool(np.all(contacts[0][:, 2] == 0.0))
    ([81], True)
    """

    _parameter_constraints: ClassVar[dict] = {
        "sigma": [Interval(numbers.Real, 0, None, closed="neither")],
        "cutoff": [Interval(numbers.Real, 0, None, closed="neither")],
        "classifier": [HasMethods(["fit", "predict"]), None],
        "n_jobs": [numbers.Integral, None],
    }

    def __init__(self, sigma=0.005, cutoff=4.0, classifier=None, n_jobs=None):
        self.sigma = sigma
        self.cutoff = cutoff
        self.classifier = classifier
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.target_tags.required = True
        return tags

    def _scene_features(self, scenes, subsets=None):
        sigma, cutoff = float(self.sigma), float(self.cutoff)
        if subsets is None:
            subsets = [None] * len(scenes)

        def one(scene, idx):
            primary = scene.primary if idx is None else scene.primary[idx]
            return _features(primary, scene.secondary, sigma, cutoff)

        if len(scenes) > 1 and self.n_jobs not in (None, 1):
            return Parallel(n_jobs=self.n_jobs, prefer="threads")(
                delayed(one)(s, idx) for s, idx in zip(scenes, subsets)
            )
        return [one(s, idx) for s, idx in zip(scenes, subsets)]

    @_fit_context(prefer_skip_nested_validation=False)
    def fit(self, X, y):
        """Train the point classifier on the labelled primary points.

        Parameters
        ----------
        X : list of Scene
            Scenes holding the labelled points.
        y : list of array-like of int, or ndarray of shape (n_labels, 3)
            Point labels, see the class docstring.

        Returns
        -------
        self : PointCloudContactExtractor
            The fitted extractor.
        """
        scenes = _check_scenes(X)
        if y is None:
            raise ValueError("PointCloudContactExtractor.fit needs point labels y.")
        si, pi, lab = _parse_point_labels(y, scenes)
        if np.unique(lab).size < 2:
            raise ValueError(
                "The labelled points must include both contacts (1) and non-contacts (0); got "
                f"only {sorted(set(lab.tolist()))} in {lab.size} labelled points."
            )
        subsets = [pi[si == i] for i in range(len(scenes))]
        feats = self._scene_features(scenes, subsets)
        order = np.concatenate([np.flatnonzero(si == i) for i in range(len(scenes))])
        features = np.concatenate(feats)
        clf = LogisticRegression() if self.classifier is None else clone(self.classifier)
        self.classifier_ = clf.fit(features, lab[order])
        self.n_labelled_ = int(lab.size)
        return self

    def predict_points(self, X):
        """Classify every primary point of every scene.

        Parameters
        ----------
        X : list of Scene
            The scenes.

        Returns
        -------
        list of ndarray of bool
            Per scene, whether each primary point is a contact.
        """
        check_is_fitted(self)
        self._validate_params()  # sigma and cutoff are read here, not only at fit
        return self._predict(_check_scenes(X))

    def _predict(self, scenes):
        feats = self._scene_features(scenes)
        out = []
        for f in feats:
            if f.shape[0] == 0:
                out.append(np.zeros(0, dtype=bool))
            else:
                out.append(np.asarray(self.classifier_.predict(f)) == 1)
        return out

    def transform(self, X):
        """Extract the contact sets of the scenes.

        Parameters
        ----------
        X : list of Scene
            The scenes.

        Returns
        -------
        ContactSets
            ``(n_i, 6)`` contacts (positions, unit normals; world frame) per scene, with
            metadata ``"origin"`` ``(n, 3)`` and ``"axis"`` ``(n, 3)``.
        """
        check_is_fitted(self)
        self._validate_params()  # sigma and cutoff are read here, not only at fit
        scenes = _check_scenes(X)
        masks = self._predict(scenes)
        sets, origins, axes = [], [], []
        for s, mask in zip(scenes, masks):
            sets.append(s.primary[mask])
            if s.origin is not None:
                origins.append(s.origin)
            elif s.primary.shape[0]:
                origins.append(s.primary[:, :3].mean(axis=0))
            else:
                origins.append(np.zeros(3))
            axes.append(_GRAVITY if s.axis is None else s.axis / np.linalg.norm(s.axis))
        metadata = {
            "origin": np.array(origins).reshape(-1, 3),
            "axis": np.array(axes).reshape(-1, 3),
        }
        return check_contact_sets(sets, n_features=6, metadata=metadata)
