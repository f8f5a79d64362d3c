"""Shi–Malik spectral clustering of contact distributions (paper Section 2.5).

:class:`SpectralContactClustering` clusters samples from a kernel matrix: it computes the
eigenvectors of the random-walk graph Laplacian ``L = I - D^-1 K`` with the smallest
eigenvalues, runs k-means on the rows of the eigenvector matrix and, with
``n_clusters="auto"``, chooses the number of clusters with the paper's heuristic (many
clusterings with a random number of clusters, each scored by how well it agrees with the
kernel, the best one kept). :func:`clustering_score` is that score as a plain function.
"""

import itertools
import math
import numbers
from typing import ClassVar

import numpy as np
import scipy.linalg
from joblib import Parallel, delayed, effective_n_jobs
from numba import njit
from sklearn.base import BaseEstimator, ClusterMixin, _fit_context
from sklearn.metrics.pairwise import PAIRWISE_KERNEL_FUNCTIONS, pairwise_kernels
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.validation import validate_data

from ._estimator import CachedParamNamesMixin, is_kernel
from ._kernel_input import fit_kernel_gram, inherit_input_tags, reject_bool_params

__all__ = ["SpectralContactClustering", "clustering_score"]

# Lloyd iterations per k-means run; a run stops earlier as soon as no label changes.
_MAX_ITER = 300
# Width (in one-hot columns) of the blocks of partitions scored with one matrix product.
_SCORE_BLOCK_COLUMNS = 512


# --------------------------------------------------------------------------------------
# Compiled k-means (greedy k-means++ seeding + Lloyd iterations)
# --------------------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def _sqdist(E, i, centers, c, k):
    s = 0.0
    for j in range(k):
        diff = E[i, j] - centers[c, j]
        s += diff * diff
    return s


@njit(cache=True, nogil=True)
def _kmeans_plusplus(E, k, centers):
    """Greedy k-means++ seeding on the first ``k`` columns of ``E`` (numba RNG)."""
    n = E.shape[0]
    closest = np.empty(n)
    cand_dist = np.empty(n)
    best_dist = np.empty(n)
    first = np.random.randint(0, n)
    for j in range(k):
        centers[0, j] = E[first, j]
    pot = 0.0
    for i in range(n):
        closest[i] = _sqdist(E, i, centers, 0, k)
        pot += closest[i]
    n_local = 2 + int(math.log(k)) if k > 1 else 1
    for c in range(1, k):
        if pot <= 0.0:
            # Every point coincides with a chosen centre: any point is as good as another.
            pick = np.random.randint(0, n)
            for j in range(k):
                centers[c, j] = E[pick, j]
            continue
        best_pot = np.inf
        best_idx = -1
        for _ in range(n_local):
            r = np.random.random() * pot
            cum = 0.0
            idx = -1
            last_positive = -1
            for i in range(n):
                if closest[i] > 0.0:
                    last_positive = i
                cum += closest[i]
                if cum > r:
                    idx = i
                    break
            if idx == -1:
                idx = last_positive
            new_pot = 0.0
            for i in range(n):
                s = 0.0
                for j in range(k):
                    diff = E[i, j] - E[idx, j]
                    s += diff * diff
                cand_dist[i] = min(closest[i], s)
                new_pot += cand_dist[i]
            if new_pot < best_pot:
                best_pot = new_pot
                best_idx = idx
                best_dist[:] = cand_dist
        for j in range(k):
            centers[c, j] = E[best_idx, j]
        closest[:] = best_dist
        pot = best_pot


@njit(cache=True, nogil=True)
def _assign(E, k, centers, labels, dist):
    """Assign every row to its nearest centre; return the number of changed labels."""
    n = E.shape[0]
    changed = 0
    for i in range(n):
        best = np.inf
        best_c = 0
        for c in range(k):
            s = _sqdist(E, i, centers, c, k)
            if s < best:
                best = s
                best_c = c
        if labels[i] != best_c:
            changed += 1
            labels[i] = best_c
        dist[i] = best
    return changed


