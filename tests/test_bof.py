"""Tests of the bag-of-contacts features and the exponential chi-squared kernel."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skcontact import ContactSets
from skcontact.kernels._bof import BagOfContacts, ExpChi2Kernel, soft_assignment


def _random_sets(rng, n=12, d=6, low=1, high=6):
    return [rng.normal(size=(int(rng.integers(low, high)), d)) for _ in range(n)]


def _two_class_sets(rng, n_per_class=20, d=6):
    """Class 0 contacts near -1, class 1 contacts near +1 in the first dimension."""
    sets, y = [], []
    for label in (0, 1):
        for _ in range(n_per_class):
            m = int(rng.integers(2, 7))
            pts = rng.normal(scale=0.4, size=(m, d))
            pts[:, 0] += 1.0 if label else -1.0
            sets.append(pts)
            y.append(label)
    return sets, np.array(y)


# --------------------------------------------------------------------------- BagOfContacts
def test_rows_are_proportions_and_empty_sets_give_zero_rows():
    rng = np.random.default_rng(0)
    sets = _random_sets(rng)
    sets[3] = np.empty((0, 6))
    bof = BagOfContacts(n_words=5, sigma_p=0.7, sigma_n=1.3, random_state=0).fit(sets)
    F = bof.transform(sets)
    assert F.shape == (12, 5)
    assert np.all(F >= 0)
    nonempty = np.array([len(s) > 0 for s in sets])
    np.testing.assert_allclose(F[nonempty].sum(axis=1), 1.0, rtol=1e-12)
    np.testing.assert_array_equal(F[3], 0.0)


def test_bias_feature_and_names():
    rng = np.random.default_rng(1)
    sets = _random_sets(rng)
    sets[0] = np.empty((0, 6))
    bof = BagOfContacts(n_words=4, bias=True, random_state=0).fit(sets)
    F = bof.transform(sets)
    assert F.shape == (12, 5)
    np.testing.assert_array_equal(F[:, -1], 1.0)
    np.testing.assert_array_equal(F[0, :-1], 0.0)
    names = bof.get_feature_names_out()
    assert names.tolist() == [f"bagofcontacts{j}" for j in range(4)] + ["bagofcontacts_bias"]
    no_bias = clone(bof).set_params(bias=False).fit(sets)
    np.testing.assert_allclose(no_bias.transform(sets), F[:, :-1])


def test_features_equal_hand_computation_on_a_fixed_dictionary():
    # Tiny dictionary set by hand; the paper's formula evaluated with plain Python loops.
    sets = [
        np.array([[0.0, 0.0], [1.0, 0.5]]),
        np.array([[2.0, -1.0]]),
        np.array([[0.3, 0.2], [0.1, 0.9], [-1.0, 2.0]]),
    ]
    bof = BagOfContacts(n_words=2, sigma0=[0.5, 2.0], random_state=0).fit(sets)
    words = [(0.0, 0.0), (1.0, 1.0), (2.0, -0.5)]
    bof.dictionary_ = np.array(words)
    bof.n_words_ = 3
    var = (0.25, 4.0)
    expected = []
    for s in sets:
        row = [0.0, 0.0, 0.0]
        for x in s:
            g = [math.exp(-0.5 * sum((x[k] - w[k]) ** 2 / var[k] for k in range(2))) for w in words]
            for j in range(3):
                row[j] += g[j] / (len(s) * sum(g))
        expected.append(row)
    np.testing.assert_allclose(bof.transform(sets), expected, rtol=1e-13, atol=1e-15)


def test_features_equal_numpy_formula_with_fitted_centres():
    rng = np.random.default_rng(2)
    sets = _random_sets(rng, n=15, d=3)
    bof = BagOfContacts(n_words=6, sigma_p=0.8, random_state=3).fit(sets)
    C = bof.dictionary_
    assert C.shape == (6, 3)
    var = np.full(3, 0.64)
    rows = []
    for s in sets:
        d2 = (((s[:, None, :] - C[None]) ** 2) / var).sum(axis=2)
        g = np.exp(-0.5 * d2)
        rows.append((g / g.sum(axis=1, keepdims=True)).mean(axis=0))
    np.testing.assert_allclose(bof.transform(sets), rows, rtol=1e-12)


def test_iso_structure_uses_position_and_normal_scales():
    rng = np.random.default_rng(4)
    sets = _random_sets(rng, n=10, d=6)
    bof = BagOfContacts(n_words=3, sigma_p=0.2, sigma_n=3.0, random_state=0).fit(sets)
    np.testing.assert_allclose(bof.variances_, [0.04] * 3 + [9.0] * 3)
    ard = BagOfContacts(n_words=3, sigma0=[0.2] * 3 + [3.0] * 3, random_state=0).fit(sets)
    np.testing.assert_allclose(ard.transform(sets), bof.transform(sets), rtol=1e-12)


def test_dictionary_is_kmeans_of_all_training_contacts():
    from sklearn.cluster import KMeans

    rng = np.random.default_rng(5)
    sets = _random_sets(rng, n=10, d=2)
    bof = BagOfContacts(n_words=4, random_state=7).fit(sets)
    km = KMeans(n_clusters=4, n_init="auto", random_state=np.random.RandomState(7))
    km.fit(np.concatenate(sets))
    np.testing.assert_allclose(bof.dictionary_, km.cluster_centers_)
    again = BagOfContacts(n_words=4, random_state=7).fit(sets)
    np.testing.assert_array_equal(again.dictionary_, bof.dictionary_)


def test_fewer_distinct_contacts_than_words_warns_and_reduces():
    sets = [np.zeros((3, 2)), np.ones((2, 2)), np.zeros((1, 2))]
    with pytest.warns(UserWarning, match="only 2 distinct"):
        bof = BagOfContacts(n_words=8, random_state=0).fit(sets)
    assert bof.n_words_ == 2
    assert bof.transform(sets).shape == (3, 2)
    assert len(bof.get_feature_names_out()) == 2


def test_zero_sigma_is_the_small_sigma_limit():
    rng = np.random.default_rng(6)
    # Coordinates on a coarse grid so that the limit is reached at a moderate sigma.
    sets = [rng.integers(-3, 4, size=(int(rng.integers(1, 5)), 2)).astype(float) for _ in range(8)]
    base = BagOfContacts(n_words=4, sigma0=[0.0, 0.0], random_state=0).fit(sets)
    hard = base.transform(sets)
    small = clone(base).set_params(sigma0=[1e-3, 1e-3]).fit(sets)
    np.testing.assert_allclose(small.transform(sets), hard, atol=1e-12)
    # One zero dimension: nearest words in that dimension, softmax in the other one.
    mixed = clone(base).set_params(sigma0=[0.0, 1.5]).fit(sets)
    near = clone(base).set_params(sigma0=[1e-4, 1.5]).fit(sets)
    np.testing.assert_allclose(mixed.transform(sets), near.transform(sets), atol=1e-9)
    assert np.all(np.isfinite(hard))


def test_soft_assignment_is_stable_at_extreme_scales():
    pts = np.array([[0.0, 0.0], [1e3, -1e3]])
    words = np.array([[0.0, 0.0], [1.0, 1.0]])
    tiny = soft_assignment(pts, words, np.array([1e-12, 1e-12]))
    assert np.all(np.isfinite(tiny))
    np.testing.assert_allclose(tiny.sum(axis=1), 1.0)
    np.testing.assert_allclose(tiny[0], [1.0, 0.0])
    huge = soft_assignment(pts, words, np.array([1e12, 1e12]))
    np.testing.assert_allclose(huge, 0.5, rtol=1e-6)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), data=st.data())
def test_features_invariant_to_permuting_contacts(seed, data):
    rng = np.random.default_rng(seed)
    sets = _random_sets(rng, n=6, d=3)
    bof = BagOfContacts(n_words=3, sigma_p=0.9, random_state=0).fit(sets)
    perms = [np.array(data.draw(st.permutations(range(len(s))))) for s in sets]
    permuted = [s[p] for s, p in zip(sets, perms)]
    np.testing.assert_allclose(bof.transform(permuted), bof.transform(sets), rtol=1e-12)


def test_accepts_all_input_formats():
    rng = np.random.default_rng(8)
    sets = _random_sets(rng, n=6, d=3)
    bof = BagOfContacts(n_words=3, random_state=0).fit(sets)
    cs = ContactSets.from_list(sets)
    F = bof.transform(sets)
    np.testing.assert_allclose(bof.transform(cs), F)
    np.testing.assert_allclose(bof.transform(cs.to_padded()), F)
    np.testing.assert_allclose(bof.transform(cs[[2, 0]]), F[[2, 0]])


def test_bad_input_errors():
    rng = np.random.default_rng(9)
    sets = _random_sets(rng, n=5, d=3)
    bof = BagOfContacts(n_words=2, random_state=0).fit(sets)
    with pytest.raises(ValueError, match="4 features.*3"):
        bof.transform([np.zeros((2, 4))])
    bad = [s.copy() for s in sets]
    bad[2][0, 1] = np.nan
    with pytest.raises(ValueError, match="sample 2"):
        bof.transform(bad)
    with pytest.raises(ValueError, match="every training set is empty"):
        BagOfContacts(n_words=2).fit([np.empty((0, 3)), np.empty((0, 3))])
    with pytest.raises(ValueError, match="sigma_p"):
        BagOfContacts(sigma_p=-1.0).fit(sets)
    with pytest.raises(ValueError, match="sigma0"):
        BagOfContacts(sigma0=[1.0, 2.0]).fit(sets)
    with pytest.raises(ValueError, match="n_words"):
        BagOfContacts(n_words=0).fit(sets)


def test_bof_pipeline_grid_search():
    rng = np.random.default_rng(10)
    X, y = _two_class_sets(rng)
    pipe = make_pipeline(
        BagOfContacts(n_words=6, sigma_p=0.5, sigma_n=0.5, bias=True, random_state=0),
        StandardScaler(),
        LogisticRegression(),
    )
    grid = {"bagofcontacts__sigma_p": [0.3, 1.0], "logisticregression__C": [0.1, 1.0]}
    search = GridSearchCV(pipe, grid, cv=StratifiedKFold(3, shuffle=True, random_state=0))
    search.fit(ContactSets.from_list(X), y)
    assert search.best_score_ > 0.85
    assert search.predict(X[:4]).shape == (4,)


def test_bof_and_exp_chi2_with_kernel_logistic_regression():
    import skcontact.linear_model as klr_mod

    rng = np.random.default_rng(11)
    X, y = _two_class_sets(rng)
    pipe = make_pipeline(
        BagOfContacts(n_words=6, sigma_p=0.5, sigma_n=0.5, random_state=0),
        ExpChi2Kernel(gamma=2.0),
        klr_mod.KernelLogisticRegression(kernel="precomputed"),
    )
    grid = {"bagofcontacts__sigma_p": [0.3, 1.0], "expchi2kernel__gamma": [0.5, 2.0]}
    search = GridSearchCV(pipe, grid, cv=StratifiedKFold(3, shuffle=True, random_state=0))
    search.fit(ContactSets.from_list(X), y)
    assert search.best_score_ > 0.85
    proba = search.predict_proba(X[:5])
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    linear = make_pipeline(
        BagOfContacts(n_words=6, sigma_p=0.5, sigma_n=0.5, random_state=0),
        StandardScaler(),
        klr_mod.KernelLogisticRegression(kernel="linear"),
    )
    gs = GridSearchCV(linear, {"kernellogisticregression__C": [0.1, 1.0]}, cv=3).fit(X, y)
    assert gs.best_score_ > 0.85


# --------------------------------------------------------------------------- ExpChi2Kernel
def _paper_exp_chi2(a, b):
    """k = exp(-sum_l (a_l - b_l)^2 / (0.5 (a_l + b_l))), terms with a_l + b_l = 0 skipped."""
    total = 0.0
    for al, bl in zip(a, b):
        if al + bl > 0:
            total += (al - bl) ** 2 / (0.5 * (al + bl))
    return math.exp(-total)


def test_exp_chi2_equals_paper_formula_with_gamma_2():
    rng = np.random.default_rng(12)
    sets = _random_sets(rng, n=9, d=3)
    sets[4] = np.empty((0, 3))
    F = BagOfContacts(n_words=5, sigma_p=0.6, random_state=0).fit_transform(sets)
    F[1, 2] = 0.0  # explicit zero bins on both sides of some pairs
    F[2, 2] = 0.0
    A, B = F[:4], F
    K = ExpChi2Kernel(gamma=2.0).fit(B).transform(A)
    expected = [[_paper_exp_chi2(a, b) for b in B] for a in A]
    np.testing.assert_allclose(K, expected, rtol=1e-12)
    np.testing.assert_allclose(ExpChi2Kernel(gamma=2.0).fit_transform(F).diagonal(), 1.0)


def test_exp_chi2_gamma_scales_the_exponent():
    rng = np.random.default_rng(13)
    F = rng.random((5, 4))
    k1 = ExpChi2Kernel(gamma=1.0).fit(F).transform(F)
    k3 = ExpChi2Kernel(gamma=3.0).fit(F).transform(F)
    np.testing.assert_allclose(k3, k1**3, rtol=1e-12)


def test_exp_chi2_rejects_negative_features():
    F = np.abs(np.random.default_rng(14).normal(size=(4, 3)))
    with pytest.raises(ValueError, match="training sample 2 .* feature 1"):
        bad = F.copy()
        bad[2, 1] = -0.5
        ExpChi2Kernel().fit(bad)
    kern = ExpChi2Kernel().fit(F)
    with pytest.raises(ValueError, match="input sample 0 .*StandardScaler"):
        kern.transform(-F[:1])
    with pytest.raises(ValueError, match="features"):
        kern.transform(F[:, :2])


def test_exp_chi2_after_scaler_fails_clearly():
    rng = np.random.default_rng(15)
    X, y = _two_class_sets(rng, n_per_class=6)
    pipe = make_pipeline(
        BagOfContacts(n_words=4, sigma_p=0.5, random_state=0), StandardScaler(), ExpChi2Kernel()
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="non-negative"):
            pipe.fit(X, y)


def test_given_dictionary_skips_kmeans_and_matches_soft_assignment():
    rng = np.random.default_rng(3)
    X = [rng.normal(size=(rng.integers(1, 5), 3)) for _ in range(12)]
    words = rng.normal(size=(5, 3))
    bof = BagOfContacts(dictionary=words, sigma_p=0.7, n_position_dims=3).fit(X)
    np.testing.assert_array_equal(bof.dictionary_, words)
    assert bof.n_words_ == 5
    F = bof.transform(X)
    for row, contacts in zip(F, X):
        d2 = ((contacts[:, None, :] - words[None]) ** 2).sum(-1) / 0.7**2
        w = np.exp(-0.5 * d2)
        w /= w.sum(axis=1, keepdims=True)
        np.testing.assert_allclose(row, w.mean(axis=0), rtol=1e-12)
    with pytest.raises(ValueError, match="dictionary must be"):
        BagOfContacts(dictionary=np.zeros((4, 6))).fit(X)


def test_huge_coordinates_refused_not_nan():
    # Issue #20 item 6: coordinates >= 1e153 gave all-NaN features with only RuntimeWarnings
    # (the Bhattacharyya kernel raises clearly at the same scale).
    import warnings

    rng = np.random.default_rng(0)
    huge = [rng.normal(size=(3, 6)) * 1e153 for _ in range(5)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=r"sample 0 .*too large.*Rescale"):
            BagOfContacts(n_words=4, random_state=0).fit_transform(huge)
        bof = BagOfContacts(n_words=4, random_state=0).fit(
            [rng.normal(size=(3, 6)) for _ in range(5)]
        )
        with pytest.raises(ValueError, match=r"sample 2 \(its contact 1\) is too large"):
            bof.transform(
                [np.zeros((1, 6)), np.empty((0, 6)), np.r_[np.zeros((1, 6)), huge[0][:1]]]
            )
        # A tiny sigma overflows the inverse variances the same way.
        tiny = BagOfContacts(n_words=4, sigma_p=1e-160, random_state=0).fit(huge[:2])
        with pytest.raises(ValueError, match="sample 0"):
            tiny.transform([np.ones((1, 6))])
        # Large but representable coordinates still give finite features summing to one.
        F = bof.transform([np.full((2, 6), 1e100), np.zeros((1, 6))])
        assert np.all(np.isfinite(F)) and np.allclose(F.sum(axis=1), 1.0)
