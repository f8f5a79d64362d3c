"""Fuzz suite: every public entry point against generated bad and degenerate input.

Each example must either succeed with finite, in-range output or raise ``ValueError`` /
``TypeError`` (scikit-learn's ``InvalidParameterError`` is both). Anything else -- an
``IndexError``, a ``ZeroDivisionError``, a numba or zlib error, a ``MemoryError``, NaN in a
result -- fails the example.

The default (CI) profile runs :data:`N_EXAMPLES` examples per entry point. The deep run uses the
``deep`` profile registered in ``conftest.py`` (10,000 examples per entry point)::

    python -m pytest tests/test_fuzz.py --hypothesis-profile=deep
"""

from __future__ import annotations

import contextlib
import io
import warnings
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from skcontact import (
    BagOfContacts,
    BhattacharyyaKernel,
    ContactFrameAligner,
    ContactSets,
    ExpChi2Kernel,
    KernelLogisticRegression,
    NormalizedExpectedLikelihoodKernel,
    SpectralContactClustering,
    TactileContactExtractor,
)
from skcontact.io import (
    load_contact_sets,
    read_contacts_csv,
    save_contact_sets,
)
from skcontact.kernels import ContactCountKernel, ContactMomentsKernel, ProductKernel
from skcontact.utils import check_contact_sets

DEEP = settings.default.max_examples >= 10_000
N_EXAMPLES = 10_000 if DEEP else 120
FUZZ = settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
CLEAR = (ValueError, TypeError)

# ------------------------------------------------------------------------ strategies
SPECIAL = [0.0, -0.0, 1.0, -1.0, 1e-320, 1e-300, 1e-8, 1e8, 1e153, 1e200, 1e300, -1e300]
NONFINITE = [np.nan, np.inf, -np.inf]
plain = st.floats(-10.0, 10.0, allow_nan=False, width=64)
special = st.sampled_from(SPECIAL)
nonfinite = st.sampled_from(NONFINITE)
finite_value = st.one_of(plain, plain, special)
any_value = st.one_of(plain, special, nonfinite)


@st.composite
def contact_array(draw, d=None, elements=finite_value, max_n=6):
    d = draw(st.integers(0, 8)) if d is None else d
    n = draw(st.integers(0, max_n))
    return draw(arrays(np.float64, (n, d), elements=elements))


@st.composite
def contact_list(draw, d=None, elements=finite_value, min_size=0, max_size=8):
    d = draw(st.integers(0, 8)) if d is None else d
    return draw(
        st.lists(contact_array(d=d, elements=elements), min_size=min_size, max_size=max_size)
    )


odd_objects = st.one_of(
    st.none(),
    st.integers(),
    st.text(max_size=5),
    st.just({"a": 1}),
    st.just([[1.0, 2.0], [3.0]]),
    st.just([np.zeros((2, 3)), np.zeros((2, 4))]),
    st.just([np.zeros((2, 3), dtype=complex)]),
    st.just([np.array([["a", "b", "c"]])]),
    st.just([np.zeros((2, 3), dtype=bool)]),
    st.just([np.zeros((2, 3), dtype=object)]),
    st.just(np.full((3, 2, 6), np.nan)),
    st.just(np.zeros((0, 0, 0))),
    st.just(np.zeros((4, 6))),
    st.just([np.zeros(6)]),
    st.just([np.zeros((1, 1, 6))]),
)

#: Contact input: valid-shaped sets with special values, non-finite values, or odd objects.
contact_input = st.one_of(
    contact_list(),
    contact_list(),
    contact_list(d=6),
    contact_list(d=6, elements=any_value),
    contact_list(elements=any_value),
    odd_objects,
)


def _quiet():
    stack = contextlib.ExitStack()
    stack.enter_context(warnings.catch_warnings())
    warnings.simplefilter("ignore")
    stack.enter_context(np.errstate(all="ignore"))
    return stack


def _ok_or_clear(fn):
    """``fn()``'s result, or None when it raised a clear ValueError/TypeError."""
    with _quiet():
        try:
            return fn()
        except CLEAR:
            return None


def _check_gram(K, n_rows, n_cols, *, upper=1.0):
    K = np.asarray(K)
    assert K.shape == (n_rows, n_cols)
    assert np.all(np.isfinite(K)), "non-finite kernel values"
    assert K.min(initial=0.0) >= -1e-9
    if upper is not None:
        assert K.max(initial=0.0) <= upper + 1e-9


def _n(X):
    return len(X)


# -------------------------------------------------------------------- containers
@FUZZ
@given(X=contact_input)
def test_check_contact_sets(X):
    out = _ok_or_clear(lambda: check_contact_sets(X))
    if out is not None:
        assert isinstance(out, ContactSets)
        assert np.all(np.isfinite(out.points))
        if len(out):
            assert out.n_features >= 1  # contacts with zero features are refused


@FUZZ
@given(X=contact_input)
def test_contact_sets_from_list(X):
    out = _ok_or_clear(lambda: ContactSets.from_list(X))
    if out is not None:
        assert np.all(np.isfinite(out.points))