@njit(cache=True, nogil=True)
def _kmeans_once(E, k, max_iter, labels):
    """One k-means run on the first ``k`` columns of ``E``; returns the inertia."""
    n = E.shape[0]
    centers = np.zeros((k, k))
    sums = np.zeros((k, k))
    counts = np.zeros(k, dtype=np.int64)
    dist = np.empty(n)
    _kmeans_plusplus(E, k, centers)
    labels[:] = -1
    _assign(E, k, centers, labels, dist)
    for _ in range(max_iter):
        sums[:] = 0.0
        counts[:] = 0
        for i in range(n):
            c = labels[i]
            counts[c] += 1
            for j in range(k):
                sums[c, j] += E[i, j]
        # Relocate empty clusters to the points farthest from their centres.
        for c in range(k):
            if counts[c] > 0:
                continue
            far = -1
            far_d = -1.0
            for i in range(n):
                if counts[labels[i]] > 1 and dist[i] > far_d:
                    far_d = dist[i]
                    far = i
            if far == -1 or far_d <= 0.0:
                continue
            old = labels[far]
            counts[old] -= 1
            for j in range(k):
                sums[old, j] -= E[far, j]
                sums[c, j] = E[far, j]
            counts[c] = 1
            labels[far] = c
            dist[far] = -1.0
        for c in range(k):
            if counts[c] > 0:
                for j in range(k):
                    centers[c, j] = sums[c, j] / counts[c]
        if _assign(E, k, centers, labels, dist) == 0:
            break
    inertia = 0.0
    for i in range(n):
        inertia += dist[i]
    return inertia


@njit(cache=True, nogil=True)
def _canonical_relabel(labels, k, out):
    """Renumber clusters 0, 1, ... in order of first appearance."""
    mapping = np.full(k, -1, dtype=np.int64)
    nxt = 0
    for i in range(labels.shape[0]):
        lab = labels[i]
        if mapping[lab] == -1:
            mapping[lab] = nxt
            nxt += 1
        out[i] = mapping[lab]


@njit(cache=True, nogil=True)
def _kmeans_trials(E, kappas, seeds, n_init, max_iter, labels_out, inertia_out):
    """Run ``n_init`` k-means restarts for every trial, keep the lowest inertia per trial.

    The first restart is always stored, so that every trial's labels are written even when
    no inertia is finite (the caller then refuses the embedding).
    """
    n = E.shape[0]
    labels = np.empty(n, dtype=np.int64)
    for t in range(kappas.shape[0]):
        k = kappas[t]
        np.random.seed(seeds[t])
        best = np.inf
        for r in range(n_init):
            inertia = _kmeans_once(E, k, max_iter, labels)
            if r == 0 or inertia < best:
                best = inertia
                _canonical_relabel(labels, k, labels_out[t])
        inertia_out[t] = best


def _run_kmeans_trials(E, kappas, seeds, n_init, n_jobs):
    """k-means on ``E[:, :kappa]`` for every trial, split over joblib threads."""
    n_trials = kappas.shape[0]
    # Initialised (not np.empty): no trial can leave its row unwritten.
    labels = np.zeros((n_trials, E.shape[0]), dtype=np.int64)
    inertia = np.full(n_trials, np.inf)
    n_chunks = min(effective_n_jobs(n_jobs), n_trials)
    if n_chunks <= 1:
        _kmeans_trials(E, kappas, seeds, n_init, _MAX_ITER, labels, inertia)
        return labels, inertia
    bounds = np.linspace(0, n_trials, n_chunks + 1).astype(np.int64)

    def run(lo, hi):
        # Slices of the output arrays are views: the compiled code fills them in place.
        _kmeans_trials(
            E, kappas[lo:hi], seeds[lo:hi], n_init, _MAX_ITER, labels[lo:hi], inertia[lo:hi]
        )

    Parallel(n_jobs=n_chunks, prefer="threads")(
        delayed(run)(lo, hi) for lo, hi in itertools.pairwise(bounds)
    )
    return labels, inertia


