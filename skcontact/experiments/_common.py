"""Shared pieces of the experiments: the paper's grids, learning curves, figures."""

from __future__ import annotations

import contextlib
import os
import time

import numpy as np

from .._optional import import_optional, is_available
from .._progress import progress_label
from ._report import learning_curve_table

#: Why the numbers may differ from the paper's, said beside every experiment's dataset.
STAND_IN = (
    "physics-labelled stand-ins for the paper's unpublished robot data, so the numbers may "
    "differ from the paper's"
)


def curve_work(n_methods, n_sizes, n_folds, n_resamples):
    """One line: how many classifiers the learning curves of an experiment fit.

    Parameters
    ----------
    n_methods, n_sizes, n_folds, n_resamples : int
        Methods compared, training sizes, outer folds and training sets per fold and size.

    Returns
    -------
    str
        E.g. ``"3 methods x 2 sizes x 3 folds x 3 resamples = 54 classifiers ..."``.
    """
    total = n_methods * n_sizes * n_folds * n_resamples
    return (
        f"{n_methods} methods x {n_sizes} sizes x {n_folds} folds x {n_resamples} resamples "
        f"= {total} classifiers (each after its inner grid search)"
    )


#: The paper's ISO grid (Section 3.1.2): sigma_p in metres, sigma_n dimensionless.
PAPER_SIGMA_P = (0.005, 0.01, 0.025, 0.05, 0.10, 0.15)
PAPER_SIGMA_N = (0.05, 0.1, 0.25, 0.5, 1.0, 1.5)


@contextlib.contextmanager
def gram_cache_for(n_samples, n_settings, *, floor=512 * 2**20):
    """Raise the Gram cache limit so that one Gram per setting of an ``n_samples`` dataset fits.

    The protocol cycles through every grid setting for every drawn training set; a cache that
    holds all settings' whole-dataset Gram matrices computes each only once. The previous
    limit is restored afterwards.
    """
    from ..kernels import set_cache_limit

    needed = max(floor, int(1.1 * 8 * n_samples * n_samples * n_settings))
    previous = set_cache_limit(needed)
    try:
        yield
    finally:
        set_cache_limit(previous)


#: Rows reported beside the paper's methods (not in the paper).
BEYOND_PAPER = ("Recommended", "SVM summary")


def wants_beyond_paper(quick, beyond_paper):
    """Whether a run adds the :data:`BEYOND_PAPER` rows: ``beyond_paper``, or ``quick`` if None."""
    return bool(quick) if beyond_paper is None else bool(beyond_paper)


def beyond_paper_methods(X_with_metadata, X_in_frame, *, random_state, search="grid"):
    """The recommended classifier and the summary-feature SVM as (estimator, X, grid) triples.

    ``ContactClassifierCV`` gets the contacts with their frame metadata and chooses the frame
    itself; the SVM (count, mean and covariance features, standardised, RBF ``SVC``) gets the
    contacts in the paper's frame of the experiment.
    """
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    from .. import ContactClassifierCV, ContactSummaryFeatures

    svm_grid = {
        "svc__C": [0.3, 1.0, 3.0, 10.0, 30.0, 100.0],
        "svc__gamma": [0.003, 0.01, 0.03, 0.1, 0.3],
    }
    return {
        "Recommended": (
            ContactClassifierCV(search=search, random_state=random_state),
            X_with_metadata,
            None,
        ),
        "SVM summary": (
            make_pipeline(ContactSummaryFeatures(), StandardScaler(), SVC()),
            X_in_frame,
            svm_grid,
        ),
    }


def iso_param_grid(prefix, sigma_p=PAPER_SIGMA_P, sigma_n=PAPER_SIGMA_N):
    """GridSearchCV grid over ``<prefix>__sigma_p`` x ``<prefix>__sigma_n``."""
    return {f"{prefix}__sigma_p": list(sigma_p), f"{prefix}__sigma_n": list(sigma_n)}


def run_learning_curves(
    methods,
    y,
    *,
    train_sizes,
    cv,
    n_resamples,
    inner_cv,
    fix_params_above,
    n_jobs,
    random_state,
    progress,
):
    """Run :func:`contact_learning_curve` for several methods on the same splits.

    Parameters
    ----------
    methods : dict of str to (estimator, X, param_grid)
        Method name -> the estimator, its input and its grid (``None`` for no search).
    y : ndarray
        Labels shared by all methods.

    Returns
    -------
    curves : dict of str to learning-curve result
    seconds : dict of str to float
    """
    import joblib

    from ..model_selection import contact_learning_curve

    # Many small fits are dominated by Python-level work that threads cannot run in parallel:
    # with several jobs, worker processes are 2-3x faster here and give identical results.
    # The workers run without the Gram cache: the inner searches compute each drawn set's
    # Gram once per setting anyway, and a cache growing by gigabytes in a worker makes loky
    # restart it as a suspected memory leak.
    processes = n_jobs not in (None, 1)
    curves, seconds = {}, {}
    with (
        joblib.parallel_config(backend="loky" if processes else "threading"),
        _environment(SKCONTACT_CACHE_BYTES="0" if processes else None),
    ):
        for name, (estimator, X, grid) in methods.items():
            with progress_label(name):
                curves[name], seconds[name] = _one_curve(
                    contact_learning_curve,
                    estimator,
                    X,
                    y,
                    train_sizes=train_sizes,
                    n_resamples=n_resamples,
                    cv=cv,
                    param_grid=grid,
                    inner_cv=inner_cv,
                    fix_params_above=fix_params_above,
                    n_jobs=n_jobs,
                    random_state=random_state,
                    progress=progress,
                )
    return curves, seconds


