"""Tests for kernel algebra, ContactCountKernel and multi-channel samples."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.utils import _safe_indexing

from skcontact import ContactSets
from skcontact._estimator import ContactTags, get_contact_tags
from skcontact.kernels import (
    BagOfContacts,
    BhattacharyyaKernel,
    ExpChi2Kernel,
    NormalizedExpectedLikelihoodKernel,
    cache_info,
    clear_cache,
)
from skcontact.kernels._channels import (
    ChannelKernel,
    MultiChannelContactSets,
    check_multichannel_contact_sets,
)
from skcontact.kernels._compose import (
    ConstantKernel,
    KernelOperatorsMixin,
    ProductKernel,
    ScaledKernel,
    SumKernel,
)
from skcontact.kernels._count import ContactCountKernel, ContactMomentsKernel
from skcontact.linear_model import KernelLogisticRegression

Bhatt = BhattacharyyaKernel
assert issubclass(Bhatt, KernelOperatorsMixin)


def _sets(seed, n=12, d=6, max_n=6, scale=0.05, min_n=0):
    rng = np.random.default_rng(seed)
    return ContactSets.from_list(
        [rng.normal(scale=scale, size=(int(rng.integers(min_n, max_n + 1)), d)) for _ in range(n)],
        n_features=d,
    )


def _copy(X):
    """A fresh dataset with the same sets (no shared provenance, so no cache reuse)."""
    return ContactSets.from_list(X.to_list(), n_features=X.n_features)


def _labelled(seed, n=40):
    """Sets whose class depends on both their spread and their size."""
    rng = np.random.default_rng(seed)
    y = np.arange(n) % 2
    sets = []
    for label in y:
        size = int(rng.integers(4, 8) if label else rng.integers(1, 4))
        sets.append(rng.normal(scale=0.02 + 0.04 * label, size=(size, 6)))
    return ContactSets.from_list(sets), y


def _bhatt_direct(X, Y=None, **params):
    k = BhattacharyyaKernel(cache=False, **params).fit(_copy(X))
    return k.transform(_copy(X) if Y is None else _copy(Y))


def _count_direct(X, Y, gamma):
    """Hand computation of the contact-count kernel."""
    out = np.empty((len(X), len(Y)))
    for a, x in enumerate(X):
        for b, z in enumerate(Y):
            diff = math.log(1 + x.shape[0]) - math.log(1 + z.shape[0])
            out[a, b] = math.exp(-gamma * diff * diff)
    return out


# ---------------------------------------------------------------------------------------------
# values
# ---------------------------------------------------------------------------------------------
def test_contact_count_kernel_matches_hand_computation():
    X, Y = _sets(0, n=9), _sets(1, n=5)
    k = ContactCountKernel(gamma=0.7)
    K = k.fit_transform(X)
    np.testing.assert_allclose(K, _count_direct(X, X, 0.7), rtol=1e-14, atol=0)
    np.testing.assert_allclose(k.transform(Y), _count_direct(Y, X, 0.7), rtol=1e-14, atol=0)
    assert np.all(K == K.T) and np.all(np.diag(K) == 1.0)
    # gamma = 0 is the constant kernel; empty sets are legal
    assert np.all(ContactCountKernel(gamma=0.0).fit_transform(X) == 1.0)
    assert 0 in X.counts


def _moments_direct(train, X, gamma, standardize=True):
    """Independent reference: numpy moments, training-set standardisation, RBF per pair."""

    def feats(sets):
        rows = []
        for x in sets:
            d = x.shape[1]
            if len(x):
                mu = x.mean(axis=0)
                cov = (x - mu).T @ (x - mu) / len(x)
            else:
                mu, cov = np.zeros(d), np.zeros((d, d))
            rows.append(np.concatenate([[len(x)], mu, cov[np.triu_indices(d)]]))
        return np.array(rows)

    F, G = feats(train), feats(X)
    if standardize:
        mean, std = F.mean(axis=0), F.std(axis=0)
        std[std < 1e-12] = 1.0
        F, G = (F - mean) / std, (G - mean) / std
    p = F.shape[1]
    out = np.empty((len(G), len(F)))
    for a in range(len(G)):
        for b in range(len(F)):
            out[a, b] = math.exp(-gamma / p * float(np.sum((G[a] - F[b]) ** 2)))
    return out


@pytest.mark.parametrize("standardize", [True, False])
def test_contact_moments_kernel_matches_reference(standardize):
    X, Y = _sets(20, n=10, d=3), _sets(21, n=4, d=3)
    k = ContactMomentsKernel(gamma=0.8, standardize=standardize)
    K = k.fit_transform(X)
    np.testing.assert_allclose(K, _moments_direct(X, X, 0.8, standardize), rtol=1e-10)
    np.testing.assert_allclose(k.transform(Y), _moments_direct(X, Y, 0.8, standardize), rtol=1e-10)
    assert np.all(K == K.T) and np.all(np.diag(K) == 1.0)


@pytest.mark.parametrize("standardize", [True, False])
def test_contact_moments_kernel_refuses_overflowing_moments(standardize):
    # #20 fuzz: a coordinate of 1e200 made the covariance inf and the Gram NaN, silently.
    X = [np.array([[1e200], [0.0]]), np.array([[1.0]])]
    with pytest.raises(ValueError, match="Sample 0: the moments of its contacts overflow"):
        ContactMomentsKernel(standardize=standardize).fit_transform(X)
    # large but representable moments still give finite values in [0, 1]
    K = ContactMomentsKernel(standardize=standardize).fit_transform(
        [np.array([[1e150], [0.0]]), np.array([[1.0]])]
    )
    assert np.all(np.isfinite(K)) and K.min() >= 0.0 and K.max() <= 1.0


def test_contact_moments_kernel_cache_respects_fold_scaling():
    """Folds of one dataset have different standardisations: cached values must not mix."""
    clear_cache()
    X = _sets(22, n=40, d=3)
    folds = [np.arange(0, 20), np.arange(20, 40), np.arange(0, 40, 2)]
    for rows in folds:
        train = X[rows]
        k = ContactMomentsKernel(gamma=1.5)
        got_train = k.fit_transform(train)
        got = k.transform(X)
        np.testing.assert_allclose(got_train, _moments_direct(train, train, 1.5), rtol=1e-10)
        np.testing.assert_allclose(got, _moments_direct(train, X, 1.5), rtol=1e-10)


@pytest.mark.parametrize("gamma", [-1.0, np.inf, np.nan])
def test_contact_count_kernel_rejects_bad_gamma(gamma):
    with pytest.raises(ValueError, match="gamma"):
        ContactCountKernel(gamma=gamma).fit(_sets(0))
    with pytest.raises(TypeError, match="gamma"):
        ContactCountKernel(gamma="1").fit(_sets(0))


def test_product_sum_scaled_equal_parts():
    X, Y = _sets(2), _sets(3, n=7)
    p1 = {"sigma_p": 0.02, "sigma_n": 0.3}
    p2 = {"sigma_p": 0.1, "sigma_n": 1.0}
    K1, K2 = _bhatt_direct(X, **p1), _bhatt_direct(X, **p2)
    T1, T2 = _bhatt_direct(X, Y, **p1), _bhatt_direct(X, Y, **p2)
    C, TC = _count_direct(X, X, 2.0), _count_direct(Y, X, 2.0)
    cases = [
        (ProductKernel(BhattacharyyaKernel(**p1), BhattacharyyaKernel(**p2)), K1 * K2, T1 * T2),
        (SumKernel(BhattacharyyaKernel(**p1), BhattacharyyaKernel(**p2)), K1 + K2, T1 + T2),
        (ScaledKernel(BhattacharyyaKernel(**p1), weight=2.5), 2.5 * K1, 2.5 * T1),
        (ProductKernel(BhattacharyyaKernel(**p1), ContactCountKernel(gamma=2.0)), K1 * C, T1 * TC),
        (SumKernel(BhattacharyyaKernel(**p1), ConstantKernel(0.3)), K1 + 0.3, T1 + 0.3),
    ]
    for kernel, K, T in cases:
        np.testing.assert_allclose(kernel.fit_transform(X), K, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(kernel.transform(Y), T, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(clone(kernel).fit(X).transform(X), K, rtol=1e-12, atol=1e-15)


def test_operators_build_the_composites():
    a, b = Bhatt(sigma_p=0.02), Bhatt(sigma_p=0.05, sigma_n=0.5)
    X = _sets(4)
    Ka, Kb = a.fit_transform(X), b.fit_transform(X)
    prod, total = a * b, a + b
    assert isinstance(prod, ProductKernel) and prod.k1 is a and prod.k2 is b
    assert isinstance(total, SumKernel)
    np.testing.assert_allclose(prod.fit_transform(X), Ka * Kb, rtol=1e-12)
    np.testing.assert_allclose(total.fit_transform(X), Ka + Kb, rtol=1e-12)
    for scaled in (2.0 * a, a * 2.0):
        assert isinstance(scaled, ScaledKernel) and scaled.weight == 2.0
        np.testing.assert_allclose(scaled.fit_transform(X), 2.0 * Ka, rtol=1e-12)
    np.testing.assert_allclose((a + 0.5).fit_transform(X), Ka + 0.5, rtol=1e-12)
    np.testing.assert_allclose((0.5 + a).fit_transform(X), Ka + 0.5, rtol=1e-12)
    assert (0 + a) is a
    np.testing.assert_allclose(sum([a, b]).fit_transform(X), Ka + Kb, rtol=1e-12)
    # composites compose further, and the count kernel has the operators itself
    nested = 3.0 * (a * ContactCountKernel(gamma=0.5)) + b
    expected = 3.0 * Ka * _count_direct(X, X, 0.5) + Kb
    np.testing.assert_allclose(nested.fit_transform(X), expected, rtol=1e-12)
    assert isinstance(ContactCountKernel() * a, ProductKernel)
    with pytest.raises(TypeError):
        a * "two"


def test_bad_parts_and_weights():
    X = _sets(5)
    with pytest.raises(ValueError, match=r"'weight' parameter .* range \[0.0, inf\)"):
        ScaledKernel(BhattacharyyaKernel(), weight=-1.0).fit(X)
    with pytest.raises(ValueError, match=r"'weight' parameter .* range \[0.0, inf\)"):
        ScaledKernel(BhattacharyyaKernel(), weight=-1.0).fit_transform(X)
    with pytest.raises(ValueError, match=r"'value' parameter .* range \[0.0, inf\)"):
        ConstantKernel(-0.1).fit(X)
    with pytest.raises(TypeError, match="'k2' parameter .* implementing 'fit' and 'transform'"):
        ProductKernel(BhattacharyyaKernel(), "rbf").fit(X)
    with pytest.raises(TypeError, match="'k2' parameter .* implementing 'fit' and 'transform'"):
        ProductKernel(BhattacharyyaKernel(), "rbf").fit_transform(X)
    with pytest.raises(TypeError, match="class"):
        SumKernel(BhattacharyyaKernel, BhattacharyyaKernel()).fit_transform(X)
    with pytest.raises(ValueError, match="5 features"):
        ProductKernel(BhattacharyyaKernel(), ContactCountKernel()).fit(X).transform(
            [np.zeros((1, 5))]
        )


# ---------------------------------------------------------------------------------------------
# parameters, clone, pickle, grid search
# ---------------------------------------------------------------------------------------------
def test_nested_params_get_set_clone():
    k = ProductKernel(BhattacharyyaKernel(sigma_p=0.02), ContactCountKernel(gamma=1.0))
    params = k.get_params(deep=True)
    assert params["k1__sigma_p"] == 0.02 and params["k2__gamma"] == 1.0
    k.set_params(k1__sigma_p=0.07, k2__gamma=3.0)
    assert k.k1.sigma_p == 0.07 and k.k2.gamma == 3.0
    s = ScaledKernel(k, weight=2.0)
    s.set_params(kernel__k1__sigma_n=0.9, weight=0.5)
    assert k.k1.sigma_n == 0.9 and s.weight == 0.5
    c = clone(s)
    assert c.kernel is not k and c.kernel.k1 is not k.k1
    assert c.get_params()["kernel__k1__sigma_p"] == 0.07
    assert not hasattr(c, "kernel_")
    X = _sets(6)
    # the fitted parts are clones: fitting does not touch the given parts
    s.fit(X)
    assert not hasattr(k.k1, "X_fit_") and hasattr(s.kernel_.k1_, "X_fit_")


def test_pickle_roundtrip():
    X, Y = _sets(7), _sets(8, n=4)
    k = SumKernel(
        ProductKernel(BhattacharyyaKernel(sigma_p=0.03), ContactCountKernel(gamma=0.4)),
        ScaledKernel(BhattacharyyaKernel(sigma_n=0.7), weight=0.5),
    ).fit(X)
    expected = k.transform(Y)
    k2 = pickle.loads(pickle.dumps(k))
    np.testing.assert_array_equal(k2.transform(Y), expected)
    assert k2.get_params()["k1__k2__gamma"] == 0.4


def test_views_pass_through_and_cached_values_equal_direct():
    clear_cache()
    X = _sets(9, n=30)
    train, test = X[np.arange(0, 30, 2)], X[np.arange(1, 30, 2)]
    k = ProductKernel(BhattacharyyaKernel(sigma_p=0.04), ContactCountKernel(gamma=0.8)).fit(train)
    # the parts received the view itself (provenance kept for their caches)
    assert k.k1_.X_fit_ is train and k.k2_.X_fit_ is train
    got = k.transform(test)
    expected = _bhatt_direct(train, test, sigma_p=0.04) * _count_direct(test, train, 0.8)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-300)
    # second call with another view of the same dataset slices the same cached matrices
    np.testing.assert_allclose(k.transform(X[:5]), k.transform(_copy(X[:5])), rtol=1e-12)


def test_grid_search_reaches_nested_params():
    X, y = _labelled(10)
    kernel = ProductKernel(BhattacharyyaKernel(sigma_p=0.05), ContactCountKernel(gamma=1.0))
    clf = KernelLogisticRegression(C=10.0, kernel=kernel)
    grid = {"kernel__k1__sigma_p": [0.01, 0.05], "kernel__k2__gamma": [0.0, 2.0]}
    search = GridSearchCV(clf, grid, cv=StratifiedKFold(3)).fit(X, y)
    assert set(search.best_params_) == set(grid)
    assert len(search.cv_results_["params"]) == 4
    best = search.best_estimator_.kernel_
    assert best.k1_.sigma_p == search.best_params_["kernel__k1__sigma_p"]
    assert best.k2_.gamma == search.best_params_["kernel__k2__gamma"]
    # the settings give different models: gamma reaches the kernel
    scores = search.cv_results_["mean_test_score"]
    assert len(set(np.round(scores, 12))) > 1 or search.best_score_ == 1.0
    # and a direct check that the nested parameter changes the fitted Gram matrix
    K0 = clone(kernel).set_params(k2__gamma=0.0).fit_transform(X)
    K2 = clone(kernel).set_params(k2__gamma=2.0).fit_transform(X)
    assert not np.allclose(K0, K2)
    # in a pipeline, the step name prefixes the nested name
    pipe = make_pipeline(kernel, KernelLogisticRegression(C=10.0))
    assert "productkernel__k2__gamma" in pipe.get_params()
    score = cross_val_score(pipe, X, y, cv=StratifiedKFold(3)).mean()
    assert 0.0 <= score <= 1.0


# ---------------------------------------------------------------------------------------------
# positive semi-definiteness
# ---------------------------------------------------------------------------------------------
@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(2, 25),
    sigma_p=st.floats(0.005, 0.2),
    gamma=st.floats(0.0, 5.0),
    weight=st.floats(0.0, 3.0),
)
def test_composites_stay_psd(seed, n, sigma_p, gamma, weight):
    X = _sets(seed, n=n, max_n=5, min_n=1)
    kernels = [
        ProductKernel(BhattacharyyaKernel(sigma_p=sigma_p), ContactCountKernel(gamma=gamma)),
        SumKernel(BhattacharyyaKernel(sigma_p=sigma_p), ContactCountKernel(gamma=gamma)),
        ProductKernel(BhattacharyyaKernel(sigma_p=sigma_p), ContactMomentsKernel(gamma=gamma)),
        ScaledKernel(
            ProductKernel(BhattacharyyaKernel(sigma_p=sigma_p), BhattacharyyaKernel(sigma_n=1.0)),
            weight=weight,
        ),
    ]
    for k in kernels:
        K = k.fit_transform(X)
        assert np.all(K == K.T)
        assert np.linalg.eigvalsh(K).min() > -1e-9 * n


# ---------------------------------------------------------------------------------------------
# multi-channel samples
# ---------------------------------------------------------------------------------------------
def _multichannel(seed, n=10):
    rng = np.random.default_rng(seed)
    hand = [rng.normal(scale=0.05, size=(int(rng.integers(1, 6)), 6)) for _ in range(n)]
    table = [rng.normal(scale=0.05, size=(int(rng.integers(0, 5)), 3)) for _ in range(n)]
    return MultiChannelContactSets({"hand": hand, "table": ContactSets.from_list(table)})


def test_multichannel_container_indexing_gives_views():
    X = _multichannel(11)
    assert len(X) == 10 and X.shape == (10,) and X.names == ("hand", "table")
    assert "hand" in X and "legs" not in X
    assert X["table"].n_features == 3 and X["hand"].n_features == 6
    sample = X[3]
    np.testing.assert_array_equal(sample["hand"], X["hand"][3])
    np.testing.assert_array_equal(sample["table"], X["table"][3])
    for key in ([4, 1, 1], slice(2, 7), np.arange(10) % 3 == 0):
        view = X[key]
        rows = np.arange(10)[key]
        assert isinstance(view, MultiChannelContactSets) and len(view) == len(rows)
        for name in X.names:
            assert view[name].is_view and view[name].source == X[name].source
            np.testing.assert_array_equal(view[name].indices, rows)
            for r, s in zip(rows, view[name]):
                np.testing.assert_array_equal(s, X[name][r])
    view = _safe_indexing(X, np.array([5, 0]))
    assert isinstance(view, MultiChannelContactSets)
    assert view["hand"].indices.tolist() == [5, 0]
    assert view.take([1])["table"].indices.tolist() == [0]
    assert [sorted(s) for s in X[:2]] == [["hand", "table"]] * 2
    assert "MultiChannelContactSets(n_samples=10" in repr(X)


def test_multichannel_container_errors():
    with pytest.raises(ValueError, match="'b' has 2 samples but channel 'a' has 1"):
        MultiChannelContactSets({"a": [np.zeros((1, 3))], "b": [np.zeros((1, 3))] * 2})
    with pytest.raises(TypeError, match="mapping"):
        MultiChannelContactSets([np.zeros((1, 3))])
    with pytest.raises(ValueError, match="at least one"):
        MultiChannelContactSets({})
    with pytest.raises(ValueError, match="channel 'a'.*sample 0"):
        MultiChannelContactSets({"a": [np.full((1, 3), np.nan)]})
    X = _multichannel(12)
    with pytest.raises(KeyError, match="no channel 'legs'"):
        X["legs"]
    with pytest.raises(ValueError, match="no channel 'legs'"):
        check_multichannel_contact_sets(X, names=["legs"])
    with pytest.raises(TypeError, match="MultiChannelContactSets"):
        check_multichannel_contact_sets(X["hand"])


def test_channel_kernel_equals_product_and_sum_of_channel_kernels():
    X = _multichannel(13)
    Y = _multichannel(14, n=4)
    hand, table = BhattacharyyaKernel(sigma_p=0.04), BhattacharyyaKernel(sigma_p=0.08)
    Kh = _bhatt_direct(X["hand"], sigma_p=0.04)
    Kt = _bhatt_direct(X["table"], sigma_p=0.08)
    Th = _bhatt_direct(X["hand"], Y["hand"], sigma_p=0.04)
    Tt = _bhatt_direct(X["table"], Y["table"], sigma_p=0.08)
    prod = ChannelKernel([("hand", hand), ("table", table)])
    np.testing.assert_allclose(prod.fit_transform(X), Kh * Kt, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(prod.transform(Y), Th * Tt, rtol=1e-12, atol=1e-300)
    total = ChannelKernel([("hand", hand), ("table", table)], combine="sum")
    np.testing.assert_allclose(total.fit(X).transform(Y), Th + Tt, rtol=1e-12, atol=1e-300)
    # dict input is converted; a dropped channel is left out
    raw = {"hand": X["hand"].to_list(), "table": X["table"].to_list()}
    dropped = ChannelKernel([("hand", hand), ("table", "drop")])
    np.testing.assert_allclose(dropped.fit_transform(raw), Kh, rtol=1e-12)
    assert [n for n, _ in dropped.kernels_] == ["hand"]


def test_channel_kernel_params_and_search():
    k = ChannelKernel([("hand", BhattacharyyaKernel()), ("table", ContactCountKernel())])
    params = k.get_params()
    assert "hand__sigma_p" in params and "table__gamma" in params and params["combine"] == "product"
    k.set_params(hand__sigma_p=0.5, table__gamma=2.0)
    assert k.named_kernels.hand.sigma_p == 0.5 and k.named_kernels.table.gamma == 2.0
    k2 = clone(k)
    assert k2.named_kernels.hand is not k.named_kernels.hand
    assert k2.get_params()["hand__sigma_p"] == 0.5
    k.set_params(table="drop")
    assert k.named_kernels.table == "drop"
    # grid search over channel parameters on multi-channel samples (views in every channel)
    X, y = _labelled(15)
    rng = np.random.default_rng(0)
    table = [rng.normal(scale=0.05, size=(2, 3)) for _ in range(len(X))]
    Xm = MultiChannelContactSets({"hand": X, "table": table})
    clf = KernelLogisticRegression(
        C=10.0,
        kernel=ChannelKernel([("hand", BhattacharyyaKernel()), ("table", BhattacharyyaKernel())]),
    )
    grid = {"kernel__hand__sigma_p": [0.01, 0.1], "kernel__table": ["drop", BhattacharyyaKernel()]}
    search = GridSearchCV(clf, grid, cv=StratifiedKFold(3)).fit(Xm, y)
    fitted = dict(search.best_estimator_.kernel_.kernels_)
    assert fitted["hand"].sigma_p == search.best_params_["kernel__hand__sigma_p"]
    assert search.best_estimator_.predict(Xm[:3]).shape == (3,)
    restored = pickle.loads(pickle.dumps(search.best_estimator_))
    np.testing.assert_array_equal(
        restored.predict_proba(Xm[:5]), search.best_estimator_.predict_proba(Xm[:5])
    )


def test_channel_kernel_validation():
    X = _multichannel(16)
    with pytest.raises(ValueError, match="Every channel is dropped"):
        ChannelKernel([("hand", "drop")]).fit(X)
    with pytest.raises(ValueError, match="not unique"):
        ChannelKernel([("hand", BhattacharyyaKernel()), ("hand", BhattacharyyaKernel())]).fit(X)
    with pytest.raises(ValueError, match="combine"):
        ChannelKernel([("hand", BhattacharyyaKernel())], combine="max").fit(X)
    with pytest.raises(ValueError, match="no channel 'legs'"):
        ChannelKernel([("legs", BhattacharyyaKernel())]).fit(X)
    with pytest.raises(TypeError, match="tuple"):
        ChannelKernel([BhattacharyyaKernel()]).fit(X)
    k = ChannelKernel([("hand", BhattacharyyaKernel())]).fit(X)
    with pytest.raises(ValueError, match="no channel 'hand'"):
        k.transform({"table": X["table"]})


# ----------------------------------------------------------------------------- declared tags
def _set_kernels():
    return [
        BhattacharyyaKernel(sigma_p=0.05, sigma_n=0.3),
        NormalizedExpectedLikelihoodKernel(sigma_p=0.05, sigma_n=0.3),
        ContactCountKernel(gamma=0.7),
        ContactMomentsKernel(gamma=0.4),
        ContactMomentsKernel(gamma=0.4, standardize=False),
        ConstantKernel(0.3),
        ProductKernel(BhattacharyyaKernel(sigma_p=0.05), ContactCountKernel()),
        SumKernel(ContactCountKernel(), ScaledKernel(BhattacharyyaKernel(), weight=2.0)),
    ]


def test_declared_tags():
    exact = ContactTags(set_kernel=True, exact_pairs=True)
    for kernel in (
        BhattacharyyaKernel(),
        NormalizedExpectedLikelihoodKernel(),
        ContactCountKernel(),
        ContactMomentsKernel(standardize=False),
        ConstantKernel(),
        BhattacharyyaKernel() * ContactCountKernel(),
        BhattacharyyaKernel() + 2.0 * ContactCountKernel(),
        ChannelKernel([("hand", BhattacharyyaKernel()), ("table", "drop")]),
    ):
        assert get_contact_tags(kernel) == exact, kernel
    moments = ContactTags(set_kernel=True, exact_pairs=False)
    assert get_contact_tags(ContactMomentsKernel()) == moments
    assert get_contact_tags(BhattacharyyaKernel() * ContactMomentsKernel()) == moments
    # A part that declares nothing makes the combination no set kernel.
    from sklearn.preprocessing import FunctionTransformer

    assert get_contact_tags(BhattacharyyaKernel() * FunctionTransformer()) == ContactTags()
    assert get_contact_tags(BagOfContacts()) == ContactTags()
    assert get_contact_tags(BagOfContacts(dictionary=np.zeros((2, 6)))) == ContactTags(rowwise=True)
    assert get_contact_tags(ExpChi2Kernel()) == ContactTags(feature_kernel=True)
    # The private hooks are gone: the tags are the one declaration.
    assert not hasattr(BagOfContacts(), "_skcontact_rowwise")
    assert not hasattr(ExpChi2Kernel(), "_skcontact_feature_kernel")


@pytest.mark.parametrize("kernel", _set_kernels(), ids=lambda k: type(k).__name__)
def test_exact_pairs_tag_means_folds_are_slices(kernel):
    # exact_pairs=True promises fit(X[a]).transform(X[b]) == fit_transform(X)[b][:, a].
    X = _copy(_sets(3, n=14, min_n=1))
    a, b = np.arange(0, 9), np.arange(5, 14)
    full = clone(kernel).fit_transform(_copy(X))
    fold = clone(kernel).fit(X[a]).transform(X[b])
    sliced = full[np.ix_(b, a)]
    if get_contact_tags(kernel).exact_pairs:
        np.testing.assert_array_equal(fold, sliced)
    else:
        assert not np.array_equal(fold, sliced)


# ----------------------------------------------------------------------------- pairwise
@pytest.mark.parametrize("kernel", _set_kernels()[:5], ids=lambda k: type(k).__name__)
def test_pairwise_equals_fit_transform_without_state_or_cache(kernel):
    X = _sets(4, n=10)  # contains empty sets
    Y = _sets(5, n=7, min_n=1)
    assert (X.counts == 0).any()
    clear_cache()
    probe = clone(kernel)
    state = dict(vars(probe))
    got = [probe.pairwise(X, Y), probe.pairwise(Y), probe.pairwise(X[2:8], X)]
    assert vars(probe) == state  # nothing fitted, nothing cached on the kernel
    info = cache_info()
    assert info["entries"] == 0 and info["misses"] == 0
    assert info["set_statistics"]["entries"] == 0
    np.testing.assert_array_equal(got[0], clone(kernel).fit(Y).transform(X))
    np.testing.assert_array_equal(got[1], clone(kernel).fit_transform(Y))
    np.testing.assert_array_equal(got[2], clone(kernel).fit(X).transform(X[2:8]))
    # Empty inputs, as transform: an empty (0, n) result; mismatched widths are refused.
    assert probe.pairwise(X[:0], Y).shape == (0, len(Y))
    assert probe.pairwise(X, Y[:0]).shape == (len(X), 0)
    with pytest.raises(ValueError, match="features"):
        probe.pairwise(X, [np.zeros((1, 5))])
    with pytest.raises(ValueError, match="sample 1"):
        probe.pairwise([np.zeros((1, 6)), np.full((1, 6), np.nan)])


def test_pairwise_dtype_and_parameter_validation():
    X, Y = _sets(6, n=9), _sets(7, n=5, min_n=1)
    for cls in (BhattacharyyaKernel, NormalizedExpectedLikelihoodKernel):
        k = cls(sigma_p=0.05, dtype=np.float32)
        K = k.pairwise(X, Y)
        assert K.dtype == np.float32
        np.testing.assert_array_equal(K, cls(sigma_p=0.05).pairwise(X, Y).astype(np.float32))
        with pytest.raises(ValueError, match="'sigma_p' parameter"):
            cls(sigma_p=-1.0).pairwise(X, Y)
    with pytest.raises(ValueError, match="'gamma' parameter"):
        ContactCountKernel(gamma=np.inf).pairwise(X)
