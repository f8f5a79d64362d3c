"""The cached grasp data set of the Jaco hand: :func:`make_hand_grasping`.

Runs one :class:`~skcontact.datasets.JacoGraspScene` trial per sample (objects and approaches
drawn from a seed), packs the contacts and labels into :class:`~skcontact.ContactSets`, and
caches the result in the data home, keyed by the arguments.
"""

from __future__ import annotations

import hashlib
import json
import numbers
import os
import time

import numpy as np
from sklearn.utils import Bunch, check_random_state
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from .._contact_sets import ContactSets
from ._base import _POSITIVE_INT
from ._jaco import FRICTION, TRAINING_OBJECTS, JacoGraspScene, _check_object

__all__ = ["make_hand_grasping"]

_CACHE_VERSION = 1


_DESCR = """\
.. _hand_grasping_dataset:

Grasps of the Kinova Jaco hand (dm-control) in MuJoCo, labelled by a lift-and-shake test
-------------------------------------------------------------------------------------------

**Data Set Characteristics:**

:Number of grasps: {n_samples}
:Hand: {hand} (``dm_control.entities.manipulators.kinova.JacoHand``, three fingers)
:Objects: {objects}
:Contacts: position on the object surface (3) and outward object normal (3), palm frame, metres
:Target: 1 = object still held after lifting 10 cm and shaking, else 0
:Class balance: {balance:.1%} held

**Scene.** One object (box, cylinder, sphere, capsule, an L of two boxes or a mug-like
cylinder with a capsule handle; see ``HAND_OBJECTS``) is a free body welded in place at the
origin; the hand hangs on a wrist driven by three stiff position servos. The open hand is
placed on a random approach: direction uniform on the sphere, roll uniform, aim point offset
laterally from the object's centre by up to 0.6 times its half extent, the grip site (between
the open fingertips: the palm frame's origin, third axis along the approach) up to 5 cm past
the object's surface, then backed off in 2 mm steps until the open hand does not touch it.

**Closing.** The three fingers close under their own velocity actuators (3 rad/s command,
1 N m force limit) for up to 1.2 s, until every finger stalls. The contacts are MuJoCo's
``data.contact`` between hand and object geoms at that moment: the point on the object's
surface (the contact point moved by half the penetration along the normal) and the normal
pointing out of the object, both in the palm frame; ``return_forces`` adds the normal forces.

**Label rule.** The weld is released, gravity switched on, the wrist lifted 10 cm in 0.3 s,
shaken (2 cm along x and y at 2.5 Hz, a figure eight) for 0.6 s and held still for 0.2 s, the
fingers still commanded to close. Held (1) iff the object's centre moved less than 3 cm in
the palm frame since the end of closing and it still touches the hand.

Physics: timestep 5 ms, ``implicitfast`` integrator, object friction {friction:g}.
"""


def _cache_path(data_home, key):
    from ._base import get_data_home

    folder = os.path.join(get_data_home(data_home), "hand_grasping")
    os.makedirs(folder, exist_ok=True)
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    return os.path.join(folder, f"jaco_{digest}.npz")


def _simulate(objects, n_samples, random_state, progress=None):
    rng = check_random_state(random_state)
    names = [objects[i] for i in rng.randint(len(objects), size=n_samples)]
    seeds = rng.randint(np.iinfo(np.int32).max, size=n_samples)
    rows = [None] * n_samples
    times = []
    for name in dict.fromkeys(names):
        scene = JacoGraspScene(name)
        for i in (i for i, nm in enumerate(names) if nm == name):
            approach = scene.sample_approaches(1, random_state=int(seeds[i]))[0]
            t0 = time.perf_counter()
            closed, held = scene.trial(approach)
            times.append(time.perf_counter() - t0)
            rows[i] = (closed, held)
    return names, rows, float(np.mean(times)) if times else 0.0