# ------------------------------------------------------------------------- kernels
BOUNDED_KERNELS = {
    "bhattacharyya": lambda: BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3),
    "bhattacharyya-zero": lambda: BhattacharyyaKernel(sigma_p=0.0, sigma_n=0.0),
    "nel": lambda: NormalizedExpectedLikelihoodKernel(sigma_p=0.02, sigma_n=0.3),
    "count": lambda: ContactCountKernel(),
    "moments": lambda: ContactMomentsKernel(),
    "product": lambda: ProductKernel(BhattacharyyaKernel(), ContactCountKernel()),
}


@pytest.mark.parametrize("name", sorted(BOUNDED_KERNELS))
@FUZZ
@given(X=contact_input, Y=contact_input)
def test_set_kernels(name, X, Y):
    make = BOUNDED_KERNELS[name]
    est = make()
    K = _ok_or_clear(lambda: est.fit_transform(X))
    if K is None:
        return
    n = _n(est.X_fit_) if hasattr(est, "X_fit_") else K.shape[0]
    _check_gram(K, n, n)
    KY = _ok_or_clear(lambda: est.transform(Y))
    if KY is not None:
        _check_gram(KY, KY.shape[0], n)


@FUZZ
@given(X=contact_input)
def test_bag_of_contacts(X):
    est = BagOfContacts(n_words=3, sigma_p=0.02, random_state=0)
    F = _ok_or_clear(lambda: est.fit_transform(X))
    if F is not None:
        assert np.all(np.isfinite(F))
        assert F.min(initial=0.0) >= 0.0


@FUZZ
@given(F=arrays(np.float64, st.tuples(st.integers(0, 6), st.integers(0, 4)), elements=any_value))
def test_exp_chi2(F):
    K = _ok_or_clear(lambda: ExpChi2Kernel().fit_transform(F))
    if K is not None:
        _check_gram(K, F.shape[0], F.shape[0])


# ----------------------------------------------------------- per-set transformers
@pytest.mark.slow
@FUZZ
@given(X=contact_input)
def test_frame_aligner(X):
    out = _ok_or_clear(lambda: ContactFrameAligner().fit_transform(X))
    if out is not None:
        assert np.all(np.isfinite(out.points))
        for key in ("frame_origin", "frame_rotation"):
            if key in out.metadata:
                assert np.all(np.isfinite(out.metadata[key]))


taxel_input = st.one_of(
    contact_list(d=7, elements=any_value),
    contact_list(d=7),
    st.lists(arrays(np.float64, (3, 7), elements=special), max_size=3),
    odd_objects,
)


@FUZZ
@given(X=taxel_input, threshold=st.one_of(plain, special, nonfinite, st.text(max_size=2)))
def test_tactile_extractor(X, threshold):
    est = TactileContactExtractor(threshold=threshold)
    out = _ok_or_clear(lambda: est.fit_transform(X))
    if out is not None:
        assert np.all(np.isfinite(out.points))
        if out.points.shape[0]:
            norms = np.linalg.norm(out.points[:, 3:6], axis=1)
            np.testing.assert_allclose(norms, 1.0, rtol=1e-9)


# ------------------------------------------------------------------------- learners
@pytest.mark.slow
@FUZZ
@given(
    X=contact_list(d=6, min_size=0, max_size=8),
    y=st.lists(st.one_of(st.integers(-2, 2), st.sampled_from([0.5, np.nan])), max_size=9),
    C=st.one_of(plain, special, nonfinite),
)
def test_kernel_logistic_regression(X, y, C):
    est = KernelLogisticRegression(C=C, kernel=BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3))
    fitted = _ok_or_clear(lambda: est.fit(X, y))
    if fitted is None:
        return
    P = _ok_or_clear(lambda: fitted.predict_proba(X))
    if P is not None:
        assert np.all(np.isfinite(P))
        assert np.all((P >= 0) & (P <= 1))
        np.testing.assert_allclose(P.sum(axis=1), 1.0, rtol=1e-9)


@FUZZ
@given(
    K=arrays(
        np.float64,
        st.integers(0, 12).map(lambda n: (n, n)),
        elements=st.one_of(st.floats(0, 1), special, nonfinite),
    ),
    n_clusters=st.one_of(st.just("auto"), st.integers(-1, 14), st.text(max_size=3)),
)
def test_spectral_clustering(K, n_clusters):
    est = SpectralContactClustering(n_clusters, n_trials=5, random_state=0)
    labels = _ok_or_clear(lambda: est.fit_predict(K))
    if labels is not None:
        labels = np.asarray(labels)
        assert labels.shape == (K.shape[0],)
        assert labels.min(initial=0) >= 0
        assert labels.max(initial=0) < max(K.shape[0], 1)