# --------------------------------------------------------------------------------------
# Scoring (the paper's heuristic)
# --------------------------------------------------------------------------------------


def _score_partitions_unchecked(K, partitions):
    """Scores of the rows of ``partitions`` (canonical labels 0..c-1) against ``K``.

    score = sum(1 - K) + sum over same-cluster pairs of (2 k_ij - 1)
          = sum(1 - K) + 2 * sum_c 1_c^T K 1_c - sum_c n_c^2,

    with ``1_c^T K 1_c`` read off one matrix product ``K @ S`` of ``K`` with the stacked
    one-hot matrices ``S`` of a block of partitions.
    """
    n = K.shape[0]
    base = float(n * n - K.sum())
    n_part = partitions.shape[0]
    scores = np.empty(n_part)
    widths = partitions.max(axis=1) + 1
    rows = np.arange(n)
    start = 0
    while start < n_part:
        stop = start
        width = 0
        while stop < n_part and (stop == start or width + widths[stop] <= _SCORE_BLOCK_COLUMNS):
            width += widths[stop]
            stop += 1
        offsets = np.concatenate(([0], np.cumsum(widths[start:stop])[:-1]))
        cols = partitions[start:stop] + offsets[:, None]  # (P, n) column of each sample
        S = np.zeros((n, width))
        S[np.broadcast_to(rows, cols.shape), cols] = 1.0
        G = K @ S  # (n, width): G[i, col(c)] = sum_{j in c} k_ij
        within = G[rows[None, :], cols].sum(axis=1)  # sum_c 1_c^T K 1_c per partition
        sizes_sq = (S.sum(axis=0) ** 2).reshape(-1)
        size_term = np.add.reduceat(sizes_sq, offsets)  # sum_c n_c^2 per partition
        scores[start:stop] = base + 2.0 * within - size_term
        start = stop
    return scores


