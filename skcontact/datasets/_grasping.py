"""Blind grasps of everyday-object primitives, labelled by their epsilon/volume grasp quality."""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.utils import Bunch, check_random_state
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from .._contact_sets import ContactSets
from ._base import (
    _FRACTION,
    _NON_NEGATIVE,
    _POSITIVE_INT,
    _check_non_negative_pair,
)
from ._grasp_quality import grasp_quality
from ._hand import (
    BARRETT_LIKE,
    LINK_NAMES,
    MAX_CONTACTS,
    OBJECT_TYPES,
    REFLEX_LIKE,
    _taxel_kernel,
    hand_arrays,
    max_radius,
    simulate_grasps,
)

__all__ = ["make_grasping"]

_PATCH_TOL = 0.0001  # a part point within 0.1 mm of touching belongs to the contact patch
_PATCH_MIN = 0.01  # patches longer than 1 cm are reported by their extreme points

_TAXEL_GAIN = 100.0  # reading of a taxel pressed with unit force at zero gap
_TAXEL_RANGE = 0.004  # a taxel responds to object surface within 4 mm of its sensing point
_TAXEL_NOISE = 2.0  # standard deviation of the (zeroed-baseline) sensor noise
_TACTILE_THRESHOLD = 15.0

_DESCR_TEMPLATE = """\
.. _grasping_dataset:

Simulated blind grasps (contact sets labelled by grasp quality)
---------------------------------------------------------------

**Data Set Characteristics:**

:Number of grasps: {n_samples}
:Sensor: {sensor} ({hand} hand), approaches: {approach}
:Contacts: position (3) and outward object surface normal (3) in the palm frame, metres
:Target: 1 = grasp quality epsilon >= {eps_thr:g} and volume >= {vol_thr:g} (mu = {mu:g}), else 0
:Class balance: {balance:.1%} successes
:True contacts per grasp: median {med_count:g}, 5-95 % range {lo_count:g}-{hi_count:g}

This data set stands in for the simulated Barrett-hand data of Kroemer et al. (2018,
Sec. 3.1.2), which followed the blind-grasping set-up of Dang and Allen (2012) in GraspIt
and is not public, and (``sensor="tactile"``) for their ReFlex-hand data (Sec. 3.1.3). Its
labels come from grasp mechanics, not from a rule written on the features.

**Scene.** An object (box, cylinder, sphere or ellipsoid; every dimension uniform in
{size_lo:g}-{size_hi:g} cm; uniform density unless ``com_offset`` > 0) is held fixed. The hand
approaches it along a random direction (``"uniform"``: uniform on the sphere;
``"top_side"``: 75 % top grasps tilted by up to 15 degrees, 25 % side grasps of the upright
object), with a uniform roll about the approach axis, aimed at a point laterally offset from
the object's centre by up to ``approach_offset`` (uniform over a disc). It translates until
any part of the open hand touches the object; when the palm touched first it then backs off,
with probability ``standoff_probability``, by a distance uniform in [0, ``max_standoff``].

**Hand.** A flat palm plate (8 x 8 cm, 3 mm padding, for the Barrett-like hand) with three
two-link fingers made of capsules (proximal 7.0 cm, distal 5.6 cm, radius 9 mm), splayed
40 degrees outwards when open, two of them on one side rotated by a random spread angle in
[0, 90] degrees and one opposing them. Every finger closes in its own fixed plane with the
Barrett breakaway rule: both links turn together (distal coupled 1:3) until one touches; a
touching proximal link stops and the distal link continues alone until it touches; a
touching distal link stops the finger. Contacts are found exactly with the primitives'
signed distance functions (golden-section and bisection searches, conservative advancement).
A contact is the object surface point closest to the touching link (its normal: the
outward contact normal). A line or area contact (a link or the palm lying on a flat face) is
reported by the extreme points of its contact patch (all points within 0.1 mm of touching;
2 points per link, up to 4 on the palm when the patch is longer than 1 cm), as GraspIt
reports a contact region by several points. The object does not move while the hand closes
(as in GraspIt's static auto-grasp).

**Label.** The epsilon and volume quality of the grasp wrench space (GraspIt's L1 metrics:
linearised friction cones with {n_edges} edges, torques divided by the object's maximum
radius, computed from the contacts in the object frame about the true centre of mass),
thresholded as proposed by Dang and Allen (2012): success iff epsilon >= {eps_thr:g} and
volume >= {vol_thr:g}. Grasps with fewer than three contacts always fail (two contacts cannot
resist torques about the line through them).

**Tactile variant.** ``sensor="tactile"`` simulates a ReFlex-like hand (cylindrical
preshape, proximal 6.2 cm and distal 4.2 cm links, radius 8 mm) whose fingers carry nine
taxels each at 8 mm pitch on the inner side (five proximal, four distal; the fingertip,
sides and backs are not covered) and whose palm has three sensor segments. Each grasp gives
a (30, 7) array ``[position (3), normal (3), reading]`` in the palm frame: the taxel's
sensing point on the link's inner surface (palm segments: the segment's centre on the padded
palm surface, normal orthogonal to the palm), the normal in the data set's convention
(pointing out of the object, into the sensor), and the reading
``100 * force * max(0, 1 - gap / 4 mm)`` on links that touch the object (force uniform in
[0.5, 1.5] per touching link; gap: distance from the sensing point, or palm segment, to the
object) plus Gaussian noise (sigma 2, zeroed baseline). Thresholding the readings at 15
(``TactileContactExtractor``) gives the sensed contacts; labels come from the true contacts.

**Difficulty** (measured once at the default settings, 2000 grasps, ``random_state=0``,
5-fold stratified cross-validation; majority class / decision tree on the number of
contacts / RBF SVM, C = 10, on standardised summary features of each set: mean, upper
triangle of the covariance, count):

- ``sensor="contacts"``: 55.1 % / 72.4 % / 89.5 %.
- ``sensor="tactile"``, sensed contacts (threshold 15): 59.2 % / 81.3 % / 83.7 %; the count
  of sensed taxels is very informative here (fingertip grasps, which mostly fail, touch no
  taxel: 20 % of the grasps have no sensed contact; wrapping grasps press many).
- ``sensor="tactile"``, true contacts: 59.2 % / 69.9 % / 93.6 %.

**Limits.** Primitive shapes instead of meshes of real objects; a purely geometric closing
(no finger forces or compliance, no object motion, no finger-finger, finger-palm or table
collisions); the metric assumes the same friction everywhere and ignores whether the hand
can apply the forces. As in real blind grasping, palm-frame contacts do not reveal the
object's centre of mass or size (the torque scale), so perfect prediction is not guaranteed.

.. topic:: References

   - Kroemer, O., Leischnig, S., Luettgen, S., Peters, J. (2018). A kernel-based approach to
     learning contact distributions for robot manipulation tasks. Autonomous Robots.
   - Dang, H., Allen, P. K. (2012). Learning grasp stability. ICRA.
   - Miller, A. T., Allen, P. K. (1999). Examples of 3D grasp quality computations. ICRA.
   - Ferrari, C., Canny, J. (1992). Planning optimal grasps. ICRA.
"""

