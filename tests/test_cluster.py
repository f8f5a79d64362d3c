"""Tests for skcontact.cluster (Shi–Malik spectral clustering, paper Section 2.5)."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.cluster import SpectralClustering
from sklearn.datasets import make_blobs
from sklearn.metrics import adjusted_rand_score
from sklearn.metrics.pairwise import rbf_kernel

from skcontact import cluster as cluster_module
from skcontact.cluster import SpectralContactClustering, clustering_score

# ------------------------------------------------------------------------------------
# Independent slow references
# ------------------------------------------------------------------------------------


def brute_force_score(K, labels):
    """The paper's score, literally: sum of all elements of K~ (double loop)."""
    n = len(labels)
    total = 0.0
    for i in range(n):
        for j in range(n):
            total += K[i, j] if labels[i] == labels[j] else 1.0 - K[i, j]
    return total


def planted_affinity(sizes, rng, within=(0.7, 1.0), between=(0.0, 0.15), diag=1.0):
    """Noisy block-diagonal affinity matrix with the given block sizes."""
    y = np.repeat(np.arange(len(sizes)), sizes)
    n = y.size
    same = y[:, None] == y[None, :]
    K = np.where(same, rng.uniform(*within, (n, n)), rng.uniform(*between, (n, n)))
    K = np.triu(K, 1)
    K = K + K.T
    np.fill_diagonal(K, diag)
    perm = rng.permutation(n)
    return K[np.ix_(perm, perm)], y[perm]


def random_walk_laplacian(K):
    return np.eye(K.shape[0]) - K / K.sum(axis=1)[:, None]


# ------------------------------------------------------------------------------------
# Planted clusters
# ------------------------------------------------------------------------------------


@settings(max_examples=15, deadline=None)
@given(
    sizes=st.lists(st.integers(3, 8), min_size=2, max_size=5),
    seed=st.integers(0, 2**31 - 1),
)
def test_planted_blocks_recovered_and_auto_picks_planted_number(sizes, seed):
    rng = np.random.RandomState(seed)
    K, y = planted_affinity(sizes, rng)
    model = SpectralContactClustering(n_trials=150, n_clusters_range=(2, 8), random_state=seed)
    model.fit(K)
    assert model.n_clusters_ == len(sizes)
    assert adjusted_rand_score(y, model.labels_) == 1.0
    assert_allclose(model.score_, brute_force_score(K, y))

    fixed = SpectralContactClustering(len(sizes), random_state=seed).fit(K)
    assert adjusted_rand_score(y, fixed.labels_) == 1.0
    assert fixed.n_clusters_ == len(sizes)


def test_planted_partition_beats_every_other_partition_of_small_problem():
    # For 7 samples, enumerate all set partitions: the heuristic's maximiser is the
    # planted one, and auto mode finds exactly that maximum.
    rng = np.random.RandomState(3)
    K, y = planted_affinity([3, 2, 2], rng)

    def partitions(n):
        if n == 0:
            yield []
            return
        for p in partitions(n - 1):
            for c in range(max(p, default=-1) + 2):
                yield [*p, c]

    best = max(partitions(7), key=lambda p: brute_force_score(K, p))
    assert adjusted_rand_score(y, best) == 1.0
    model = SpectralContactClustering(n_trials=100, n_clusters_range=(1, 7), random_state=0)
    model.fit(K)
    assert_allclose(model.score_, brute_force_score(K, best))


def test_vector_data_matches_sklearn_spectral_clustering():
    X, y = make_blobs(
        n_samples=90, centers=[[0, 0], [6, 0], [0, 6]], cluster_std=0.5, random_state=0
    )
    ours = SpectralContactClustering(
        3, kernel="rbf", kernel_params={"gamma": 0.5}, random_state=0
    ).fit_predict(X)
    ref = SpectralClustering(n_clusters=3, affinity="rbf", gamma=0.5, random_state=0).fit_predict(X)
    assert adjusted_rand_score(ref, ours) == 1.0
    assert adjusted_rand_score(y, ours) == 1.0
    # Named kernel and precomputed matrix give the same result.
    pre = SpectralContactClustering(3, random_state=0).fit_predict(rbf_kernel(X, gamma=0.5))
    assert_array_equal(pre, ours)