def _score_partitions(K, partitions):
    """:func:`_score_partitions_unchecked` without overflow warnings (callers check the scores)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _score_partitions_unchecked(K, partitions)


def clustering_score(affinity, labels):
    """Score of a clustering under the paper's heuristic (Section 2.5).

    The score is the sum of all elements of the matrix ``K~`` with ``K~[i, j] = K[i, j]``
    if samples ``i`` and ``j`` are in the same cluster and ``1 - K[i, j]`` otherwise,
    summed over all ordered pairs including ``i == j``. It rewards placing similar samples
    together and dissimilar samples apart; with affinities in ``[0, 1]`` it lies between 0
    and ``n_samples ** 2``.

    Parameters
    ----------
    affinity : array-like of shape (n_samples, n_samples)
        Symmetric, finite, non-negative affinity (kernel) matrix.
    labels : array-like of shape (n_samples,)
        Cluster label of each sample (any hashable integer or string labels).

    Returns
    -------
    score : float
        ``sum(1 - K) + sum_{i, j same cluster} (2 K[i, j] - 1)``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.cluster import clustering_score
    >>> K = np.array([[1.0, 0.9, 0.1], [0.9, 1.0, 0.2], [0.1, 0.2, 1.0]])
    >>> round(clustering_score(K, [0, 0, 1]), 6)
    8.2
    >>> round(clustering_score(K, [0, 1, 2]), 6)
    6.6
    """
    K = _check_affinity(affinity, "affinity")
    labels = np.asarray(labels)
    if labels.shape != (K.shape[0],):
        raise ValueError(
            f"labels must have shape ({K.shape[0]},) to match the affinity matrix, "
            f"got {labels.shape}."
        )
    codes = np.unique(labels, return_inverse=True)[1].reshape(1, -1)
    return float(_check_scores(_score_partitions(K, codes), K)[0])


# --------------------------------------------------------------------------------------
# Validation helpers and the spectral embedding
# --------------------------------------------------------------------------------------


def _check_affinity(K, what):
    """Square, finite, non-negative and symmetric (within tolerance); returns float64 copy."""
    K = np.array(K, dtype=np.float64)
    if K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise ValueError(f"The {what} must be a square 2-D matrix, got shape {K.shape}.")
    if K.shape[0] == 0:
        raise ValueError(f"The {what} is empty: at least one sample is required.")
    bad = ~np.isfinite(K)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(
            f"The {what} has a non-finite entry for sample {i}: K[{i}, {j}] = {K[i, j]}."
        )
    scale = max(1.0, float(np.abs(K).max()))
    tol = 1e-12 * scale
    negative = K < -tol
    if negative.any():
        i, j = np.argwhere(negative)[0]
        raise ValueError(
            f"The {what} has a negative entry for sample {i}: K[{i}, {j}] = {K[i, j]:.6g}. "
            "Spectral clustering needs non-negative affinities (similarities)."
        )
    np.maximum(K, 0.0, out=K)
    asym = np.abs(K - K.T)
    limit = 1e-9 * scale + 1e-7 * np.abs(K)
    if (asym > limit).any():
        i, j = np.unravel_index(np.argmax(asym - limit), K.shape)
        raise ValueError(
            f"The {what} is not symmetric: for sample {i}, K[{i}, {j}] = {K[i, j]:.6g} "
            f"but K[{j}, {i}] = {K[j, i]:.6g}."
        )
    with np.errstate(over="ignore"):
        K += K.T
    if not np.isfinite(K).all():
        raise ValueError(
            f"The {what} has entries up to {scale:.3g}, which overflow when it is symmetrised; "
            "rescale it, e.g. divide it by its largest entry."
        )
    K *= 0.5
    return K


def _check_degrees(K):
    """Refuse an affinity whose row sums (degrees) overflow."""
    with np.errstate(over="ignore"):
        degree = K.sum(axis=1)
    bad = ~np.isfinite(degree)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"The affinity row sum of sample {i} overflows (entries up to "
            f"{float(K[i].max()):.3g}); rescale the affinity matrix, e.g. divide it by its "
            "largest entry."
        )


def _check_scores(scores, K):
    """Refuse clustering scores that overflow (affinities far outside [0, 1])."""
    if not np.isfinite(scores).all():
        raise ValueError(
            "The clustering score overflows: the affinities reach "
            f"{float(np.abs(K).max()):.3g}, but the score is meant for affinities in [0, 1]; "
            "rescale the affinity matrix, e.g. divide it by its largest entry."
        )
    return scores


def _random_walk_embedding(K, n_components):
    """Eigenvectors of ``L = I - D^-1 K`` with the ``n_components`` smallest eigenvalues.

    Solved through the symmetric matrix ``D^-1/2 K D^-1/2`` (``scipy.linalg.eigh``): if
    ``u`` is its eigenvector with eigenvalue ``mu`` then ``v = D^-1/2 u`` satisfies
    ``L v = (1 - mu) v``. Rows of zero degree receive a unit self-similarity first.
    Returns ``(eigenvalues of L ascending, V)``; each column of ``V`` has ``v^T D v = 1``
    and its largest-magnitude entry positive.
    """
    n = K.shape[0]
    degree = K.sum(axis=1)
    isolated = degree <= 0.0
    if isolated.any():
        K = K.copy()
        idx = np.flatnonzero(isolated)
        K[idx, idx] = 1.0
        degree[idx] = 1.0
    d_isqrt = 1.0 / np.sqrt(degree)
    M = K * d_isqrt[:, None] * d_isqrt[None, :]
    M = 0.5 * (M + M.T)
    mu, U = scipy.linalg.eigh(M, subset_by_index=[n - n_components, n - 1])
    mu = mu[::-1]
    V = U[:, ::-1] * d_isqrt[:, None]
    # Deterministic signs: the largest-magnitude entry of every column is positive.
    signs = np.sign(V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])])
    signs[signs == 0] = 1.0
    V = np.ascontiguousarray(V * signs)
    return 1.0 - mu, V


def _is_gram_transformer(kernel):
    """A kernel object: :func:`is_kernel`, or (clustering needs only the training Gram) an
    object with just ``fit_transform``."""
    return is_kernel(kernel) or (
        not isinstance(kernel, (str, type)) and callable(getattr(kernel, "fit_transform", None))
    )


class SpectralContactClustering(ClusterMixin, CachedParamNamesMixin, BaseEstimator):
    """Shi–Malik normalised-cut spectral clustering with automatic number of clusters.

    Implements Section 2.5 of Kroemer et al. (2018). From the kernel matrix ``K`` of the
    samples and its degrees ``D_ii = sum_j K_ij`` (self-similarity included), the
    estimator computes the ``kappa`` eigenvectors of the random-walk Laplacian
    ``L = I - D^-1 K`` with the smallest eigenvalues and runs k-means with ``kappa``
    clusters on the rows of that ``(n_samples, kappa)`` eigenvector matrix. The
    eigenvectors come from the equivalent symmetric problem ``D^-1/2 K D^-1/2 u = mu u``
    (``v = D^-1/2 u``, eigenvalue ``1 - mu``), solved once with :func:`scipy.linalg.eigh`
    for the largest ``kappa`` needed; smaller ``kappa`` reuse its leading columns.

    With ``n_clusters="auto"`` (the paper's heuristic) the clustering is repeated
    ``n_trials`` times with ``kappa`` drawn uniformly from the integers in
    ``n_clusters_range``. Each clustering is scored by the sum over all ordered pairs
    ``(i, j)``, including ``i == j``, of ``K_ij`` if ``i`` and ``j`` share a cluster and
    ``1 - K_ij`` otherwise (see :func:`clustering_score`); the best-scoring clustering is
    kept. Repeating the clustering also averages out unlucky k-means initialisations.

    Parameters
    ----------
    n_clusters : "auto" or int, default="auto"
        Number of clusters. ``"auto"`` selects it with the scoring heuristic above; an
        integer gives a single clustering with that many clusters (``n_init`` k-means
        restarts, lowest inertia kept).
    kernel : "precomputed", str, callable or kernel transformer, default="precomputed"
        How the affinity matrix is obtained from ``X``:

        - ``"precomputed"``: ``X`` is the ``(n_samples, n_samples)`` affinity matrix. It
          must be square, finite, non-negative and symmetric (to a relative tolerance of
          ``1e-7``; it is then symmetrised).
        - a kernel transformer, for example
          ``skcontact.BhattacharyyaKernel(sigma_p=0.035, sigma_n=0.35)``: any estimator
          whose ``fit_transform(X)`` returns the symmetric Gram matrix of ``X``. It is
          cloned before use (fitted copy in ``kernel_``), ``X`` is handed to it untouched
          (contact sets in any format the kernel accepts), and its parameters are tunable
          through this estimator, e.g. ``set_params(kernel__sigma_n=0.035)``.
        - the name of a scikit-learn pairwise kernel (``"rbf"``, ``"laplacian"``,
          ``"chi2"``, ...; see :func:`sklearn.metrics.pairwise.pairwise_kernels`) or a
          callable ``k(x, y) -> float``: ``X`` is an ``(n_samples, n_features)`` array.

        The resulting affinities must be non-negative; the score of ``"auto"`` is
        meaningful for affinities in ``[0, 1]`` (true of the Bhattacharyya and RBF kernels).
    kernel_params : dict, default=None
        Keyword arguments for a named or callable kernel (e.g. ``{"gamma": 0.5}``), or
        parameters set on the clone of a kernel transformer. Ignored for
        ``"precomputed"``.
    n_clusters_range : tuple of (int, int), default=(2, 10)
        Inclusive range ``(low, high)`` from which ``kappa`` is drawn when
        ``n_clusters="auto"``. ``high`` is lowered to ``n_samples`` when larger;
        ``low > n_samples`` is an error.
    n_trials : int, default=1500
        Number of clusterings evaluated when ``n_clusters="auto"`` (the paper uses 1500).
    random_state : int, RandomState instance or None, default=None
        Controls the draws of ``kappa`` and the k-means++ initialisations. Pass an int for
        reproducible results (identical for every ``n_jobs``).
    n_init : "auto" or int, default="auto"
        k-means restarts per clustering; the restart with the lowest inertia is kept.
        ``"auto"`` means 1 per trial when ``n_clusters="auto"`` (each of the ``n_trials``
        clusterings is one random initialisation, as in the paper, and the score picks
        among them) and 10 for an integer ``n_clusters``.
    n_jobs : int, default=None
        Number of threads for the k-means trials and for ``pairwise_kernels``. ``None``
        means 1 unless in a :obj:`joblib.parallel_backend` context, ``-1`` all processors.
        Results do not depend on it.

    Attributes
    ----------
    labels_ : ndarray of shape (n_samples,)
        Cluster of each sample, numbered ``0, 1, ...`` in order of first appearance.
    n_clusters_ : int
        Number of clusters in ``labels_``. This is the ``kappa`` of the selected
        clustering, unless the embedding has fewer distinct rows than ``kappa`` (e.g.
        duplicated samples), in which case k-means finds only that many clusters.
    score_ : float
        Score of ``labels_`` (the heuristic, see :func:`clustering_score`).
    embedding_ : ndarray of shape (n_samples, kappa)
        Rows of the eigenvector matrix that k-means clustered, for the selected ``kappa``:
        column ``c`` solves ``L v = eigenvalues_[c] v`` and is scaled so that
        ``v^T D v = 1``.
    eigenvalues_ : ndarray of shape (kappa_max,)
        The smallest eigenvalues of ``L`` in increasing order, for the largest ``kappa``
        used (the first ``kappa`` belong to ``embedding_``).
    affinity_matrix_ : ndarray of shape (n_samples, n_samples)
        The validated, symmetrised affinity matrix ``K`` (before any zero-degree fix).
    trial_n_clusters_ : ndarray of shape (n_trials,)
        ``kappa`` of every clustering tried (one entry for an integer ``n_clusters``).
    trial_scores_ : ndarray of shape (n_trials,)
        Score of every clustering tried, e.g. to plot score against ``kappa``.
    best_trial_ : int
        Index of the selected clustering in the trial arrays (the first one with the
        highest score).
    kernel_ : estimator
        Fitted clone of the kernel transformer (only when ``kernel`` is one).
    n_features_in_ : int
        Number of features seen during fit (array input only).
    feature_names_in_ : ndarray of shape (n_features_in_,)
        Names of features seen during fit, when ``X`` has string feature names.

    See Also
    --------
    clustering_score : The score used to select the clustering.
    sklearn.cluster.SpectralClustering : Spectral clustering with a fixed number of clusters.

    Notes
    -----
    *Disconnected graphs* need no special treatment: every connected component contributes
    one eigenvalue 0 of ``L`` whose eigenvectors are constant on components, so k-means
    separates components once ``kappa`` is at least their number.

    *Zero-degree samples* (a row of ``K`` that is entirely zero, which needs a zero
    diagonal) would make ``D^-1`` undefined. Such a sample is given a unit
    self-similarity ``K_ii = 1`` (degree 1) for the eigenproblem only, which makes it a
    connected component of its own: it becomes a singleton cluster whenever ``kappa`` is at
    least the number of components. ``affinity_matrix_`` and the scores use the
    unmodified matrix. A sample whose only similarity is to itself (e.g. an empty contact
    set under the Bhattacharyya convention ``k(∅, ∅) = 1``, ``k(∅, X) = 0``) is such a
    component already. When there are more components than ``kappa``, which of them
    k-means merges is arbitrary (but reproducible).

    k-means uses greedy k-means++ seeding and Lloyd iterations until no label changes (at
    most 300), compiled with numba. Clusters that become empty are re-seeded with the
    point farthest from its centre.

    References
    ----------
    O. Kroemer, S. Leischnig, S. Luettgen and J. Peters, "A Kernel-based Approach to
    Learning Contact Distributions for Robot Manipulation Tasks", Autonomous Robots, 2018.

    J. Shi and J. Malik, "Normalized Cuts and Image Segmentation", IEEE TPAMI, 2000.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.cluster import SpectralContactClustering
    >>> K = np.kron(np.eye(3), np.full((4, 4), 0.9)) + 0.05
    >>> np.fill_diagonal(K, 1.0)
    >>> model = SpectralContactClustering(n_trials=50, random_state=0).fit(K)
    >>> model.n_clusters_
    3
    >>> model.labels_
    array([0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2])

    Vector data with a named kernel and a fixed number of clusters:

    >>> X = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [5.1, 5.0]])
    >>> SpectralContactClustering(2, kernel="rbf", random_state=0).fit_predict(X)
    array([0, 0, 1, 1])
    """

    _parameter_constraints: ClassVar[dict] = {
        "n_clusters": [StrOptions({"auto"}), Interval(numbers.Integral, 1, None, closed="left")],
        "kernel": [
            StrOptions({"precomputed"} | set(PAIRWISE_KERNEL_FUNCTIONS)),
            callable,
            HasMethods(["fit", "transform"]),
            HasMethods(["fit_transform"]),
        ],
        "kernel_params": [dict, None],
        "n_clusters_range": [tuple, list],
        "n_trials": [Interval(numbers.Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
        "n_init": [StrOptions({"auto"}), Interval(numbers.Integral, 1, None, closed="left")],
        "n_jobs": [numbers.Integral, None],
    }

    def __init__(
        self,
        n_clusters="auto",
        *,
        kernel="precomputed",
        kernel_params=None,
        n_clusters_range=(2, 10),
        n_trials=1500,
        random_state=None,
        n_init="auto",
        n_jobs=None,
    ):
        self.n_clusters = n_clusters
        self.kernel = kernel
        self.kernel_params = kernel_params
        self.n_clusters_range = n_clusters_range
        self.n_trials = n_trials
        self.random_state = random_state
        self.n_init = n_init
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        if isinstance(self.kernel, str) and self.kernel == "precomputed":
            tags.input_tags.pairwise = True
        return inherit_input_tags(tags, self.kernel)

    # ----------------------------------------------------------------------------------

    def _resolve_options(self):
        """``(auto, n_init)`` after the checks the declared constraints cannot express."""
        reject_bool_params(self, ("n_clusters", "n_trials", "n_init"))
        auto = isinstance(self.n_clusters, str)
        if auto:
            rng = self.n_clusters_range
            ok = len(rng) == 2 and all(
                isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in rng
            )
            if not ok or not 1 <= rng[0] <= rng[1]:
                raise ValueError(
                    "n_clusters_range must be a pair of ints (low, high) with "
                    f"1 <= low <= high, got {rng!r}."
                )
        n_init = self.n_init
        if isinstance(n_init, str):
            n_init = 1 if auto else 10
        return auto, int(n_init)

    def _affinity(self, X):
        kernel = self.kernel
        if isinstance(kernel, str) and kernel == "precomputed":
            X = validate_data(self, X, dtype=np.float64, ensure_all_finite=False)
            return _check_affinity(X, "precomputed affinity matrix")
        if _is_gram_transformer(kernel):
            self.kernel_, K = fit_kernel_gram(kernel, X, params=self.kernel_params)
            return _check_affinity(K, f"Gram matrix returned by {type(kernel).__name__}")
        X = validate_data(self, X, dtype=np.float64)
        params = dict(self.kernel_params or {})
        K = pairwise_kernels(X, metric=kernel, filter_params=True, n_jobs=self.n_jobs, **params)
        return _check_affinity(K, f"affinity matrix computed with kernel={kernel!r}")

    @staticmethod
    def _check_inertia(inertia, E, K):
        """Refuse an embedding whose k-means distances overflow (no valid clustering)."""
        if np.isfinite(inertia).all():
            return
        degree = K.sum(axis=1)
        positive = degree[degree > 0]
        smallest = float(positive.min()) if positive.size else 0.0
        raise ValueError(
            "The spectral embedding cannot be clustered: its squared distances overflow "
            f"(entries up to {float(np.abs(E).max()):.3g}) because the affinity row sums are "
            f"as small as {smallest:.3g}. Rescale the affinity matrix (e.g. divide it by its "
            "largest entry) or use a kernel with larger values."
        )

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Cluster the samples of ``X``.

        Parameters
        ----------
        X : array-like, contact sets or affinity matrix
            ``(n_samples, n_samples)`` affinity matrix if ``kernel="precomputed"``;
            whatever the kernel transformer accepts (a ``ContactSets``, a list of
            ``(n_i, d)`` arrays or a NaN-padded array) if ``kernel`` is one; otherwise an
            ``(n_samples, n_features)`` array.
        y : None
            Ignored, present for API consistency.

        Returns
        -------
        self : SpectralContactClustering
            Fitted estimator.
        """
        auto, n_init = self._resolve_options()
        K = self._affinity(X)
        _check_degrees(K)
        n = K.shape[0]
        rng = check_random_state(self.random_state)
        if auto:
            low, high = (int(v) for v in self.n_clusters_range)
            if low > n:
                raise ValueError(
                    f"n_clusters_range={tuple(self.n_clusters_range)} needs at least {low} "
                    f"samples, got n_samples={n}."
                )
            high = min(high, n)
            kappas = rng.randint(low, high + 1, size=int(self.n_trials)).astype(np.int64)
        else:
            if self.n_clusters > n:
                raise ValueError(
                    f"n_clusters={self.n_clusters} exceeds the number of samples, n_samples={n}."
                )
            kappas = np.array([self.n_clusters], dtype=np.int64)
        seeds = rng.randint(np.iinfo(np.int32).max, size=kappas.shape[0]).astype(np.int64)

        eigenvalues, E = _random_walk_embedding(K, int(kappas.max()))
        labels, inertia = _run_kmeans_trials(E, kappas, seeds, n_init, self.n_jobs)
        self._check_inertia(inertia, E, K)

        # Identical partitions (frequent across trials) are scored once.
        unique, inverse = np.unique(labels, axis=0, return_inverse=True)
        scores = _check_scores(_score_partitions(K, unique), K)[inverse.reshape(-1)]

        best = int(np.argmax(scores))
        self.affinity_matrix_ = K
        self.eigenvalues_ = eigenvalues
        self.trial_n_clusters_ = kappas
        self.trial_scores_ = scores
        self.best_trial_ = best
        self.score_ = float(scores[best])
        self.labels_ = labels[best].copy()
        self.n_clusters_ = int(self.labels_.max()) + 1
        self.embedding_ = E[:, : kappas[best]].copy()
        return self

    def fit_predict(self, X, y=None):
        """Cluster ``X`` and return the cluster labels.

        Parameters
        ----------
        X : array-like, contact sets or affinity matrix
            See :meth:`fit`.
        y : None
            Ignored, present for API consistency.

        Returns
        -------
        labels : ndarray of shape (n_samples,)
            Cluster labels (``labels_``).
        """
        return self.fit(X, y).labels_

    def __sklearn_is_fitted__(self):
        return hasattr(self, "labels_")