@contextlib.contextmanager
def _environment(**values):
    """Set (or, for ``None``, leave alone) environment variables inside the block."""
    previous = {k: os.environ.get(k) for k, v in values.items() if v is not None}
    for key in previous:
        os.environ[key] = values[key]
    try:
        yield
    finally:
        for key, value in previous.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _one_curve(func, estimator, X, y, **kwargs):
    start = time.perf_counter()
    curve = func(estimator, X, y, **kwargs)
    return curve, time.perf_counter() - start


def curves_data(curves, seconds):
    """JSON-ready dictionary of several learning curves."""
    return {
        name: {
            "train_sizes": np.asarray(c.train_sizes).tolist(),
            "mean_accuracy": np.asarray(c.mean_accuracy).tolist(),
            "stderr_accuracy": np.asarray(c.stderr_accuracy).tolist(),
            "selected_params": [_plain(p) for p in c.selected_params],
            "seconds": seconds[name],
        }
        for name, c in curves.items()
    }


def _plain(record):
    out = {}
    for key, value in dict(record).items():
        if isinstance(value, dict):
            value = {k: _plain_value(v) for k, v in value.items()}
        else:
            value = _plain_value(value)
        out[key] = value
    return out


def _plain_value(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def accuracy_at(curve, size):
    """Mean accuracy (%) of a learning curve at one training size (``nan`` if absent)."""
    sizes = list(np.asarray(curve.train_sizes))
    if size not in sizes:
        return float("nan")
    return 100 * float(np.asarray(curve.mean_accuracy)[sizes.index(size)])


def save_learning_curve_figure(curves, path, title):
    """Plot learning curves with standard-error bars to ``path``; return ``path`` or ``None``.

    Returns ``None`` (and writes nothing) when matplotlib is not installed.
    """
    plt = agg_pyplot()
    if plt is None:
        return None
    from ..plotting import plot_learning_curves

    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    plot_learning_curves(curves, ax=ax)
    ax.legend(loc="best")  # curves of different methods may fill any corner
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def table_of(curves):
    """The learning-curve table (mean ± standard error, %)."""
    return learning_curve_table(curves)


def have_matplotlib():
    """Whether matplotlib can be imported (figures are skipped otherwise)."""
    return is_available("matplotlib")


def agg_pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend, or None without matplotlib.

    The experiments write figures to files, also on machines without a display.
    """
    if not have_matplotlib():
        return None
    matplotlib = import_optional("matplotlib", extra="plot", purpose="Experiment figures")
    matplotlib.use("Agg", force=False)
    return import_optional("matplotlib.pyplot", extra="plot", purpose="Experiment figures")


def learning_curve_result(
    name,
    curves,
    seconds,
    *,
    dataset,
    dataset_line="",
    paper,
    compare_at,
    paper_at,
    figure_title,
    output_dir,
    quick,
    start,
):
    """The :class:`ExperimentResult` of a learning-curve experiment.

    Parameters
    ----------
    name : str
        Experiment name (also the stem of the figure file).
    curves, seconds : dict
        Output of :func:`run_learning_curves`.
    dataset : str
        Dataset name for the table title.
    dataset_line : str, default=""
        One line on what the dataset is and why the numbers may differ from the paper's.
    paper : str
        The paper's reported figures.
    compare_at : int
        Training size at which ours and the paper's accuracies are set side by side.
    paper_at : str
        The paper's accuracies at that size.
    figure_title : str
        Title of the learning-curve figure.
    output_dir : str
        Folder for the figure.
    quick : bool
        Whether the quick settings were used (recorded in the data).
    start : float
        ``time.perf_counter()`` at the start of the experiment.

    Returns
    -------
    ExperimentResult
        Tables, JSON data and the figure path.
    """
    from ._report import ExperimentResult, learning_curve_table

    result = ExperimentResult(name=name, paper=paper, dataset=dataset_line)
    result.tables.append((f"Accuracy (%) on {dataset}, mean ± s.e.:", learning_curve_table(curves)))
    ours = {method: accuracy_at(c, compare_at) for method, c in curves.items()}
    result.tables.append(
        (
            f"At {compare_at} training samples (ours vs paper):",
            "  ".join(f"{k} {v:.1f} %" for k, v in ours.items()) + f"   | paper: {paper_at}",
        )
    )
    result.data = {"curves": curves_data(curves, seconds), "quick": quick}
    fig = save_learning_curve_figure(
        curves, os.path.join(output_dir, f"{name}_learning_curves.png"), figure_title
    )
    if fig:
        result.figures.append(fig)
    result.seconds = time.perf_counter() - start
    return result