def test_callable_kernel():
    X, y = make_blobs(n_samples=30, centers=[[0, 0], [8, 8]], cluster_std=0.4, random_state=1)

    def k(a, b):
        return float(np.exp(-0.5 * np.sum((a - b) ** 2)))

    labels = SpectralContactClustering(2, kernel=k, random_state=0).fit_predict(X)
    assert adjusted_rand_score(y, labels) == 1.0


# ------------------------------------------------------------------------------------
# Score
# ------------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 15), n_labels=st.integers(1, 6), seed=st.integers(0, 2**31 - 1))
def test_clustering_score_matches_brute_force(n, n_labels, seed):
    rng = np.random.RandomState(seed)
    A = rng.uniform(size=(n, n))
    K = (A + A.T) / 2
    labels = rng.randint(n_labels, size=n) * 7 - 3  # arbitrary, non-contiguous labels
    assert_allclose(clustering_score(K, labels), brute_force_score(K, labels), rtol=1e-12)


def test_batched_partition_scores_match_brute_force(monkeypatch):
    # Many partitions with many clusters, and a tiny block width, so the one-hot products
    # are split into several blocks (including partitions wider than a block).
    monkeypatch.setattr(cluster_module, "_SCORE_BLOCK_COLUMNS", 7)
    rng = np.random.RandomState(0)
    n = 13
    A = rng.uniform(size=(n, n))
    K = (A + A.T) / 2
    parts = []
    for k in [1, 2, 3, 5, 9, 13, 4, 2, 11]:
        lab = rng.randint(k, size=n)
        lab = np.unique(lab, return_inverse=True)[1]
        parts.append(lab)
    parts = np.array(parts)
    scores = cluster_module._score_partitions(K, parts)
    assert_allclose(scores, [brute_force_score(K, p) for p in parts], rtol=1e-12)


def test_fitted_scores_consistent_with_brute_force():
    rng = np.random.RandomState(5)
    K, _ = planted_affinity([5, 6, 4], rng, within=(0.3, 0.9), between=(0.0, 0.5))
    model = SpectralContactClustering(n_trials=300, random_state=0).fit(K)
    assert_allclose(model.score_, brute_force_score(K, model.labels_))
    assert model.trial_scores_.shape == model.trial_n_clusters_.shape == (300,)
    assert model.score_ == model.trial_scores_.max()
    assert model.best_trial_ == int(np.argmax(model.trial_scores_))
    assert model.trial_n_clusters_[model.best_trial_] == model.embedding_.shape[1]
    assert model.trial_n_clusters_.min() >= 2
    assert model.trial_n_clusters_.max() <= 10
    for kappa in (2, 3, 7):
        fixed = SpectralContactClustering(kappa, n_init=3, random_state=1).fit(K)
        assert fixed.trial_n_clusters_.tolist() == [kappa]
        assert_allclose(fixed.score_, brute_force_score(K, fixed.labels_))
        assert_allclose(fixed.trial_scores_, [fixed.score_])


def test_trial_kappas_uniform_over_inclusive_range():
    K, _ = planted_affinity([4, 4, 4], np.random.RandomState(0))
    model = SpectralContactClustering(n_trials=900, n_clusters_range=(2, 4), random_state=0)
    model.fit(K)
    counts = np.bincount(model.trial_n_clusters_, minlength=5)
    assert counts[0] == counts[1] == 0
    assert all(250 <= c <= 350 for c in counts[2:])


def test_range_upper_bound_clipped_to_n_samples():
    K, _ = planted_affinity([2, 3], np.random.RandomState(0))
    model = SpectralContactClustering(n_trials=60, random_state=0).fit(K)
    assert model.trial_n_clusters_.max() == 5
    assert model.eigenvalues_.shape == (5,)