@validate_params(
    {
        "hand": [StrOptions({"jaco"})],
        "n_samples": [_POSITIVE_INT],
        "objects": ["array-like", None],
        "random_state": [Interval(numbers.Integral, 0, 2**32 - 1, closed="both")],
        "return_X_y": ["boolean"],
        "return_forces": ["boolean"],
        "data_home": [str, os.PathLike, None],
        "cache": ["boolean"],
    },
    prefer_skip_nested_validation=True,
)
def make_hand_grasping(
    hand="jaco",
    n_samples=200,
    *,
    objects=None,
    random_state=0,
    return_X_y=False,
    return_forces=False,
    data_home=None,
    cache=True,
):
    """Grasps of the Kinova Jaco hand on primitive and compound objects, simulated in MuJoCo.

    Each sample is one trial of :class:`JacoGraspScene`: a random approach, finger closing by
    the hand's actuators, the hand-object contacts at the end of closing (palm frame), and a
    lift-and-shake test. The label rule: 1 iff after lifting 10 cm and shaking, the object's
    centre moved less than 3 cm in the palm frame and it still touches the hand. Needs the
    ``hands`` extra (``dm-control`` and ``mujoco``). Results are cached in
    :func:`~skcontact.datasets.get_data_home` (folder ``hand_grasping``).

    Parameters
    ----------
    hand : {"jaco"}, default="jaco"
        The robot hand.
    n_samples : int, default=200
        Number of trials.
    objects : sequence of str, default=None
        Keys of :data:`HAND_OBJECTS` to sample from (uniformly per trial); None means
        :data:`TRAINING_OBJECTS`.
    random_state : int, default=0
        Seed of the objects and approaches (the physics is deterministic).
    return_X_y : bool, default=False
        Return ``(contacts, target)`` instead of a Bunch.
    return_forces : bool, default=False
        Add ``forces`` (a list of ``(n_i,)`` arrays of normal contact forces, newtons) to the
        Bunch.
    data_home : str, default=None
        Cache folder (see :func:`~skcontact.datasets.get_data_home`).
    cache : bool, default=True
        Read and write the cache.

    Returns
    -------
    data : Bunch
        ``contacts`` (:class:`~skcontact.ContactSets`, ``d = 6``, palm frame; metadata
        ``object`` (name), ``center_of_mass`` (palm frame), ``max_radius``, ``approach``
        (:meth:`GraspApproach.as_array`), ``origin`` (zeros) and ``rotation`` (identity:
        the palm frame)), ``target`` (int, 1 = held), ``objects`` (the object of every
        trial), ``seconds_per_trial`` (simulation time when generated), ``DESCR`` and,
        with ``return_forces``, ``forces``.
    (contacts, target) : tuple
        With ``return_X_y=True``.

    Examples
    --------
    >>> from skcontact.datasets import make_hand_grasping
    >>> data = make_hand_grasping(n_samples=4, random_state=0)  # doctest: +SKIP
    >>> data.contacts.metadata["object"][:2]  # doctest: +SKIP
    """
    objects = list(TRAINING_OBJECTS if objects is None else objects)
    if not objects:
        raise ValueError("objects must name at least one object of HAND_OBJECTS.")
    for name in objects:
        _check_object(name)
    key = {
        "version": _CACHE_VERSION,
        "hand": hand,
        "n_samples": n_samples,
        "objects": objects,
        "random_state": int(random_state),
    }
    path = _cache_path(data_home, key) if cache else None
    if path is not None and os.path.exists(path):
        with np.load(path, allow_pickle=False) as z:
            stored = {k: z[k] for k in z.files}
    else:
        names, rows, seconds = _simulate(objects, n_samples, int(random_state))
        counts = np.array([len(r[0].contacts) for r in rows])
        stored = {
            "points": np.concatenate([r[0].contacts for r in rows]).reshape(-1, 6),
            "forces": np.concatenate([r[0].forces for r in rows]),
            "counts": counts,
            "target": np.array([int(r[1]) for r in rows]),
            "objects": np.array(names),
            "center_of_mass": np.array([r[0].center_of_mass for r in rows]),
            "max_radius": np.array([r[0].max_radius for r in rows]),
            "approach": np.array([r[0].approach.as_array() for r in rows]),
            "seconds_per_trial": np.array(seconds),
        }
        if path is not None:
            np.savez(path, **stored)
    offsets = np.r_[0, np.cumsum(stored["counts"])]
    sets = [stored["points"][offsets[i] : offsets[i + 1]] for i in range(n_samples)]
    metadata = {
        "object": stored["objects"].astype(str),
        "center_of_mass": stored["center_of_mass"],
        "max_radius": stored["max_radius"],
        "approach": stored["approach"],
        "origin": np.zeros((n_samples, 3)),
        "rotation": np.broadcast_to(np.eye(3), (n_samples, 3, 3)).copy(),
    }
    X = ContactSets.from_list(sets, metadata=metadata, n_features=6)
    y = stored["target"].astype(int)
    if return_X_y:
        return X, y
    out = Bunch(
        contacts=X,
        target=y,
        objects=stored["objects"].astype(str),
        seconds_per_trial=float(stored["seconds_per_trial"]),
        DESCR=_DESCR.format(
            n_samples=n_samples,
            hand=hand,
            objects=", ".join(objects),
            balance=float(y.mean()),
            friction=FRICTION,
        ),
    )
    if return_forces:
        out["forces"] = [stored["forces"][offsets[i] : offsets[i + 1]] for i in range(n_samples)]
    return out
