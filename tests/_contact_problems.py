"""Small contact-set problems shared by several test modules."""

import numpy as np

from skcontact import ContactSets


def two_class_contact_sets(n=48, seed=0):
    """``n`` sets of 2..5 contacts (d = 6) whose positions shift by 2 cm with the label."""
    rng = np.random.default_rng(seed)
    y = np.arange(n) % 2
    sets = []
    for label in y:
        k = int(rng.integers(2, 6))
        centre = np.r_[0.02 * label, 0.0, 0.0]
        pos = centre + 0.01 * rng.normal(size=(k, 3))
        nrm = rng.normal(size=(k, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        sets.append(np.hstack([pos, nrm]))
    return ContactSets.from_list(sets), y


#: A bag-of-contacts dictionary of 8 words for the d = 6 problems above (positions in metres,
#: unit-scale normals).
BAG_WORDS = np.random.default_rng(5).normal(scale=[0.02] * 3 + [0.6] * 3, size=(8, 6))