# ------------------------------------------------------------------------------------
# Embedding
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("zero_diagonal", [False, True])
def test_embedding_solves_random_walk_eigenproblem(zero_diagonal):
    rng = np.random.RandomState(0)
    n, kappa = 12, 4
    A = rng.uniform(size=(n, n))
    K = (A + A.T) / 2
    if zero_diagonal:
        np.fill_diagonal(K, 0.0)
    model = SpectralContactClustering(kappa, random_state=0).fit(K)
    E, lam = model.embedding_, model.eigenvalues_
    assert E.shape == (n, kappa)
    L = random_walk_laplacian(K)
    assert_allclose(L @ E, E * lam, atol=1e-10)
    # Independent reference: numpy's general (non-symmetric) eigensolver on L.
    w, V = np.linalg.eig(L)
    order = np.argsort(w.real)
    w, V = w.real[order], V.real[:, order]
    assert_allclose(lam, w[:kappa], atol=1e-10)
    for c in range(kappa):
        a = E[:, c] / np.linalg.norm(E[:, c])
        b = V[:, c] / np.linalg.norm(V[:, c])
        assert_allclose(abs(a @ b), 1.0, atol=1e-8)
    # D-orthonormal columns; deterministic sign (largest entry positive).
    D = np.diag(K.sum(axis=1))
    assert_allclose(E.T @ D @ E, np.eye(kappa), atol=1e-10)
    assert np.all(E[np.argmax(np.abs(E), axis=0), np.arange(kappa)] > 0)
    assert_allclose(lam[0], 0.0, atol=1e-12)


# ------------------------------------------------------------------------------------
# Disconnected graphs and zero-degree samples
# ------------------------------------------------------------------------------------


def test_exactly_disconnected_blocks():
    K = np.kron(np.eye(3), np.ones((4, 4)))
    y = np.repeat([0, 1, 2], 4)
    model = SpectralContactClustering(n_trials=100, random_state=0).fit(K)
    assert model.n_clusters_ == 3
    assert adjusted_rand_score(y, model.labels_) == 1.0
    assert_allclose(model.eigenvalues_[:3], 0.0, atol=1e-12)
    fixed = SpectralContactClustering(3, random_state=0).fit(K)
    assert adjusted_rand_score(y, fixed.labels_) == 1.0


def test_zero_degree_sample_becomes_singleton():
    rng = np.random.RandomState(1)
    K, y = planted_affinity([4, 5], rng, diag=0.0)
    # Append a sample with zero similarity to everything, itself included.
    n = K.shape[0]
    K = np.pad(K, ((0, 1), (0, 1)))
    y = np.append(y, 2)
    model = SpectralContactClustering(3, random_state=0).fit(K)
    assert np.all(np.isfinite(model.embedding_))
    assert adjusted_rand_score(y, model.labels_) == 1.0
    assert np.sum(model.labels_ == model.labels_[n]) == 1
    # The stored affinity and the score use the unmodified matrix.
    assert_array_equal(model.affinity_matrix_[n], 0.0)
    assert_allclose(model.score_, brute_force_score(K, model.labels_))
    # The Laplacian with the documented fix (unit self-similarity) is what was solved.
    K_fixed = K.copy()
    K_fixed[n, n] = 1.0
    assert_allclose(
        random_walk_laplacian(K_fixed) @ model.embedding_,
        model.embedding_ * model.eigenvalues_[:3],
        atol=1e-10,
    )
    auto = SpectralContactClustering(n_trials=200, random_state=0).fit(K)
    assert auto.n_clusters_ == 3
    assert adjusted_rand_score(y, auto.labels_) == 1.0


def test_empty_set_convention_row_is_singleton_in_auto_mode():
    # Bhattacharyya convention: k(empty, empty) = 1 and k(empty, X) = 0.
    rng = np.random.RandomState(2)
    K, y = planted_affinity([5, 5, 5], rng)
    K = np.pad(K, ((0, 1), (0, 1)))
    K[-1, -1] = 1.0
    y = np.append(y, 3)
    model = SpectralContactClustering(n_trials=200, random_state=0).fit(K)
    assert model.n_clusters_ == 4
    assert adjusted_rand_score(y, model.labels_) == 1.0


def test_all_zero_affinity_is_finite():
    model = SpectralContactClustering(n_trials=20, random_state=0).fit(np.zeros((5, 5)))
    assert np.all(np.isfinite(model.embedding_))
    assert_allclose(model.eigenvalues_, 0.0, atol=1e-12)
    assert model.labels_.shape == (5,)
    assert np.isfinite(model.score_)


def test_zero_diagonal_blocks_recovered():
    rng = np.random.RandomState(4)
    K, y = planted_affinity([6, 4, 5], rng, diag=0.0)
    model = SpectralContactClustering(n_trials=150, random_state=0).fit(K)
    assert model.n_clusters_ == 3
    assert adjusted_rand_score(y, model.labels_) == 1.0


def test_single_cluster_and_single_sample():
    K, _ = planted_affinity([3, 3], np.random.RandomState(0))
    model = SpectralContactClustering(1, random_state=0).fit(K)
    assert_array_equal(model.labels_, 0)
    assert model.n_clusters_ == 1
    one = SpectralContactClustering(1).fit(np.ones((1, 1)))
    assert_array_equal(one.labels_, [0])
    with pytest.raises(ValueError, match="n_samples=1"):
        SpectralContactClustering().fit(np.ones((1, 1)))


# ------------------------------------------------------------------------------------
# k-means
# ------------------------------------------------------------------------------------


def test_compiled_kmeans_on_blobs_and_degenerate_points():
    X, y = make_blobs(n_samples=200, centers=4, n_features=4, cluster_std=0.3, random_state=0)
    labels = np.empty((1, 200), dtype=np.int64)
    inertia = np.empty(1)
    cluster_module._kmeans_trials(
        np.ascontiguousarray(X), np.array([4]), np.array([0]), 5, 300, labels, inertia
    )
    assert adjusted_rand_score(y, labels[0]) == 1.0
    centers = np.array([X[labels[0] == c].mean(axis=0) for c in range(4)])
    assert_allclose(inertia[0], ((X - centers[labels[0]]) ** 2).sum(), rtol=1e-10)
    # Fewer distinct points than clusters: no crash, contiguous labels, duplicates together.
    P = np.repeat(np.array([[0.0, 0, 0], [1, 1, 1], [0, 0, 0]]), 4, axis=0)
    labels = np.empty((1, 12), dtype=np.int64)
    cluster_module._kmeans_trials(P, np.array([3]), np.array([1]), 2, 300, labels, inertia)
    assert set(np.unique(labels[0])) == {0, 1}
    assert adjusted_rand_score((P[:, 0] > 0).astype(int), labels[0]) == 1.0
    assert inertia[0] == 0.0


# ------------------------------------------------------------------------------------
# Determinism
# ------------------------------------------------------------------------------------


def test_random_state_determinism_and_n_jobs_invariance():
    rng = np.random.RandomState(7)
    K, _ = planted_affinity([6, 6, 6, 6], rng, within=(0.2, 0.9), between=(0.0, 0.6))
    a = SpectralContactClustering(n_trials=200, random_state=11).fit(K)
    b = SpectralContactClustering(n_trials=200, random_state=11).fit(K)
    c = SpectralContactClustering(n_trials=200, random_state=11, n_jobs=2).fit(K)
    for other in (b, c):
        assert_array_equal(a.labels_, other.labels_)
        assert_array_equal(a.trial_n_clusters_, other.trial_n_clusters_)
        assert_array_equal(a.trial_scores_, other.trial_scores_)
        assert_array_equal(a.embedding_, other.embedding_)
    d = SpectralContactClustering(n_trials=200, random_state=12).fit(K)
    assert not np.array_equal(a.trial_n_clusters_, d.trial_n_clusters_)
    state = np.random.RandomState(3)
    e = SpectralContactClustering(n_trials=50, random_state=state).fit(K)
    f = SpectralContactClustering(n_trials=50, random_state=np.random.RandomState(3)).fit(K)
    assert_array_equal(e.trial_scores_, f.trial_scores_)


def test_fit_predict_equals_labels_and_pickle_roundtrip():
    K, _ = planted_affinity([4, 4], np.random.RandomState(0))
    model = SpectralContactClustering(n_trials=30, random_state=0)
    labels = model.fit_predict(K)
    assert_array_equal(labels, model.labels_)
    assert labels.dtype == np.int64
    restored = pickle.loads(pickle.dumps(model))
    assert_array_equal(restored.labels_, labels)


# ------------------------------------------------------------------------------------
# Bad input
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "K, match",
    [
        (np.ones((3, 4)), "square"),
        (np.array([[1.0, np.nan], [np.nan, 1.0]]), "non-finite entry for sample 0"),
        (np.array([[1.0, 0.5, 0.1], [0.5, 1.0, np.inf], [0.1, np.inf, 1.0]]), "sample 1"),
        (np.array([[1.0, -0.5], [-0.5, 1.0]]), "negative entry for sample 0"),
        (np.array([[1.0, 0.2, 0.0], [0.2, 1.0, 0.3], [0.0, 0.9, 1.0]]), "not symmetric"),
    ],
)
def test_bad_precomputed_affinity(K, match):
    with pytest.raises(ValueError, match=match):
        SpectralContactClustering(2).fit(K)


def test_bad_precomputed_shapes_and_tolerances():
    with pytest.raises(ValueError):
        SpectralContactClustering(2).fit(np.ones(4))
    with pytest.raises(ValueError):
        SpectralContactClustering(2).fit(np.ones((0, 0)))
    # Round-off asymmetry and round-off negatives are accepted (then symmetrised/clipped).
    K, _ = planted_affinity([3, 3], np.random.RandomState(0))
    K_noisy = K.copy()
    K_noisy[0, 1] += 1e-12
    K_noisy[2, 5] = K_noisy[5, 2] = -1e-15
    model = SpectralContactClustering(2, random_state=0).fit(K_noisy)
    assert_allclose(model.affinity_matrix_, model.affinity_matrix_.T, atol=0)
    assert model.affinity_matrix_.min() >= 0.0


@pytest.mark.parametrize(
    "params, match",
    [
        ({"n_clusters": 0}, "n_clusters"),
        ({"n_clusters": "many"}, "n_clusters"),
        ({"n_clusters": 7}, "exceeds the number of samples"),
        ({"n_clusters_range": (3, 2)}, "n_clusters_range"),
        ({"n_clusters_range": (0, 2)}, "n_clusters_range"),
        ({"n_clusters_range": 4}, "n_clusters_range"),
        ({"n_clusters_range": (7, 9)}, "needs at least 7 samples"),
        ({"n_trials": 0}, "n_trials"),
        ({"n_init": 0}, "n_init"),
        ({"n_init": "best"}, "n_init"),
        ({"kernel": "no-such-kernel"}, "'kernel' parameter"),
    ],
)
def test_bad_parameters(params, match):
    K, _ = planted_affinity([3, 3], np.random.RandomState(0))
    with pytest.raises(ValueError, match=match):
        SpectralContactClustering(**params).fit(K if "kernel" not in params else K[:, :2])


def test_bad_parameter_types():
    K = np.eye(3)
    with pytest.raises(TypeError, match="n_clusters"):
        SpectralContactClustering(2.5).fit(K)
    with pytest.raises(TypeError, match="'kernel' parameter"):
        SpectralContactClustering(2, kernel=3).fit(K)
    with pytest.raises(TypeError, match="kernel_params"):
        SpectralContactClustering(2, kernel="rbf", kernel_params=[1]).fit(K)


def test_negative_vector_kernel_rejected():
    X = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="negative entry"):
        SpectralContactClustering(2, kernel="linear").fit(X)


def test_clustering_score_bad_labels():
    with pytest.raises(ValueError, match="labels must have shape"):
        clustering_score(np.eye(3), [0, 1])


# ------------------------------------------------------------------------------------
# Kernel-object mode (contact sets as lists of arrays)
# ------------------------------------------------------------------------------------


