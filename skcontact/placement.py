"""Choosing where to put a block: top-down placement search scored by a contact classifier.

Section 3.3.3 of Kroemer et al. (2018). To put the next block on a tower, the robot samples
horizontal positions along a strip across the board; at each it lowers the block's point-cloud
model top-down in small vertical steps, as the block moves when it is being placed, until the
model touches the observed scene cloud. The contacts the block would make there are expressed
in the interaction frame (origin at the block's centre, first axis along gravity) and a
classifier trained on stable and unstable placements (e.g. kernel logistic regression with the
Bhattacharyya kernel) rates them; the robot takes the most probable one.

- :class:`PlacementSearch` runs the search and returns a :class:`PlacementResult`.
- :func:`top_surface_cloud` renders the partial, noisy scene cloud a depth camera looking down
  sees (top faces only).
- :func:`tower_is_stable` checks a tower of blocks for static equilibrium.
- The block shapes (:class:`Block`, :func:`box`, :func:`cylinder`, :func:`arch`,
  :func:`l_block`, :func:`triangular_prism`) build block models and scenes.

The paper's tower demonstration (predefined block sequences, each placement chosen by a
:class:`PlacementSearch`) is :func:`skcontact.experiments.towers.build_towers`; its figure is
:func:`skcontact.plotting.plot_towers`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from numbers import Integral, Real
from typing import ClassVar

import numpy as np
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, _fit_context, clone
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions

from ._contact_sets import ContactSets
from ._estimator import CachedParamNamesMixin
from ._geometry import Block, arch, box, check_cloud, cylinder, l_block, triangular_prism
from ._towers import top_surface_cloud, tower_is_stable
from .extraction import Scene
from .frames import ContactFrameAligner

__all__ = [
    "Block",
    "PlacementResult",
    "PlacementSearch",
    "arch",
    "box",
    "cylinder",
    "l_block",
    "top_surface_cloud",
    "tower_is_stable",
    "triangular_prism",
]

_GRAVITY = np.array([0.0, 0.0, -1.0])
# Lengths are finite and positive: np.inf as the open right end rejects infinity.
_POSITIVE_LENGTH = Interval(Real, 0, np.inf, closed="neither")


def _positive_class_column(classifier, n_columns):
    classes = getattr(classifier, "classes_", None)
    if classes is not None:
        classes = list(np.asarray(classes).tolist())
        for label in (1, True, "stable"):
            if label in classes:
                return classes.index(label)
    if n_columns == 2:
        return 1
    raise ValueError(
        "Cannot tell which predict_proba column is the 'stable' class: the classifier's "
        f"classes_ are {classes!r}; use labels {{0, 1}} with 1 = stable."
    )


# ============================================================================ results


@dataclass
class PlacementResult:
    """Candidate placements of a block found by :meth:`PlacementSearch.search`.

    All per-candidate arrays are in strip order (``offsets`` increasing); ``ranking`` lists the
    candidates from most to least probably stable.

    Parameters
    ----------
    offsets : ndarray of shape (n_candidates,)
        Signed horizontal position of each candidate along the strip, metres from its centre.
    translations : ndarray of shape (n_candidates, 3)
        Translation moving the input block cloud to each candidate pose (NaN height for
        candidates with nothing under them).
    positions : ndarray of shape (n_candidates, 3)
        Mean of the block's points at each pose (the interaction-frame origin).
    heights : ndarray of shape (n_candidates,)
        Height of the block's lowest point at each pose (NaN when unsupported).
    supported : ndarray of shape (n_candidates,) of bool
        Whether the scene cloud lies under the block at this position (the descent stopped).
    n_steps : ndarray of shape (n_candidates,) of int
        Number of vertical steps taken before contact or before the next step would have
        penetrated the scene (-1 when unsupported).
    contacts : ContactSets
        The block's contacts at each pose (world frame, ``d = 6``), metadata ``origin``
        (``positions``) and ``axis`` (gravity).
    probabilities : ndarray of shape (n_candidates,)
        Classifier probability of a stable placement (0 where unsupported or without
        contacts).
    ranking : ndarray of shape (n_candidates,) of int
        Candidate indices by decreasing probability (ties: closer to the strip centre first).
    block_cloud : ndarray of shape (n_points, 6)
        The block cloud given to the search (its original pose).

    Examples
    --------
    >>> result = search.search(block_cloud, scene_cloud)  # doctest: +SKIP
    >>> result.best_translation, result.probabilities.max()  # doctest: +SKIP

    See :class:`PlacementSearch` for a complete, runnable example.
    """

    offsets: np.ndarray
    translations: np.ndarray
    positions: np.ndarray
    heights: np.ndarray
    supported: np.ndarray
    n_steps: np.ndarray
    contacts: ContactSets
    probabilities: np.ndarray
    ranking: np.ndarray
    block_cloud: np.ndarray = field(repr=False)

    @property
    def best_index(self):
        """Index of the most probably stable candidate."""
        return int(self.ranking[0])

    @property
    def best_translation(self):
        """Translation of the best candidate, shape (3,)."""
        return self.translations[self.best_index].copy()

    @property
    def best_position(self):
        """Block centre at the best candidate pose, shape (3,)."""
        return self.positions[self.best_index].copy()

    @property
    def best_probability(self):
        """Probability of the best candidate."""
        return float(self.probabilities[self.best_index])

    def placed_cloud(self, index=None):
        """The block cloud moved to a candidate pose.

        Parameters
        ----------
        index : int, default=None
            Candidate index (strip order); None means the best candidate.

        Returns
        -------
        ndarray of shape (n_points, 6)
            Positions and normals at that pose (NaN heights for an unsupported candidate).
        """
        i = self.best_index if index is None else int(index)
        out = self.block_cloud.copy()
        out[:, :3] += self.translations[i]
        return out


# ============================================================================ search


class PlacementSearch(CachedParamNamesMixin, BaseEstimator):
    """Top-down placement search for a block, scored by a contact-distribution classifier.

    Section 3.3.3 of Kroemer et al. (2018). The candidates lie on a horizontal strip:
    ``n_horizontal`` positions ``horizontal_step`` apart along ``direction``, centred on
    ``centre`` (by default the centre of the scene cloud's horizontal bounding box). At each
    position the block cloud (its mean moved onto the position) starts above the scene's highest
    point and is lowered in steps of ``vertical_step`` until it touches the scene cloud (a block
    point within ``contact_distance`` of a scene point) or the next step would make it penetrate
    the scene. The block never penetrates: a pose penetrates when a block point lies less than
    ``clearance`` above the *scene surface under it*, the highest scene point within
    ``surface_radius`` horizontally; lowering top-down, the block cannot pass through anything
    above that surface. With ``settle=True`` the block is then released and drops the
    remaining distance (less than one step) until it rests ``clearance`` above that surface.

    The contacts at each pose -- the block's points within ``contact_distance`` of the scene
    cloud, or those a fitted :class:`~skcontact.PointCloudContactExtractor` selects -- are
    expressed in the interaction frame (origin at the mean of the block's points, first axis
    along gravity; ``aligner``) and scored with ``classifier.predict_proba`` (the column of class
    1, "stable").

    The world is z-up: gravity is ``(0, 0, -1)`` and the block is lowered along it. The block
    is only translated, never rotated.

    Parameters
    ----------
    classifier : fitted classifier
        Has ``predict_proba`` on interaction-frame :class:`~skcontact.ContactSets` (``d = 6``)
        and ``classes_`` containing 1 (stable), e.g. a pipeline of
        :class:`~skcontact.BhattacharyyaKernel` and
        :class:`~skcontact.KernelLogisticRegression` fitted on aligned
        :func:`~skcontact.datasets.make_stacking` contacts.
    extractor : fitted PointCloudContactExtractor, default=None
        Contact extractor applied to (block at the pose, scene) pairs; None selects the block
        points within ``contact_distance`` of a scene point (what
        :func:`~skcontact.datasets.make_stacking` does).
    aligner : transformer or "passthrough", default=None
        Maps the world-frame contacts (metadata ``origin`` = block centre, ``axis`` = gravity)
        to the classifier's input. None means
        ``ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")``;
        ``"passthrough"`` hands the world-frame contacts to the classifier (for a classifier
        that aligns them itself).
    horizontal_step : float, default=0.0075
        Distance between neighbouring positions on the strip, metres (paper: 7.5 mm).
    n_horizontal : int, default=20
        Number of positions (paper: 20).
    vertical_step : float, default=0.005
        Vertical step of the descent, metres (paper: 5 mm).
    direction : array-like of shape (3,), default=(1, 0, 0)
        Direction of the strip (its vertical component is ignored).
    centre : array-like of shape (2,) or (3,), default=None
        Horizontal centre of the strip; None uses the centre of the scene cloud's bounding
        box in x and y.
    contact_distance : float, default=0.004
        A block point closer than this to a scene point is a contact (metres).
    surface_radius : float, default=0.004
        Horizontal radius (metres) within which scene points count as the surface under a
        block point; keep it at least about the scene cloud's point spacing times
        ``1/sqrt(2)`` so the surface has no holes.
    clearance : float, default=0.0005
        Smallest allowed height of a block point above the scene surface under it (metres).
    settle : bool, default=True
        Whether the block, after the stepped descent, drops onto the surface (as when it is
        released); False keeps the last stepped height, as the paper's sampler does.
    min_contacts : int, default=1
        Candidates with fewer contacts get probability 0.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.placement import PlacementSearch, box, top_surface_cloud
    >>> class Centred:  # a stand-in classifier: contacts centred under the block are stable
    ...     classes_ = np.array([0, 1])
    ...     def predict_proba(self, X):
    ...         off = np.array([np.abs(c[:, 1:3].mean(axis=0)).max() for c in X])
    ...         p = np.exp(-off / 0.005)
    ...         return np.column_stack([1 - p, p])
    >>> base = top_surface_cloud([box(0.04, 0.04, 0.03)], noise=0.0, random_state=0)
    >>> block = box(0.04, 0.04, 0.02).sample_surface(0.005)
    >>> result = PlacementSearch(Centred()).search(block, base)
    >>> best = result.best_index
    >>> bool(abs(result.offsets[best]) < 0.0075), round(float(result.heights[best]), 4)
    (True, 0.0305)
    """

    _parameter_constraints: ClassVar[dict] = {
        "classifier": [HasMethods(["predict_proba"])],
        "extractor": [None, HasMethods(["transform"])],
        "aligner": [None, StrOptions({"passthrough"}), HasMethods(["fit_transform"])],
        "horizontal_step": [_POSITIVE_LENGTH],
        "n_horizontal": [Interval(Integral, 1, None, closed="left")],
        "vertical_step": [_POSITIVE_LENGTH],
        "direction": ["array-like"],
        "centre": [None, "array-like"],
        "contact_distance": [_POSITIVE_LENGTH],
        "surface_radius": [_POSITIVE_LENGTH],
        "clearance": [Interval(Real, 0, np.inf, closed="left")],
        "settle": ["boolean"],
        "min_contacts": [Interval(Integral, 0, None, closed="left")],
    }

    def __init__(
        self,
        classifier,
        extractor=None,
        *,
        aligner=None,
        horizontal_step=0.0075,
        n_horizontal=20,
        vertical_step=0.005,
        direction=(1.0, 0.0, 0.0),
        centre=None,
        contact_distance=0.004,
        surface_radius=0.004,
        clearance=0.0005,
        settle=True,
        min_contacts=1,
    ):
        self.classifier = classifier
        self.extractor = extractor
        self.aligner = aligner
        self.horizontal_step = horizontal_step
        self.n_horizontal = n_horizontal
        self.vertical_step = vertical_step
        self.direction = direction
        self.centre = centre
        self.contact_distance = contact_distance
        self.surface_radius = surface_radius
        self.clearance = clearance
        self.settle = settle
        self.min_contacts = min_contacts

    # ------------------------------------------------------------------ validation
    def _validated(self):
        # Types and ranges are checked by _parameter_constraints (at search); the shape of
        # the strip direction is checked here.
        h = float(self.horizontal_step)
        v = float(self.vertical_step)
        cd = float(self.contact_distance)
        r = float(self.surface_radius)
        c = float(self.clearance)
        n = int(self.n_horizontal)
        m = int(self.min_contacts)
        d = np.asarray(self.direction, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.hypot(d[0], d[1]) == 0:
            raise ValueError(
                f"direction must be a finite (3,) vector with a horizontal component, got "
                f"{self.direction!r}."
            )
        d = d[:2] / np.hypot(d[0], d[1])
        return h, n, v, d, cd, r, c, m

    def _centre(self, scene, centre):
        if centre is None:
            centre = self.centre
        if centre is None:
            lo, hi = scene[:, :2].min(axis=0), scene[:, :2].max(axis=0)
            return 0.5 * (lo + hi)
        c = np.asarray(centre, dtype=np.float64).ravel()
        if c.shape not in ((2,), (3,)) or not np.all(np.isfinite(c)):
            raise ValueError(
                f"centre must be a finite point of shape (2,) or (3,), got {centre!r}."
            )
        return c[:2]

    # ------------------------------------------------------------------ search
    @_fit_context(prefer_skip_nested_validation=True)
    def search(self, block_cloud, scene_cloud, *, centre=None):
        """Find and rank placements of a block on a scene.

        Parameters
        ----------
        block_cloud : array-like of shape (n_points, 6)
            Point-cloud model of the block (positions and unit outward normals, world frame,
            any pose: it is only translated).
        scene_cloud : array-like of shape (m_points, 6)
            Observed scene: the tower and the board, complete or partial (e.g. the top
            surfaces of :func:`top_surface_cloud`), noisy or not.
        centre : array-like of shape (2,) or (3,), default=None
            Overrides the ``centre`` parameter for this search.

        Returns
        -------
        PlacementResult
            All candidates, their contacts and probabilities, and the ranking.
        """
        h, n, v, d, cd, r, clearance, min_contacts = self._validated()
        block = check_cloud(block_cloud, 0, "block")
        scene = check_cloud(scene_cloud, 0, "scene")
        if block.shape[0] == 0:
            raise ValueError("block_cloud is empty; the block needs a point-cloud model.")
        if scene.shape[0] == 0:
            raise ValueError("scene_cloud is empty; there is nothing to place the block on.")
        c = self._centre(scene, centre)
        offsets = (np.arange(n) - (n - 1) / 2.0) * h
        targets = c[None, :] + offsets[:, None] * d[None, :]
        ref = block[:, :3].mean(axis=0)
        n_pts = block.shape[0]

        # Start: the block's lowest point one contact distance and one step above the scene.
        z_start = scene[:, 2].max() + cd + v - block[:, 2].min()
        start = np.empty((n, 3))
        start[:, :2] = targets - ref[:2]
        start[:, 2] = z_start
        q = (block[None, :, :3] + start[:, None, :]).reshape(-1, 3)  # all candidates stacked

        # Pairs (block point, scene point) close horizontally.
        tree_q = cKDTree(q[:, :2])
        tree_s = cKDTree(scene[:, :2])
        pairs = tree_q.sparse_distance_matrix(tree_s, max(r, cd), output_type="ndarray")
        pi, pj, pd = pairs["i"], pairs["j"], pairs["v"]
        dz = q[pi, 2] - scene[pj, 2]
        cand = pi // n_pts

        # Surface under each block point, and the clearance of each candidate at the start.
        under = pd <= r
        gap = np.full(q.shape[0], np.inf)
        np.minimum.at(gap, pi[under], dz[under])
        g0 = gap.reshape(n, n_pts).min(axis=1)
        supported = np.isfinite(g0)
        # Last step that keeps every block point `clearance` above the surface.
        k_max = np.where(supported, np.floor((np.where(supported, g0, 0.0) - clearance) / v), -1)
        # First step at which some block point is within contact_distance of a scene point:
        # for a pair at horizontal distance pd that is |dz - k v| <= sqrt(cd^2 - pd^2).
        close = pd <= cd
        w = np.sqrt(np.maximum(cd * cd - pd[close] ** 2, 0.0))
        lo = (dz[close] - w) / v
        hi = (dz[close] + w) / v
        k_first = np.maximum(np.ceil(lo - 1e-9), 0.0)
        hits = k_first <= hi + 1e-9
        k_contact = np.full(n, np.inf)
        np.minimum.at(k_contact, cand[close][hits], k_first[hits])
        n_steps = np.where(supported, np.minimum(k_max, k_contact), -1).astype(np.int64)

        drop = n_steps * v
        if self.settle:
            drop = np.where(supported, np.where(supported, g0, 0.0) - clearance, drop)
        translations = start.copy()
        translations[:, 2] = np.where(supported, z_start - drop, np.nan)

        # Contacts at the final poses.
        placed = block[None, :, :].repeat(n, axis=0)
        placed[:, :, :3] += translations[:, None, :]
        positions = placed[:, :, :3].mean(axis=1)
        heights = placed[:, :, 2].min(axis=1)
        sets = self._contacts(placed, scene, supported, positions, cd)
        metadata = {"origin": positions.copy(), "axis": np.tile(_GRAVITY, (n, 1))}
        metadata["origin"][~supported] = np.where(
            np.isfinite(positions[~supported]), positions[~supported], 0.0
        )
        contacts = ContactSets.from_list(sets, metadata=metadata, n_features=6)

        proba = np.zeros(n)
        score = supported & (contacts.counts >= max(min_contacts, 1))
        if np.any(score):
            proba[score] = self._score(contacts[np.flatnonzero(score)])
        ranking = np.lexsort((np.abs(offsets), -proba))
        return PlacementResult(
            offsets=offsets,
            translations=translations,
            positions=positions,
            heights=heights,
            supported=supported,
            n_steps=n_steps,
            contacts=contacts,
            probabilities=proba,
            ranking=ranking,
            block_cloud=block,
        )

    def _contacts(self, placed, scene, supported, positions, cd):
        n = placed.shape[0]
        sets = [np.empty((0, 6)) for _ in range(n)]
        idx = np.flatnonzero(supported)
        if idx.size == 0:
            return sets
        if self.extractor is None:
            tree = cKDTree(scene[:, :3])
            for i in idx:
                dist, _ = tree.query(placed[i, :, :3], k=1, distance_upper_bound=cd)
                sets[i] = placed[i][dist <= cd]
            return sets
        scenes = [Scene(placed[i], scene, origin=positions[i], axis=_GRAVITY.copy()) for i in idx]
        extracted = self.extractor.transform(scenes)
        for k, i in enumerate(idx):
            sets[i] = np.asarray(extracted[k], dtype=np.float64).reshape(-1, 6)
        return sets

    def _score(self, X):
        aligner = self.aligner
        if aligner is None:
            aligner = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
        if not (isinstance(aligner, str) and aligner == "passthrough"):
            X = clone(aligner).fit_transform(X)
        proba = np.asarray(self.classifier.predict_proba(X), dtype=np.float64)
        if proba.ndim != 2 or proba.shape[0] != len(X):
            raise ValueError(
                f"classifier.predict_proba returned shape {proba.shape} for {len(X)} candidates."
            )
        return proba[:, _positive_class_column(self.classifier, proba.shape[1])]
