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
- :func:`build_towers` is the paper's tower demonstration on simulated blocks: predefined block
  sequences, each placement chosen by a :class:`PlacementSearch`, each tower checked for static
  equilibrium after every placement (:func:`tower_is_stable`).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree
from sklearn.base import BaseEstimator, clone
from sklearn.utils import check_random_state

from ._contact_sets import ContactSets
from ._estimator import CachedParamNamesMixin
from ._geometry import Block, add_noise, arch, box, check_cloud, cylinder, l_block, triangular_prism
from ._progress import make_progress
from ._towers import drop_block, top_surface_cloud, tower_is_stable
from .extraction import Scene

__all__ = [
    "TOWER_SEQUENCES",
    "PlacementResult",
    "PlacementSearch",
    "TowerResult",
    "build_towers",
    "plot_towers",
    "top_surface_cloud",
    "tower_is_stable",
    "toy_blocks",
]

_GRAVITY = np.array([0.0, 0.0, -1.0])


def _check_real(value, name, *, positive=True, allow_zero=False):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}.")
    if (value < 0) or (value == 0 and not allow_zero and positive):
        raise ValueError(
            f"{name} must be {'non-negative' if allow_zero else 'positive'}, got {value!r}."
        )
    return float(value)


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
    >>> from skcontact._geometry import box
    >>> from skcontact.placement import PlacementSearch, top_surface_cloud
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
        h = _check_real(self.horizontal_step, "horizontal_step")
        v = _check_real(self.vertical_step, "vertical_step")
        cd = _check_real(self.contact_distance, "contact_distance")
        r = _check_real(self.surface_radius, "surface_radius")
        c = _check_real(self.clearance, "clearance", allow_zero=True)
        n = self.n_horizontal
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise ValueError(f"n_horizontal must be a positive integer, got {n!r}.")
        m = self.min_contacts
        if isinstance(m, bool) or not isinstance(m, numbers.Integral) or m < 0:
            raise ValueError(f"min_contacts must be a non-negative integer, got {m!r}.")
        d = np.asarray(self.direction, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.hypot(d[0], d[1]) == 0:
            raise ValueError(
                f"direction must be a finite (3,) vector with a horizontal component, got "
                f"{self.direction!r}."
            )
        d = d[:2] / np.hypot(d[0], d[1])
        if not hasattr(self.classifier, "predict_proba"):
            raise TypeError(
                f"classifier must have predict_proba, got {type(self.classifier).__name__}."
            )
        return h, int(n), v, d, cd, r, c, int(m)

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
        from .frames import ContactFrameAligner

        aligner = self.aligner
        if aligner is None:
            aligner = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
        if not (isinstance(aligner, str) and aligner == "passthrough"):
            if isinstance(aligner, str):
                raise ValueError(
                    f"aligner must be a transformer or 'passthrough', got {aligner!r}."
                )
            X = clone(aligner).fit_transform(X)
        proba = np.asarray(self.classifier.predict_proba(X), dtype=np.float64)
        if proba.ndim != 2 or proba.shape[0] != len(X):
            raise ValueError(
                f"classifier.predict_proba returned shape {proba.shape} for {len(X)} candidates."
            )
        return proba[:, _positive_class_column(self.classifier, proba.shape[1])]


# ============================================================================ towers


def toy_blocks():
    """The simulated toy blocks of the tower demonstration (a child's block set, metres).

    Returns
    -------
    dict of str to Block
        ``"cube"``, ``"brick"``, ``"plank"``, ``"cylinder"``, ``"arch"``, ``"L"``, ``"prism"``,
        standing on ``z = 0``, centred on the vertical axis, long side along x; shapes and sizes
        are within those of :func:`~skcontact.datasets.make_stacking`.

    Examples
    --------
    >>> from skcontact.placement import toy_blocks
    >>> sorted(toy_blocks())
    ['L', 'arch', 'brick', 'cube', 'cylinder', 'plank', 'prism']
    """
    blocks = {
        "cube": box(0.035, 0.035, 0.035),
        "brick": box(0.06, 0.035, 0.025),
        "plank": box(0.09, 0.035, 0.018),
        "cylinder": cylinder(0.017, 0.04),
        "arch": arch(0.09, 0.035, 0.04, 0.018, 0.013),
        "L": l_block(0.07, 0.035, 0.015, 0.03, 0.035),
        "prism": triangular_prism(0.05, 0.03),
    }
    for name, b in blocks.items():
        b.name = name
    return blocks


#: The five predefined block sequences of the demonstration (five towers of five blocks).
TOWER_SEQUENCES = (
    ("brick", "cube", "cylinder", "plank", "prism"),
    ("cube", "cube", "arch", "brick", "cylinder"),
    ("plank", "L", "cube", "brick", "prism"),
    ("arch", "brick", "cylinder", "cube", "plank"),
    ("L", "brick", "arch", "cube", "cylinder"),
)


@dataclass
class TowerResult:
    """Outcome of :func:`build_towers`.

    Parameters
    ----------
    towers : list of list of Block
        Per tower, the blocks standing at the end (world coordinates).
    records : list of list of dict
        Per tower, one dict per attempted placement: ``name``, ``success`` (the tower stood
        afterwards), ``probability`` (of the chosen candidate), ``offset`` (along the strip,
        metres), ``block`` (the block where it was put, resting, even if the tower then fell;
        None if the search found no supported candidate), ``release_gap`` (metres between the
        release height chosen from the partial cloud and the exact resting height).
    board : Block
        The fixed board.
    n_placed : int
        Placements after which the tower stood.
    n_attempted : int
        Placements attempted.

    Examples
    --------
    >>> result = build_towers(PlacementSearch(classifier))  # doctest: +SKIP
    >>> f"{result.n_placed} of {result.n_attempted} blocks placed"  # doctest: +SKIP

    See :func:`build_towers` for a complete, runnable example.
    """

    towers: list
    records: list
    board: Block
    n_placed: int
    n_attempted: int


def _make_board(length, width, thickness):
    board = box(length, width, thickness).transformed(0.0, (0.0, 0.0, -thickness))
    board.name = "board"
    return board


def build_towers(
    search,
    sequences=None,
    *,
    board_size=(0.12, 0.08, 0.012),
    placement_noise=0.002,
    point_spacing=0.005,
    model_noise=0.0005,
    scene_noise=0.001,
    normal_noise=0.05,
    stability_margin=0.0,
    random_state=None,
    progress=None,
):
    """Build block towers by placement search (the paper's Section 3.3.3 demonstration).

    For each sequence a tower is built on an empty board: for every block in turn the scene is
    observed from above (:func:`top_surface_cloud` of the board and the standing blocks:
    partial and noisy), ``search`` picks the most probably stable placement of the block's
    point-cloud model (sampled from its exact shape with noise, as from a turntable scan), the
    block is put there -- with a horizontal execution error of standard deviation
    ``placement_noise`` -- and dropped onto the exact geometry (:func:`~skcontact._towers.drop_block`).
    The whole tower is then checked for static equilibrium (:func:`tower_is_stable`). A
    placement counts as a success iff the tower stands; a block whose placement would topple
    the tower is counted as a failure and removed (it falls off; the rest of the tower is kept,
    a simplification: which blocks a real collapse would take down is not simulated).

    Parameters
    ----------
    search : PlacementSearch
        The search, with a fitted classifier; its strip is centred on the board.
    sequences : sequence of sequence of (str or Block), default=None
        Block sequences, one per tower: names of :func:`toy_blocks` or Blocks (standing on
        ``z = 0`` around the vertical axis). None means :data:`TOWER_SEQUENCES` (five towers
        of five blocks).
    board_size : tuple of 3 float, default=(0.12, 0.08, 0.012)
        Length (along the strip), width and thickness of the board (metres); its top is at
        ``z = 0``, centred on the origin.
    placement_noise : float, default=0.002
        Standard deviation of the robot's horizontal placement error per axis (metres).
    point_spacing : float, default=0.005
        Pitch of the block models and of the camera's pixels (metres).
    model_noise : float, default=0.0005
        Noise of the block models' points (metres).
    scene_noise : float, default=0.001
        Noise of the observed scene points (metres).
    normal_noise : float, default=0.05
        Noise of the normals of both clouds.
    stability_margin : float, default=0.0
        Margin of the equilibrium check (:func:`tower_is_stable`).
    random_state : int, RandomState instance or None, default=None
        Seed of the noise.
    progress : None, bool or callable, default=None
        Progress reporting per placement (see ``skcontact._progress.make_progress``).

    Returns
    -------
    TowerResult
        The towers, per-placement records and the counts.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact import BhattacharyyaKernel, ContactFrameAligner, KernelLogisticRegression
    >>> from skcontact.datasets import make_stacking
    >>> from skcontact.placement import PlacementSearch, build_towers
    >>> data = make_stacking(n_samples=60, random_state=0)
    >>> X = ContactFrameAligner().fit_transform(data.contacts)
    >>> clf = make_pipeline(BhattacharyyaKernel(sigma_p=0.005, sigma_n=0.05),
    ...                     KernelLogisticRegression(C=10.0)).fit(X, data.target)
    >>> result = build_towers(PlacementSearch(clf), [["cube", "brick"]], random_state=0)
    >>> result.n_attempted
    2
    """
    from ._towers import _check_blocks

    if not isinstance(search, PlacementSearch):
        raise TypeError(f"search must be a PlacementSearch, got {type(search).__name__}.")
    catalogue = toy_blocks()
    if sequences is None:
        sequences = TOWER_SEQUENCES
    seqs = []
    for t, seq in enumerate(sequences):
        blocks = []
        for k, item in enumerate(seq):
            if isinstance(item, str):
                if item not in catalogue:
                    raise ValueError(
                        f"Tower {t}, block {k}: unknown block {item!r}; choose from "
                        f"{sorted(catalogue)} or pass a Block."
                    )
                blocks.append(catalogue[item])
            else:
                blocks.append(_check_blocks([item], f"sequences[{t}]")[0])
        seqs.append(blocks)
    size = np.asarray(board_size, dtype=np.float64)
    if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        raise ValueError(f"board_size must be three positive lengths, got {board_size!r}.")
    placement_noise = _check_real(placement_noise, "placement_noise", allow_zero=True)
    point_spacing = _check_real(point_spacing, "point_spacing")
    model_noise = _check_real(model_noise, "model_noise", allow_zero=True)
    scene_noise = _check_real(scene_noise, "scene_noise", allow_zero=True)
    normal_noise = _check_real(normal_noise, "normal_noise", allow_zero=True)
    rng = check_random_state(random_state)
    board = _make_board(*size)

    total = sum(len(s) for s in seqs)
    bar = make_progress(progress, total, desc="towers")
    towers, records = [], []
    n_placed = 0
    for seq in seqs:
        standing, recs = [], []
        for block in seq:
            scene = top_surface_cloud(
                [board, *standing],
                spacing=point_spacing,
                noise=scene_noise,
                normal_noise=normal_noise,
                random_state=rng,
            )
            model = add_noise(block.sample_surface(point_spacing), model_noise, normal_noise, rng)
            result = search.search(model, scene, centre=(0.0, 0.0))
            rec = {
                "name": block.name,
                "success": False,
                "probability": result.best_probability,
                "offset": float(result.offsets[result.best_index]),
                "block": None,
                "release_gap": float("nan"),
            }
            if result.supported[result.best_index]:
                t = result.best_translation
                t[:2] += rng.normal(scale=placement_noise, size=2) if placement_noise else 0.0
                high = block.transformed(0.0, (t[0], t[1], 1.0 + t[2]))
                rested = drop_block(high, [board, *standing])
                if rested is not None:
                    rec["block"] = rested
                    rec["release_gap"] = float(t[2] - (rested.z_min - block.z_min))
                    if tower_is_stable([*standing, rested], [board], margin=stability_margin):
                        rec["success"] = True
                        standing.append(rested)
                        n_placed += 1
            recs.append(rec)
            bar.update()
        towers.append(standing)
        records.append(recs)
    bar.close()
    return TowerResult(
        towers=towers,
        records=records,
        board=board,
        n_placed=n_placed,
        n_attempted=total,
    )


def _side_view_polygons(block):
    """Side-view (x, z) rectangles of a block's parts."""
    out = []
    for p in block.parts:
        x0, x1 = float(p.polygon[:, 0].min()), float(p.polygon[:, 0].max())
        out.append(np.array([[x0, p.z0], [x1, p.z0], [x1, p.z1], [x0, p.z1]]))
    return out


def plot_towers(result, *, axes=None, title=None, show_failures=True):
    """Side view of the towers of :func:`build_towers`, blocks coloured one by one.

    Parameters
    ----------
    result : TowerResult
        The towers.
    axes : sequence of matplotlib Axes, default=None
        One axes per tower; None creates a figure with one panel per tower.
    title : str, default=None
        Figure title; None writes the count of blocks placed without collapse.
    show_failures : bool, default=True
        Draw each failed placement as a dashed red outline where the block was put.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Examples
    --------
    See :func:`build_towers` for ``result``; then

    >>> fig = plot_towers(result)  # doctest: +SKIP
    >>> fig.savefig("towers.png")  # doctest: +SKIP
    """
    try:
        import matplotlib.pyplot as plt
        from matplotlib.patches import Polygon
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "plot_towers needs matplotlib: pip install skcontact[plot]  (or: pip install "
            "matplotlib)."
        ) from exc
    n = len(result.records)
    if axes is None:
        fig, axes = plt.subplots(1, n, figsize=(2.6 * n + 0.6, 4.2), sharey=True, squeeze=False)
        axes = axes[0]
    else:
        axes = list(np.ravel(axes))
        fig = axes[0].figure
    cmap = plt.get_cmap("tab10")
    board = result.board
    bx0, bx1 = board.parts[0].polygon[:, 0].min(), board.parts[0].polygon[:, 0].max()
    z_top = max(
        [board.z_max] + [r["block"].z_max for rs in result.records for r in rs if r["block"]]
    )
    for t, (ax, recs) in enumerate(zip(axes, result.records)):
        for poly in _side_view_polygons(board):
            ax.add_patch(Polygon(100 * poly, closed=True, fc="0.6", ec="0.3", lw=0.8))
        n_ok = 0
        for k, rec in enumerate(recs):
            block = rec["block"]
            if block is None:
                continue
            if rec["success"]:
                n_ok += 1
                for poly in _side_view_polygons(block):
                    ax.add_patch(
                        Polygon(100 * poly, closed=True, fc=cmap(k % 10), ec="k", lw=0.8, alpha=0.9)
                    )
                c = block.center_of_mass()
                zc = 0.5 * (block.z_min + block.z_max)
                ax.text(
                    100 * c[0],
                    100 * zc,
                    f"{k + 1}",
                    ha="center",
                    va="center",
                    fontsize=9,
                    color="white",
                    fontweight="bold",
                )
            elif show_failures:
                for poly in _side_view_polygons(block):
                    ax.add_patch(
                        Polygon(100 * poly, closed=True, fill=False, ec="red", ls="--", lw=1.2)
                    )
                c = block.center_of_mass()
                ax.text(
                    100 * c[0],
                    100 * block.z_max + 0.3,
                    f"{k + 1} fell",
                    ha="center",
                    va="bottom",
                    fontsize=8,
                    color="red",
                )
        names = ", ".join(f"{k + 1} {r['name']}" for k, r in enumerate(recs))
        ax.set_title(f"tower {t + 1}: {n_ok}/{len(recs)} placed", fontsize=10)
        ax.set_xlabel(names, fontsize=7)
        ax.set_xlim(100 * bx0 - 3, 100 * bx1 + 3)
        ax.set_ylim(100 * board.z_min - 0.5, 100 * z_top + 2)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=8)
    axes[0].set_ylabel("height (cm)")
    if title is None:
        title = (
            f"Block towers by placement search: {result.n_placed} of {result.n_attempted} "
            "blocks placed without collapse (side view, cm)"
        )
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig
