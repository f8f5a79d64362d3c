"""Tests of progress reporting: labelled tqdm bars on a terminal, timed log lines elsewhere."""

import io

import numpy as np
import pytest

from skcontact._progress import LOG_INTERVAL, make_progress, progress_label


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


class TTY(io.StringIO):
    def isatty(self):
        return True


def test_log_lines_are_spaced_by_the_interval_and_name_the_step():
    clock, stream = FakeClock(), io.StringIO()
    with progress_label("stacking", "ISO"):
        bar = make_progress(True, 5, desc="learning curve", stream=stream, clock=clock)
    for step, t in enumerate([1.0, LOG_INTERVAL - 0.5, LOG_INTERVAL + 0.5, 12.0, 14.0]):
        clock.now = t
        bar.describe(f"size 30, fold {step + 1}/5, resample 1/25")
        bar.update()
    bar.close()
    lines = stream.getvalue().splitlines()
    # One line once 10 s have passed, none 1.5 s later, one when the work is done.
    assert lines == [
        "stacking | ISO | learning curve: 3/5 (60%) [size 30, fold 3/5, resample 1/25], 10 s",
        "stacking | ISO | learning curve: 5/5 (100%) [size 30, fold 5/5, resample 1/25], 14 s",
    ]


def test_long_runs_keep_logging():
    clock, stream = FakeClock(), io.StringIO()
    bar = make_progress(True, 1000, desc="towers", stream=stream, clock=clock)
    for k in range(100):
        clock.now = 3.0 * (k + 1)
        bar.update()
    # 300 s at one line per >= 10 s (steps of 3 s: one line every 12 s).
    assert len(stream.getvalue().splitlines()) == 25


def test_labels_nest_and_are_restored():
    with progress_label("grasping"):
        with progress_label("Bhat"):
            assert make_progress(False, 1, desc="learning curve").desc == (
                "grasping | Bhat | learning curve"
            )
        assert make_progress(False, 1, desc="x").desc == "grasping | x"
    assert make_progress(False, 1, desc="x").desc == "x"


def test_default_is_silent_off_a_terminal_and_true_is_not():
    stream = io.StringIO()
    bar = make_progress(None, 2, stream=stream, clock=FakeClock())
    bar.update(2)
    assert stream.getvalue() == ""
    bar = make_progress(True, 2, stream=stream, clock=FakeClock())
    bar.update(2)
    assert stream.getvalue() == "progress: 2/2 (100%), 0 s\n"


def test_terminal_gets_a_labelled_tqdm_bar():
    pytest.importorskip("tqdm")  # the optional extra, not skcontact's own code
    stream = TTY()
    with progress_label("lifting", "Obj-Pos"):
        bar = make_progress(None, 4, desc="learning curve", stream=stream)
    bar.describe("size 10, fold 1/3, resample 2/3")
    bar.update(4)
    bar.close()
    text = stream.getvalue()
    assert "lifting | Obj-Pos | learning curve" in text
    assert "size 10, fold 1/3, resample 2/3" in text and "4/4" in text


def test_invalid_progress_is_a_type_error():
    with pytest.raises(TypeError, match="progress must be"):
        make_progress("yes", 1)


def test_learning_curve_reports_size_fold_and_resample(monkeypatch):
    from sklearn.linear_model import LogisticRegression

    from skcontact.model_selection import contact_learning_curve

    stream = io.StringIO()
    original = make_progress

    def to_stream(progress, total, desc="progress"):
        return original(progress, total, desc, stream=stream, clock=lambda: 0.0)

    monkeypatch.setattr("skcontact.model_selection._learning_curve.make_progress", to_stream)
    rng = np.random.RandomState(0)
    X = np.r_[rng.normal(-1, 1, (10, 2)), rng.normal(1, 1, (10, 2))]
    y = np.repeat([0, 1], 10)
    with progress_label("demo", "LR"):
        contact_learning_curve(
            LogisticRegression(), X, y, train_sizes=[6], n_resamples=2, cv=2, progress=True
        )
    (line,) = stream.getvalue().splitlines()
    assert line.startswith("demo | LR | learning curve: 4/4 (100%) [size 6, fold ")
    assert "resample " in line and "/2]" in line