# ------------------------------------------------------------------------------- io
def _valid_archive():
    buf = io.BytesIO()
    rng = np.random.default_rng(0)
    save_contact_sets(buf, ContactSets.from_list([rng.normal(size=(3, 6)) for _ in range(4)]))
    return buf.getvalue()


VALID_ARCHIVE = _valid_archive()


@FUZZ
@given(
    data=st.one_of(
        st.binary(max_size=200),
        st.builds(
            lambda pos, junk: VALID_ARCHIVE[:pos] + junk + VALID_ARCHIVE[pos + len(junk) :],
            st.integers(0, len(VALID_ARCHIVE)),
            st.binary(min_size=1, max_size=8),
        ),
        st.integers(0, len(VALID_ARCHIVE)).map(lambda k: VALID_ARCHIVE[:k]),
    )
)
def test_load_contact_sets(data, tmp_path_factory):
    path = tmp_path_factory.mktemp("npz") / "x.npz"
    path.write_bytes(data)
    out = _ok_or_clear(lambda: load_contact_sets(path))
    if out is not None:
        assert isinstance(out, ContactSets)
        assert np.all(np.isfinite(out.points))


def test_valid_archive_still_loads(tmp_path):
    # The fuzz above mutates this archive; unmutated it must load (else the fuzz tests nothing).
    path = tmp_path / "x.npz"
    path.write_bytes(VALID_ARCHIVE)
    assert len(load_contact_sets(path)) == 4
    assert zipfile.is_zipfile(path)


csv_cell = st.one_of(
    st.sampled_from(["", "nan", "inf", "1e400", "-0", "x", "007", "1e-320", "50000000"]),
    plain.map(repr),
    st.integers(-3, 3).map(str),
)


@FUZZ
@given(
    header=st.sampled_from(
        [
            "sample,x,y,z,nx,ny,nz",
            "sample,x,y,z",
            "x,y,z,nx,ny,nz",
            "sample,x,y,z,nx,ny,nz,label",
            "",
        ]
    ),
    rows=st.lists(st.lists(csv_cell, min_size=0, max_size=8), max_size=6),
)
def test_read_contacts_csv(header, rows, tmp_path_factory):
    pytest.importorskip("pandas")
    path = tmp_path_factory.mktemp("csv") / "x.csv"
    path.write_text("\n".join([header, *(",".join(r) for r in rows)]) + "\n")
    out = _ok_or_clear(lambda: read_contacts_csv(path))
    if out is not None:
        assert isinstance(out, ContactSets)
        assert np.all(np.isfinite(out.points))
        # integer ids are positions: missing ones are empty sets, a bounded number of them
        assert len(out) <= len(rows) + max(len(rows), 1000)


# ------------------------------------------------------------- dataset generators
bad_int = st.one_of(st.integers(-5, 0), st.floats(-2, 2), st.text(max_size=3), st.none())


@pytest.mark.slow
@FUZZ
@given(
    name=st.sampled_from(["make_grasping", "make_lifting", "make_stacking", "make_interactions"]),
    n=st.one_of(bad_int, st.integers(1, 3)),
    seed=st.one_of(st.integers(-3, 3), st.text(max_size=2), st.floats(-1, 1)),
)
def test_dataset_generator_parameters(name, n, seed):
    import skcontact.datasets as datasets

    make = getattr(datasets, name)
    key = "n_per_type" if name == "make_interactions" else "n_samples"
    out = _ok_or_clear(lambda: make(**{key: n}, random_state=seed))
    if out is not None:
        assert len(out.target) == len(out.contacts)
        assert np.all(np.isfinite(out.contacts.points))


# ------------------------------------------------------------------------------ CLI
class _FakeResult:
    def write_json(self, folder):
        return f"{folder}/fake.json"

    def render(self):
        return "fake"


cli_token = st.one_of(
    st.sampled_from(
        [
            "reproduce",
            "stacking",
            "all",
            "nope",
            "--quick",
            "--n-jobs",
            "--random-state",
            "--output",
            "--no-progress",
            "--version",
            "--quik",
            "-1",
            "0",
            "2.5",
            "4294967296",
            "/proc/nope",
            "x",
            "",
        ]
    ),
    st.text(max_size=6),
)


@FUZZ
@given(argv=st.lists(cli_token, max_size=7))
def test_cli_arguments(argv, tmp_path_factory):
    # Any argument list ends in success, --help/--version (exit 0) or a usage error (exit 2)
    # with a one-line message and no traceback. The experiments themselves are replaced by a
    # stand-in so that valid argument lists do not start a computation.
    from unittest import mock

    from skcontact import cli

    folder = tmp_path_factory.mktemp("cli")
    err = io.StringIO()
    with (
        contextlib.chdir(folder),
        mock.patch.object(cli, "run_experiment", return_value=_FakeResult()),
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(io.StringIO()),
    ):
        try:
            code = cli.main(list(argv))
        except SystemExit as exc:
            code = exc.code
    assert code in (0, 2, None), code
    if code == 2:
        lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
        assert "Traceback" not in err.getvalue()
        assert lines and ": error: " in lines[-1]
