"""Kernel matrices and model selection on a dask.distributed cluster (joblib's dask backend).

A local cluster of two worker *processes* (loopback only) stands in for a real one: tasks
must travel by pickle and return their blocks, so in-place writes could not be correct.
"""

import numpy as np
import pytest
from joblib import parallel_config
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline

from skcontact import ContactSets
from skcontact.kernel_approximation import ContactNystroem
from skcontact.kernels import (
    BhattacharyyaKernel,
    NormalizedExpectedLikelihoodKernel,
    _engine,
    clear_cache,
)
from skcontact.kernels import _nel_engine as nel_engine
from skcontact.linear_model import KernelLogisticRegression

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(
            processes=True,
            n_workers=2,
            threads_per_worker=1,
            dashboard_address=None,
            host="127.0.0.1",
        ) as cluster,
        distributed.Client(cluster) as dask_client,
    ):
        yield dask_client


def _sets(n, seed=0, d=6):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 2, size=n)
    sets = []
    for c in labels:
        k = int(rng.integers(1, 8))
        centre = np.r_[0.03 * c, 0.0, 0.0, 0.0, 0.0, 1.0 - 0.5 * c][:d]
        sets.append(centre + rng.normal(scale=0.02, size=(k, d)))
    return ContactSets.from_list(sets, n_features=d), labels


def _remote_tasks(client, func):
    """Run ``func()`` and return its result and the number of tasks the cluster ran."""
    with distributed.get_task_stream(client) as stream:
        result = func()
    return result, len(stream.data)


@pytest.mark.slow
def test_gram_on_cluster_matches_serial(client, monkeypatch):
    X, _ = _sets(240, seed=1)
    Y, _ = _sets(50, seed=2)
    bhat = BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3, cache=False)
    nel = NormalizedExpectedLikelihoodKernel(sigma_p=0.02, sigma_n=0.3, cache=False)
    refs = [
        bhat.fit_transform(X),
        bhat.fit(X).transform(Y),
        nel.fit_transform(X),
        nel.fit(X).transform(Y),
    ]
    # Dispatch even these small matrices (the serial crossover is decided in this process).
    monkeypatch.setattr(_engine, "PARALLEL_MIN_PAIRS", 1)
    monkeypatch.setattr(nel_engine, "_SERIAL_PAIRS", 0)

    def run():
        with parallel_config(backend="dask"):
            return [
                bhat.fit_transform(X),
                bhat.fit(X).transform(Y),
                nel.fit_transform(X),
                nel.fit(X).transform(Y),
                BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3, cache=False, dtype=np.float32)
                .fit(X)
                .transform(X),
            ]

    got, n_tasks = _remote_tasks(client, run)
    assert n_tasks >= 8  # the blocks really ran on the cluster
    for g, r in zip(got[:4], refs):
        assert np.array_equal(g, r)
    assert got[4].dtype == np.float32 and np.array_equal(got[4], refs[0].astype(np.float32))


def test_grid_search_on_cluster_matches_serial(client):
    X, y = _sets(90, seed=3)
    pipe = make_pipeline(
        BhattacharyyaKernel(sigma_n=0.3), KernelLogisticRegression(kernel="precomputed")
    )
    grid = {
        "bhattacharyyakernel__sigma_p": [0.01, 0.04],
        "kernellogisticregression__C": [0.1, 10.0],
    }
    cv = StratifiedKFold(3, shuffle=True, random_state=0)
    clear_cache()
    serial = GridSearchCV(pipe, grid, cv=cv, n_jobs=1).fit(X, y)

    def run():
        with parallel_config(backend="dask"):
            return GridSearchCV(pipe, grid, cv=cv).fit(X, y)

    clear_cache()
    remote, n_tasks = _remote_tasks(client, run)
    assert n_tasks >= 2  # the 4 x 3 fits ran on the workers (joblib batches them)
    for key in ("mean_test_score", "split0_test_score", "split1_test_score", "split2_test_score"):
        assert np.array_equal(remote.cv_results_[key], serial.cv_results_[key])
    assert remote.best_params_ == serial.best_params_
    X_new, _ = _sets(20, seed=4)
    assert np.array_equal(remote.decision_function(X_new), serial.decision_function(X_new))


def test_nystroem_pipeline_on_cluster(client):
    from sklearn.linear_model import LogisticRegression

    X, y = _sets(120, seed=5)
    pipe = make_pipeline(
        ContactNystroem(BhattacharyyaKernel(sigma_n=0.3), n_components=30, random_state=0),
        LogisticRegression(),
    )
    grid = {"contactnystroem__kernel__sigma_p": [0.01, 0.04]}
    serial = GridSearchCV(pipe, grid, cv=3, n_jobs=1).fit(X, y)
    with parallel_config(backend="dask"):
        remote = GridSearchCV(pipe, grid, cv=3).fit(X, y)
    assert np.array_equal(
        remote.cv_results_["mean_test_score"], serial.cv_results_["mean_test_score"]
    )


def test_nested_gram_inside_cluster_tasks(client):
    # Folds of 700 sets: each worker computes the 700 x 700 root Gram (above the serial
    # crossover) inside its task, so the engine's blocks are dispatched from the worker
    # (joblib's nested dask backend) -- still identical to the serial search.
    X, y = _sets(700, seed=6)
    pipe = make_pipeline(
        BhattacharyyaKernel(sigma_n=0.3), KernelLogisticRegression(kernel="precomputed")
    )
    grid = {"bhattacharyyakernel__sigma_p": [0.01, 0.03]}
    cv = StratifiedKFold(2, shuffle=True, random_state=0)
    assert 700 * 701 // 2 >= _engine.PARALLEL_MIN_PAIRS
    clear_cache()
    serial = GridSearchCV(pipe, grid, cv=cv, n_jobs=1).fit(X, y)
    with parallel_config(backend="dask"):
        remote = GridSearchCV(pipe, grid, cv=cv, refit=False).fit(X, y)
    assert np.array_equal(
        remote.cv_results_["mean_test_score"], serial.cv_results_["mean_test_score"]
    )