# The accuracies quoted in DESCR (re-measured by tests/test_grasping.py, marked slow).
DESCR_ACCURACIES = {
    "contacts": (0.551, 0.7235, 0.8945),
    "tactile_sensed": (0.5915, 0.813, 0.8365),
}


def _sample_objects(rng, n, object_types, size_range):
    codes = np.array([OBJECT_TYPES.index(t) for t in object_types])
    kinds = codes[rng.randint(len(codes), size=n)]
    size = rng.uniform(size_range[0], size_range[1], size=(n, 3))  # full dimensions
    cyl = kinds == 1
    size[cyl, 1] = size[cyl, 0]
    sph = kinds == 2
    size[sph, 1] = size[sph, 0]
    size[sph, 2] = size[sph, 0]
    return kinds, size


def _sample_in_unit_shape(rng, kinds):
    """Uniform points inside each primitive scaled to unit half-extents."""
    n = len(kinds)
    cube = rng.uniform(-1.0, 1.0, size=(n, 3))
    ball = _unit(rng.normal(size=(n, 3))) * rng.uniform(size=(n, 1)) ** (1.0 / 3.0)
    angle = rng.uniform(0.0, 2.0 * np.pi, size=n)
    disc = np.sqrt(rng.uniform(size=n))
    cylinder = np.c_[disc * np.cos(angle), disc * np.sin(angle), cube[:, 2]]
    out = np.where((kinds == 0)[:, None], cube, ball)
    return np.where((kinds == 1)[:, None], cylinder, out)