class MeanRBFKernel(TransformerMixin, BaseEstimator):
    """Test-local kernel transformer: RBF kernel between the means of the sets."""

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    def fit(self, X, y=None):
        self.means_ = np.array([np.asarray(s).mean(axis=0) for s in X])
        return self

    def transform(self, X):
        means = np.array([np.asarray(s).mean(axis=0) for s in X])
        return rbf_kernel(means, self.means_, gamma=self.gamma)


class NonSquareKernel(MeanRBFKernel):
    def transform(self, X):
        return super().transform(X)[:, :-1]


def make_sets(rng, n_per=6):
    centers = np.array([[0.0, 0, 0], [3, 0, 0], [0, 3, 0]])
    sets, y = [], []
    for c, center in enumerate(centers):
        for _ in range(n_per):
            sets.append(center + 0.1 * rng.standard_normal((rng.randint(1, 6), 3)))
            y.append(c)
    return sets, np.array(y)


def test_kernel_object_mode():
    rng = np.random.RandomState(0)
    sets, y = make_sets(rng)
    kernel = MeanRBFKernel(gamma=0.5)
    model = SpectralContactClustering(kernel=kernel, n_trials=100, random_state=0)
    assert model.get_params()["kernel__gamma"] == 0.5
    model.fit(sets)  # ragged list: must not go through validate_data
    assert model.n_clusters_ == 3
    assert adjusted_rand_score(y, model.labels_) == 1.0
    assert not hasattr(kernel, "means_")  # the kernel was cloned
    assert hasattr(model.kernel_, "means_")
    assert not hasattr(model, "n_features_in_")
    # Same answer as the precomputed Gram.
    gram = MeanRBFKernel(gamma=0.5).fit_transform(sets)
    pre = SpectralContactClustering(n_trials=100, random_state=0).fit(gram)
    assert_array_equal(pre.labels_, model.labels_)
    assert_allclose(pre.trial_scores_, model.trial_scores_)
    # Nested parameters are settable and survive clone.
    model.set_params(kernel__gamma=0.01)
    assert clone(model).get_params()["kernel__gamma"] == 0.01
    model.fit(sets)
    assert model.kernel_.gamma == 0.01
    assert_allclose(model.affinity_matrix_, MeanRBFKernel(gamma=0.01).fit_transform(sets))
    # kernel_params are applied to the clone only.
    kernel = MeanRBFKernel(gamma=0.5)
    with_params = SpectralContactClustering(
        kernel=kernel, kernel_params={"gamma": 2.0}, n_trials=10, random_state=0
    ).fit(sets)
    assert with_params.kernel_.gamma == 2.0 and kernel.gamma == 0.5


class PlainMeanKernel:
    """Duck-typed kernel: not a scikit-learn estimator, only ``fit_transform``."""

    def fit_transform(self, X):
        means = np.array([np.mean(s, axis=0) for s in X])
        return rbf_kernel(means, gamma=0.5)


def test_duck_typed_kernel_without_get_params():
    sets, y = make_sets(np.random.RandomState(1))
    model = SpectralContactClustering(kernel=PlainMeanKernel(), n_trials=100, random_state=0)
    model.fit(sets)
    assert adjusted_rand_score(y, model.labels_) == 1.0
    assert model.kernel_ is not model.kernel
    assert not model.__sklearn_tags__().input_tags.pairwise


def test_kernel_object_bad_gram():
    sets, _ = make_sets(np.random.RandomState(0), n_per=2)
    with pytest.raises(ValueError, match="square"):
        SpectralContactClustering(2, kernel=NonSquareKernel()).fit(sets)


def test_with_bhattacharyya_kernel_if_available():
    try:
        from skcontact.kernels import BhattacharyyaKernel
    except ImportError:
        pytest.skip("skcontact.kernels.BhattacharyyaKernel not available")
    rng = np.random.RandomState(0)
    sets, y = make_sets(rng)
    sets = [np.hstack([s * 0.01, np.tile([0.0, 0.0, 1.0], (len(s), 1))]) for s in sets]
    sets.append(np.empty((0, 6)))
    y = np.append(y, 3)
    model = SpectralContactClustering(
        kernel=BhattacharyyaKernel(sigma_p=0.005, sigma_n=0.35), n_trials=200, random_state=0
    )
    assert "kernel__sigma_n" in model.get_params()
    model.fit(sets)
    assert adjusted_rand_score(y, model.labels_) == 1.0


