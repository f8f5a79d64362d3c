"""Tests of the interaction-types dataset."""

import numpy as np
import pytest

from skcontact import ContactSets
from skcontact.datasets._base import _difficulty
from skcontact.datasets._interactions import INTERACTION_TYPES, make_interactions


def test_deterministic_and_grouped():
    a = make_interactions(random_state=0)
    b = make_interactions(random_state=0)
    np.testing.assert_array_equal(a.contacts.points, b.contacts.points)
    assert a.target.tolist() == sorted(a.target.tolist())
    assert np.bincount(a.target).tolist() == [5] * 5
    assert a.target_names.tolist() == list(INTERACTION_TYPES)
    c = make_interactions(random_state=1)
    assert not np.array_equal(a.contacts.metadata["origin"], c.contacts.metadata["origin"])


def test_shapes_frames_and_scenes():
    data = make_interactions(n_per_type=3, random_state=2, return_scenes=True)
    X = data.contacts
    assert isinstance(X, ContactSets) and len(X) == 15 and X.n_features == 6
    assert np.all(X.counts > 10)
    np.testing.assert_array_equal(X.metadata["axis"], np.tile([0.0, 0.0, -1.0], (15, 1)))
    for i, scene in enumerate(data.scenes):
        assert scene["type"] == data.target_names[data.target[i]]
        np.testing.assert_allclose(X.metadata["origin"][i], scene["primary"][:, :3].mean(axis=0))
        # The secondary object rests on the table; the primary object does not touch it.
        assert scene["secondary"][:, 2].min() < 0.003
        assert scene["primary"][:, 2].min() > 0.003


def _normals(data, name):
    label = list(INTERACTION_TYPES).index(name)
    return [data.contacts[i][:, 3:] for i in np.flatnonzero(data.target == label)]


def test_contact_normals_reflect_the_interaction():
    data = make_interactions(n_per_type=4, random_state=3)
    for name in ("placing", "wiping"):
        for n in _normals(data, name):
            assert np.mean(n[:, 2]) < -0.95  # a flat face resting on a top
    for name in ("inserting", "pushing"):
        for n in _normals(data, name):
            assert np.mean(np.abs(n[:, 2])) < 0.15  # vertical contact faces
    for n in _normals(data, "inserting"):
        # Four sides of the peg: horizontal normals in all directions, mean close to zero.
        assert np.linalg.norm(n[:, :2].mean(axis=0)) < 0.3
    for n in _normals(data, "pushing"):
        assert np.linalg.norm(n[:, :2].mean(axis=0)) > 0.9  # one face
    placing_spread = np.mean(
        [np.degrees(np.arccos(-n[:, 2])).std() for n in _normals(data, "placing")]
    )
    for n in _normals(data, "cutting"):
        angles = np.degrees(np.arccos(np.clip(-n[:, 2], -1, 1)))
        # Normals fan around the knife's edge, from straight down to far sideways.
        assert angles.std() > 4 * placing_spread
        assert angles.max() > 40


@pytest.mark.slow
def test_not_solvable_by_a_trivial_rule():
    X, y = make_interactions(n_per_type=12, random_state=0, return_X_y=True)
    acc = _difficulty(X, y, seeds=(0,))
    assert acc["majority"] <= 0.25
    assert acc["summary"] >= acc["count"] + 0.25


def test_bad_parameters_raise():
    with pytest.raises(ValueError):
        make_interactions(0)
    with pytest.raises(ValueError):
        make_interactions(noise=np.inf)