def _unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _sample_approach(rng, n, mode, top_fraction=0.75):
    """Approach directions (unit, pointing from the hand to the object)."""
    if mode == "uniform":
        return _unit(rng.normal(size=(n, 3)))
    # "top_side": top grasps (downwards, tilted by up to 15 degrees) and side grasps
    # (horizontal, random azimuth, tilted by up to 10 degrees), objects standing upright
    top = rng.uniform(size=n) < top_fraction
    azimuth = rng.uniform(0.0, 2.0 * np.pi, size=n)
    tilt = np.where(top, rng.uniform(0.0, np.deg2rad(15.0), size=n), 0.0)
    side_tilt = rng.uniform(-np.deg2rad(10.0), np.deg2rad(10.0), size=n)
    horizontal = np.c_[np.cos(azimuth), np.sin(azimuth), np.zeros(n)]
    down = np.c_[np.zeros(n), np.zeros(n), -np.ones(n)]
    top_dir = np.cos(tilt)[:, None] * down + np.sin(tilt)[:, None] * horizontal
    side_dir = np.cos(side_tilt)[:, None] * horizontal + np.sin(side_tilt)[:, None] * down
    return _unit(np.where(top[:, None], top_dir, side_dir))


def _palm_rotations(approach, roll):
    # any tangent basis, then the roll about the approach axis
    helper = np.where(np.abs(approach[:, [0]]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = _unit(np.cross(approach, helper))
    e2 = np.cross(approach, e1)
    x = np.cos(roll)[:, None] * e1 + np.sin(roll)[:, None] * e2
    y = np.cross(approach, x)
    return np.stack([x, y, approach], axis=2), e1, e2


def _summary_features(sets):
    """Mean, covariance upper triangle and count of every set (zeros for empty sets)."""
    n = len(sets)
    d = sets.n_features
    iu = np.triu_indices(d)
    out = np.zeros((n, d + len(iu[0]) + 1))
    for i in range(n):
        x = sets.points[sets.offsets[i] : sets.offsets[i + 1]]
        if len(x):
            mean = x.mean(axis=0)
            cov = (x - mean).T @ (x - mean) / len(x)
            out[i, :d] = mean
            out[i, d:-1] = cov[iu]
        out[i, -1] = len(x)
    return out


@validate_params(
    {
        "n_samples": [_POSITIVE_INT],
        "sensor": [StrOptions({"contacts", "tactile"})],
        "mu": [_NON_NEGATIVE],
        "n_edges": [Interval(numbers.Integral, 3, None, closed="left")],
        "thresholds": ["array-like"],
        "object_types": ["array-like"],
        "size_range": ["array-like"],
        "approach": [StrOptions({"auto", "uniform", "top_side"})],
        "approach_offset": [_NON_NEGATIVE, None],
        "standoff_probability": [_FRACTION],
        "max_standoff": [_NON_NEGATIVE],
        "com_offset": [_FRACTION],
        "random_state": ["random_state"],
        "return_X_y": ["boolean"],
    },
    prefer_skip_nested_validation=True,
)
def make_grasping(
    n_samples=2000,
    *,
    sensor="contacts",
    mu=1.0,
    n_edges=8,
    thresholds=(0.07, 0.1),
    object_types=OBJECT_TYPES,
    size_range=(0.03, 0.15),
    approach="auto",
    approach_offset=None,
    standoff_probability=0.7,
    max_standoff=0.05,
    com_offset=0.0,
    random_state=None,
    return_X_y=False,
):
    """Generate blind grasps of primitive objects, labelled by their grasp quality.

    Each sample is one grasp of a box, cylinder, sphere or ellipsoid (3-15 cm) by a simulated
    three-fingered hand that approaches from a random direction and closes its fingers until
    they touch (Barrett-like breakaway). The sample's features are the contacts (position and
    outward surface normal) in the palm frame; the label says whether the grasp is stable by
    the epsilon and volume grasp-quality criterion of Dang and Allen (2012). The full model is
    described in the returned ``DESCR``.

    Parameters
    ----------
    n_samples : int, default=2000
        Number of grasps.
    sensor : {"contacts", "tactile"}, default="contacts"
        ``"contacts"``: exact contacts of a Barrett-like hand (as GraspIt reports them).
        ``"tactile"``: taxel arrays of a ReFlex-like hand, ``(30, 7)`` per grasp
        ``[position (3), normal (3), reading]``, for a ``TactileContactExtractor``
        (threshold 15).
    mu : float, default=1.0
        Friction coefficient of the quality metric.
    n_edges : int, default=8
        Edges of the linearised friction cones of the quality metric.
    thresholds : tuple of float, default=(0.07, 0.1)
        ``(epsilon_min, volume_min)``: a grasp succeeds iff ``epsilon >= epsilon_min`` and
        ``volume >= volume_min``.
    object_types : sequence of str, default=("box", "cylinder", "sphere", "ellipsoid")
        Primitive types drawn uniformly.
    size_range : tuple of float, default=(0.03, 0.15)
        Range of every full object dimension (metres).
    approach : {"auto", "uniform", "top_side"}, default="auto"
        Distribution of approach directions (in the object frame). ``"uniform"``: uniform on
        the sphere (GraspIt-style blind grasps). ``"top_side"``: the real-robot protocol of
        the paper's Sec. 3.1.3 with upright objects: 75 % top grasps (downwards, tilted by up
        to 15 degrees), 25 % side grasps (horizontal, tilted by up to 10 degrees). ``"auto"``
        picks ``"uniform"`` for ``sensor="contacts"`` and ``"top_side"`` for ``"tactile"``.
    approach_offset : float, default=None
        Largest lateral offset (metres) of the approach line from the object centre
        (uniform over a disc). ``None``: 0.05 for ``"uniform"`` approaches, 0.025 for
        ``"top_side"`` ones (the operator centred the real-robot grasps).
    standoff_probability : float, default=0.7
        Probability that the hand backs off before closing when its palm touched first (a
        hand whose fingers touch first closes where it stopped).
    max_standoff : float, default=0.05
        Largest back-off distance (metres).
    com_offset : float, default=0.0
        Displacement of the centre of mass from the geometric centre: uniform inside the
        object shrunk by ``com_offset`` (in [0, 1]) about its centre. A latent mass
        distribution that the contacts cannot reveal (the paper's real-robot failures).
    random_state : int, RandomState instance or None, default=None
        Seed of all random draws (the simulation itself is deterministic).
    return_X_y : bool, default=False
        Return ``(X, y)`` instead of a Bunch: ``X`` is the ``ContactSets`` of contacts
        (``sensor="contacts"``) or the ``(n_samples, 30, 7)`` taxel array
        (``sensor="tactile"``).

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        With fields

        - ``contacts``: ``ContactSets`` (d = 6) of the true contacts in the palm frame, with
          metadata ``"rotation"`` (n, 3, 3) and ``"origin"`` (n, 3) (the palm pose in the
          object frame: ``p_object = rotation @ p_palm + origin``) and ``"center_of_mass"``
          (n, 3) (object frame);
        - ``contacts_object``: the same contacts in the object (world) frame, with the same
          metadata (``ContactFrameAligner(frame="full")`` maps them to ``contacts``);
        - ``contact_links``: ``(n_contacts_total,)`` int, the hand part of each contact
          (index into ``link_names``);
        - ``target``: ``(n,)`` int, 1 for a successful grasp;
        - ``epsilon``, ``volume``: ``(n,)`` quality metrics;
        - ``object_type`` (n,) str, ``object_size`` (n, 3) full dimensions (box: x, y, z;
          cylinder: diameter, diameter, height; sphere: diameter; ellipsoid: axes),
          ``object_params`` (n, 3) half-extents / radii, ``max_radius`` (n,),
          ``center_of_mass`` (n, 3);
        - ``rotation``, ``origin``, ``spread`` (n,), ``standoff`` (n,) (back-off actually
          applied), ``joint_angles`` (n, 3, 2) (proximal and distal angle of each finger);
        - ``tactile`` (n, 30, 7) and ``taxel_names`` (30,) when ``sensor="tactile"``;
        - ``feature_names``, ``target_names``, ``link_names``, ``hand``, ``DESCR``.

    (X, y) : tuple
        When ``return_X_y`` is True.

    See Also
    --------
    skcontact.datasets._grasp_quality.grasp_quality : The label's quality metric.

    Notes
    -----
    Generation is deterministic given ``random_state``. The default 2000 grasps take a few
    tens of seconds (the compiled geometry kernels are cached after their first use; most of
    the time goes to the 6-D convex hulls of the quality metric).

    Examples
    --------
    >>> from skcontact.datasets import make_grasping
    >>> data = make_grasping(n_samples=20, random_state=0)
    >>> len(data.contacts), data.contacts.n_features, data.target.shape
    (20, 6, (20,))
    >>> X, y = make_grasping(n_samples=5, sensor="tactile", random_state=0, return_X_y=True)
    >>> X.shape
    (5, 30, 7)
    """
    n = int(n_samples)
    mu = float(mu)
    n_edges = int(n_edges)
    eps_thr, vol_thr = _check_non_negative_pair(thresholds, "thresholds")
    object_types = tuple(object_types)
    if not object_types or any(t not in OBJECT_TYPES for t in object_types):
        raise ValueError(f"object_types must be a non-empty subset of {OBJECT_TYPES}.")
    lo, hi = _check_non_negative_pair(size_range, "size_range")
    if not 0 < lo <= hi:
        raise ValueError(f"size_range must satisfy 0 < low <= high, got {size_range!r}.")
    if approach == "auto":
        approach = "top_side" if sensor == "tactile" else "uniform"
    if approach_offset is None:
        approach_offset = 0.025 if approach == "top_side" else 0.05
    approach_offset = float(approach_offset)
    standoff_probability = float(standoff_probability)
    max_standoff = float(max_standoff)
    com_offset = float(com_offset)
    rng = check_random_state(random_state)
    hand = REFLEX_LIKE if sensor == "tactile" else BARRETT_LIKE

    # ---- scene sampling (all random draws happen here, in a fixed order)
    kinds, size = _sample_objects(rng, n, object_types, (lo, hi))
    params = 0.5 * size
    direction = _sample_approach(rng, n, approach)
    rotation, e1, e2 = _palm_rotations(direction, rng.uniform(0.0, 2.0 * np.pi, size=n))
    radius = approach_offset * np.sqrt(rng.uniform(size=n))
    beta = rng.uniform(0.0, 2.0 * np.pi, size=n)
    com = com_offset * _sample_in_unit_shape(rng, kinds) * params
    targets = radius[:, None] * (np.cos(beta)[:, None] * e1 + np.sin(beta)[:, None] * e2)
    backs_off = rng.uniform(size=n) < standoff_probability
    standoff_draw = np.where(backs_off, rng.uniform(0.0, max_standoff, size=n), 0.0)
    spread = rng.uniform(hand.spread_range[0], hand.spread_range[1], size=n)
    forces = rng.uniform(0.5, 1.5, size=(n, 7))
    noise_seed = rng.randint(np.iinfo(np.int32).max)

    # ---- simulation
    base, closing, sign, hp = hand_arrays(hand)
    origins, angles, touching, pts, nrms, links, counts, standoff = simulate_grasps(
        kinds.astype(np.int64),
        np.ascontiguousarray(params),
        np.ascontiguousarray(rotation),
        np.ascontiguousarray(targets),
        standoff_draw,
        spread,
        base,
        closing,
        sign,
        hp,
        _PATCH_TOL,
        _PATCH_MIN,
    )
    mask = np.arange(MAX_CONTACTS)[None, :] < counts[:, None]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    p_obj = pts[mask]
    n_obj = nrms[mask]
    contact_links = links[mask]
    sample = np.repeat(np.arange(n), counts)

    # ---- labels from the object-frame contacts
    # the maximum radius is measured from the centre of mass (GraspIt's getMaxRadius)
    rmax = max_radius(kinds, params, com)
    epsilon = np.zeros(n)
    volume = np.zeros(n)
    for i in range(n):
        a, b = offsets[i], offsets[i + 1]
        if b > a:
            q = grasp_quality(p_obj[a:b], n_obj[a:b], com[i], float(rmax[i]), mu, n_edges)
            epsilon[i], volume[i] = q
    target = ((epsilon >= eps_thr) & (volume >= vol_thr)).astype(np.int64)

    # ---- palm frame: p_palm = R^T (p - o)
    p_palm = np.einsum("nji,nj->ni", rotation[sample], p_obj - origins[sample])
    n_palm = np.einsum("nji,nj->ni", rotation[sample], n_obj)
    metadata = {"rotation": rotation, "origin": origins, "center_of_mass": com}
    contacts = ContactSets(np.hstack([p_palm, n_palm]), offsets, metadata=metadata)
    contacts_object = ContactSets(np.hstack([p_obj, n_obj]), offsets, metadata=dict(metadata))

    data = Bunch(
        contacts=contacts,
        contacts_object=contacts_object,
        contact_links=contact_links,
        target=target,
        epsilon=epsilon,
        volume=volume,
        object_type=np.array(OBJECT_TYPES)[kinds],
        object_size=size,
        object_params=params,
        max_radius=rmax,
        center_of_mass=com,
        rotation=rotation,
        origin=origins,
        spread=spread,
        standoff=standoff,
        joint_angles=angles,
        feature_names=["x", "y", "z", "nx", "ny", "nz"],
        target_names=np.array(["failure", "success"]),
        link_names=list(LINK_NAMES),
        hand=hand.name,
    )
    if sensor == "tactile":
        data.tactile, data.taxel_names = _tactile(
            hand, kinds, params, rotation, origins, spread, angles, touching, forces, noise_seed
        )
    counts_f = counts.astype(float)
    data.DESCR = _DESCR_TEMPLATE.format(
        n_samples=n,
        sensor=sensor,
        hand=hand.name,
        eps_thr=eps_thr,
        vol_thr=vol_thr,
        mu=mu,
        balance=float(target.mean()),
        med_count=float(np.percentile(counts_f, 50, method="nearest")),
        lo_count=float(np.percentile(counts_f, 5, method="nearest")),
        hi_count=float(np.percentile(counts_f, 95, method="nearest")),
        size_lo=100 * lo,
        size_hi=100 * hi,
        approach=approach,
        n_edges=n_edges,
    )
    if return_X_y:
        return (data.tactile if sensor == "tactile" else contacts), target
    return data


def _tactile(hand, kinds, params, rotation, origins, spread, angles, touching, forces, seed):
    """Simulated taxel arrays (palm frame) of a ReFlex-like hand."""
    base, closing, sign, hp = hand_arrays(hand)
    prox = np.array(hand.proximal_taxels, dtype=np.float64)
    dist = np.array(hand.distal_taxels, dtype=np.float64)
    segments = np.array(hand.palm_segments, dtype=np.float64)
    pos, nrm, gap = _taxel_kernel(
        kinds.astype(np.int64),
        np.ascontiguousarray(params),
        np.ascontiguousarray(rotation),
        np.ascontiguousarray(origins),
        spread,
        np.ascontiguousarray(angles),
        base,
        closing,
        sign,
        hp,
        prox,
        dist,
        segments,
    )
    n_prox, n_dist, n_seg = len(prox), len(dist), len(segments)
    per_finger = n_prox + n_dist
    # hand part of every taxel: finger i proximal -> 1 + 2i, distal -> 2 + 2i, palm -> 0
    part = np.concatenate(
        [np.r_[np.full(n_prox, 1 + 2 * i), np.full(n_dist, 2 + 2 * i)] for i in range(3)]
        + [np.zeros(n_seg, dtype=int)]
    )
    force = forces[:, part] * touching[:, part]
    reading = _TAXEL_GAIN * force * np.clip(1.0 - gap / _TAXEL_RANGE, 0.0, 1.0)
    reading += np.random.RandomState(seed).normal(0.0, _TAXEL_NOISE, size=reading.shape)
    pos_palm = np.einsum("nji,ntj->nti", rotation, pos - origins[:, None, :])
    nrm_palm = np.einsum("nji,ntj->nti", rotation, nrm)
    tactile = np.concatenate([pos_palm, nrm_palm, reading[:, :, None]], axis=2)
    names = [
        f"f{i + 1}_{'proximal' if j < n_prox else 'distal'}_{j if j < n_prox else j - n_prox}"
        for i in range(3)
        for j in range(per_finger)
    ] + [f"palm_{k}" for k in range(n_seg)]
    return tactile, np.array(names)