# ------------------------------------------------------------------------------------
# scikit-learn conventions
# ------------------------------------------------------------------------------------


def test_tags():
    assert SpectralContactClustering().__sklearn_tags__().input_tags.pairwise
    assert not SpectralContactClustering(kernel="rbf").__sklearn_tags__().input_tags.pairwise
    tags = SpectralContactClustering(kernel=MeanRBFKernel()).__sklearn_tags__()
    assert not tags.input_tags.pairwise


def test_sample_permutation_equivariance():
    # Permuting the samples permutes the partition (up to label names).
    rng = np.random.RandomState(9)
    K, _ = planted_affinity([5, 7, 6], rng)
    perm = rng.permutation(K.shape[0])
    a = SpectralContactClustering(n_trials=100, random_state=0).fit(K)
    b = SpectralContactClustering(n_trials=100, random_state=0).fit(K[np.ix_(perm, perm)])
    assert adjusted_rand_score(a.labels_[perm], b.labels_) == 1.0
    assert_allclose(a.score_, b.score_)


def test_labels_contiguous_first_appearance():
    rng = np.random.RandomState(8)
    K, _ = planted_affinity([3, 4, 5], rng)
    model = SpectralContactClustering(n_trials=50, random_state=0).fit(K)
    first_index = np.unique(model.labels_, return_index=True)[1]
    assert_array_equal(model.labels_[np.sort(first_index)], np.arange(model.n_clusters_))


def test_subnormal_affinity_gives_clear_error_not_uninitialised_labels():
    # Row sums of 1.2e-319 make every k-means distance overflow; the labels used to come
    # from uninitialised memory (values like 6984618091552903975).
    K = np.full((12, 12), 1e-320)
    for params in ({}, {"n_clusters": 3}):
        with pytest.raises(ValueError, match="Rescale the affinity matrix"):
            SpectralContactClustering(n_trials=20, random_state=0, **params).fit(K)
    # the same affinity, rescaled, is a valid single-block clustering
    labels = SpectralContactClustering(2, random_state=0).fit_predict(K / K.max())
    assert labels.shape == (12,) and set(labels.tolist()) <= {0, 1}


def test_kmeans_trials_write_labels_even_without_finite_inertia():
    from skcontact.cluster import _run_kmeans_trials

    # one cluster centred at 0 of points at +-1e200: every squared distance overflows
    E = np.full((6, 2), 1e200)
    E[::2] *= -1.0
    kappas = np.array([1, 1, 1], dtype=np.int64)
    seeds = np.arange(3, dtype=np.int64)
    labels, inertia = _run_kmeans_trials(E, kappas, seeds, 3, None)
    assert not np.isfinite(inertia).any()
    np.testing.assert_array_equal(labels, np.zeros((3, 6), dtype=np.int64))


def test_overflowing_affinities_raise_clearly():
    with pytest.raises(ValueError, match="overflow when it is symmetrised"):
        SpectralContactClustering(2, random_state=0).fit(np.full((6, 6), 1e308))
    with pytest.raises(ValueError, match="row sum of sample 0 overflows"):
        SpectralContactClustering(2, random_state=0).fit(np.full((6, 6), 5e307))
    K = np.full((6, 6), 1e300)
    with pytest.raises(ValueError, match="clustering score overflows"):
        SpectralContactClustering(n_trials=5, random_state=0).fit(K * 1e8 / 6)
    with pytest.raises(ValueError, match="clustering score overflows"):
        clustering_score(np.full((3, 3), 4e307), [0, 0, 1])
    # large but representable affinities still cluster, with a finite score
    model = SpectralContactClustering(n_trials=5, random_state=0).fit(K)
    assert np.isfinite(model.score_)
