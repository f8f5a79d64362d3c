"""ContactSummaryFeatures against a per-set NumPy reference."""

import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from skcontact import ContactSets, ContactSummaryFeatures


def _reference(sets, count="log", mean=True, covariance=True):
    rows = []
    for x in sets:
        x = np.asarray(x, dtype=float)
        n, d = x.shape
        row = []
        if count == "log":
            row.append(np.log(1.0 + n))
        elif count == "raw":
            row.append(float(n))
        mu = x.mean(axis=0) if n else np.zeros(d)
        if mean:
            row += list(mu)
        if covariance:
            cov = np.zeros((d, d))
            for p in x:
                cov += np.outer(p - mu, p - mu)
            if n:
                cov /= n
            row += [cov[i, j] for i in range(d) for j in range(i, d)]
        rows.append(row)
    return np.array(rows, dtype=float).reshape(len(sets), -1)


def _sets(seed=0, d=3):
    rng = np.random.default_rng(seed)
    sizes = [0, 1, 2, 5, 0, 9, 3]
    return [rng.normal(loc=rng.normal(size=d) * 10, size=(n, d)) for n in sizes]


@pytest.mark.parametrize("count", ["log", "raw", "none"])
@pytest.mark.parametrize("mean", [True, False])
@pytest.mark.parametrize("covariance", [True, False])
def test_matches_reference(count, mean, covariance):
    sets = _sets()
    f = ContactSummaryFeatures(count=count, mean=mean, covariance=covariance).fit(sets)
    out = f.transform(sets)
    ref = _reference(sets, count, mean, covariance)
    assert out.shape == ref.shape
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12)
    assert len(f.get_feature_names_out()) == out.shape[1]
    assert np.all(np.isfinite(out))


def test_empty_sets_are_zero_rows():
    sets = [np.empty((0, 2)), np.empty((0, 2))]
    out = ContactSummaryFeatures().fit_transform(sets)
    np.testing.assert_array_equal(out, np.zeros((2, 1 + 2 + 3)))


def test_views_and_padded_input_give_the_same_rows():
    sets = _sets(1, d=6)
    X = ContactSets.from_list(sets)
    f = ContactSummaryFeatures().fit(X)
    full = f.transform(X)
    rows = [5, 0, 3]
    np.testing.assert_allclose(f.transform(X[rows]), full[rows], rtol=0, atol=1e-15)
    np.testing.assert_allclose(f.transform(X.to_padded()), full, rtol=0, atol=1e-15)


def test_far_away_set_covariance_is_accurate():
    # centring first keeps the covariance of a set far from the origin exact
    x = np.array([[1e6, 0.0], [1e6 + 1e-3, 0.0]])
    out = ContactSummaryFeatures(count="none", mean=False).fit_transform([x])
    np.testing.assert_allclose(out[0], [0.25e-6, 0.0, 0.0], rtol=1e-6)


def test_feature_names():
    f = ContactSummaryFeatures().fit([np.zeros((1, 2))])
    assert f.get_feature_names_out(["px", "nx"]).tolist() == [
        "log_count",
        "mean_px",
        "mean_nx",
        "cov_px_px",
        "cov_px_nx",
        "cov_nx_nx",
    ]
    with pytest.raises(ValueError, match="input_features has 1 names"):
        f.get_feature_names_out(["a"])


def test_rejects_bad_parameters_and_widths():
    with pytest.raises(ValueError, match="count"):
        ContactSummaryFeatures(count="sqrt").fit([np.zeros((1, 2))])
    with pytest.raises(ValueError, match="mean"):
        ContactSummaryFeatures(mean="yes").fit([np.zeros((1, 2))])
    f = ContactSummaryFeatures().fit([np.zeros((1, 2))])
    with pytest.raises(ValueError):
        f.transform([np.zeros((1, 3))])


def test_clone_pickle_and_pipeline():
    sets = _sets(2)
    y = np.array([0, 1, 0, 1, 0, 1, 1])
    f = ContactSummaryFeatures(count="raw")
    g = pickle.loads(pickle.dumps(clone(f).fit(sets)))
    np.testing.assert_array_equal(g.transform(sets), f.fit(sets).transform(sets))
    model = make_pipeline(ContactSummaryFeatures(), StandardScaler(), SVC()).fit(sets, y)
    assert model.predict(sets).shape == (7,)
