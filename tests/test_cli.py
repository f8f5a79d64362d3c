"""Tests of the command line: ``skcontact reproduce`` writes its tables, JSON and figures."""

import json
import subprocess
import sys

import pytest

from skcontact.cli import build_parser, main
from skcontact.experiments import EXPERIMENTS, run_experiment


def test_parser_knows_every_experiment():
    parser = build_parser()
    for name in [*EXPERIMENTS, "all"]:
        args = parser.parse_args(["reproduce", name, "--quick", "--n-jobs", "2", "--output", "x"])
        assert args.experiment == name and args.quick and args.n_jobs == 2 and args.output == "x"
    with pytest.raises(SystemExit):
        parser.parse_args(["reproduce", "no-such-experiment"])


def test_unknown_experiment_in_python_api():
    with pytest.raises(ValueError, match="Unknown experiment"):
        run_experiment("nope")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["clustering", "towers"])
def test_reproduce_writes_json_and_figures(name, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "results"
    assert main(["reproduce", name, "--quick", "--output", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert f"=== {name}" in printed and "Paper reports:" in printed
    assert printed.count("Dataset: ") == 2  # in the header at the start and in the report
    assert "may differ from the paper's" in printed
    data = json.loads((out / f"{name}.json").read_text())
    assert data["experiment"] == name and data["seconds"] > 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs, "no figure written"
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if name == "clustering":
        settings = data["settings"]
        assert [s["sigma_n"] for s in settings] == [0.35, 0.035]
        for s in settings:
            assert 2 <= s["n_clusters"] <= 10
            assert len(s["labels"]) == len(data["target"]) == 25


@pytest.mark.slow
def test_reproduce_lifting_quick_table_has_all_conditions(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["reproduce", "lifting", "--quick", "--output", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    for condition in ("Hand-Pos", "Hand-PosNorm", "Obj-Pos", "Obj-PosNorm", "Recommended"):
        assert condition in printed
    data = json.loads((out / "lifting.json").read_text())
    for curve in data["curves"].values():
        assert curve["train_sizes"] == [10, 40]
        assert all(0.0 <= a <= 1.0 for a in curve["mean_accuracy"])


@pytest.mark.slow
def test_python_dash_m_entry_point(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "skcontact", "reproduce", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "--quick" in proc.stdout and "--n-jobs" in proc.stdout


# ------------------------------------------------ arguments are checked before any work
def _no_work(*args, **kwargs):
    raise AssertionError("an experiment ran although the arguments were invalid")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--random-state", "-1"], "argument --random-state: must be between 0 and"),
        (["--random-state", str(2**32)], "argument --random-state: must be between 0 and"),
        (["--random-state", "seven"], "argument --random-state: must be an integer"),
        (["--n-jobs", "0"], "argument --n-jobs: must be a positive number"),
        (["--quik"], "unrecognized arguments: --quik"),
        (["--output", "/proc/nope"], "argument --output: cannot create /proc/nope"),
    ],
)
def test_bad_arguments_fail_at_once_with_one_line_and_subcommand_usage(
    extra, message, monkeypatch, capsys
):
    monkeypatch.setattr("skcontact.cli.run_experiment", _no_work)
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "clustering", "--quick", *extra])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: skcontact reproduce")
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1 and errors[0].startswith("skcontact reproduce: error: ")
    assert message in errors[0]
    assert "Traceback" not in err


def test_existing_file_as_output_is_rejected(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("skcontact.cli.run_experiment", _no_work)
    target = tmp_path / "results.txt"
    target.write_text("not a folder")
    for output in (target, target / "sub"):
        with pytest.raises(SystemExit) as info:
            main(["reproduce", "towers", "--output", str(output)])
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert "argument --output:" in err and "is not a folder" in err
    assert target.read_text() == "not a folder"


def test_unwritable_output_folder_is_rejected(tmp_path, monkeypatch, capsys):
    import os

    if os.geteuid() == 0:
        locked = "/proc/sys"  # root may write anywhere else
    else:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
    monkeypatch.setattr("skcontact.cli.run_experiment", _no_work)
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "towers", "--output", str(locked)])
    assert info.value.code == 2
    assert "argument --output: cannot write to" in capsys.readouterr().err


def test_new_nested_output_folder_is_accepted(tmp_path, monkeypatch, capsys):
    from skcontact.experiments import ExperimentResult

    calls = []

    def fake(name, **options):
        # The header (dataset and expected work) is printed before the experiment runs.
        printed = capsys.readouterr().out
        assert printed.startswith(f"=== {name}: starting (quick), expected work: ")
        assert "Dataset: " in printed and "stand-ins for the paper's unpublished" in printed
        calls.append((name, options))
        return ExperimentResult(name=name, seconds=1.0)

    monkeypatch.setattr("skcontact.cli.run_experiment", fake)
    out = tmp_path / "a" / "b"
    assert main(["reproduce", "stacking", "--quick", "--output", str(out)]) == 0
    assert calls == [
        (
            "stacking",
            {
                "quick": True,
                "n_jobs": 1,
                "random_state": 0,
                "output_dir": str(out),
                "progress": True,
                "beyond_paper": None,
            },
        )
    ]
    assert (out / "stacking.json").exists()


def test_version(capsys):
    from skcontact import __version__

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"skcontact {__version__}"


@pytest.mark.slow
def test_bad_output_from_a_shell_fails_without_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "skcontact", "reproduce", "stacking", "--output", "/proc/nope"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("skcontact reproduce: error: ")
    assert proc.stdout == ""


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_every_experiment_states_its_dataset_and_work(name):
    from importlib import import_module

    from skcontact.experiments import experiment_header

    module = import_module(EXPERIMENTS[name])
    # the paper's experiments say why numbers may differ; the one beyond it says it is beyond it
    assert (
        "stand-ins for the paper's unpublished robot data" in module.DATASET
        or "not an experiment of the paper" in module.DATASET
    )
    assert "\n" not in module.DATASET
    for quick in (True, False):
        first, second = experiment_header(name, quick=quick).splitlines()
        assert first.startswith(f"=== {name}: starting") and "expected work: " in first
        assert second == f"Dataset: {module.DATASET}"
    assert module.expected_work(True) != module.expected_work(False)


def test_beyond_paper_reaches_only_the_experiments_that_take_it(monkeypatch):
    import types

    import skcontact.experiments as experiments

    seen = {}

    def with_rows(*, quick=False, beyond_paper=None):
        seen["with"] = beyond_paper

    def without_rows(*, quick=False):
        seen["without"] = quick

    fakes = {
        "a": types.SimpleNamespace(run=with_rows),
        "b": types.SimpleNamespace(run=without_rows),
    }
    monkeypatch.setattr(experiments, "_module", fakes.__getitem__)
    experiments.run_experiment("a", quick=False, beyond_paper=True)
    experiments.run_experiment("b", quick=True, beyond_paper=True)
    assert seen == {"with": True, "without": True}
    args = build_parser().parse_args(["reproduce", "grasping", "--beyond-paper"])
    assert args.beyond_paper is True
    assert build_parser().parse_args(["reproduce", "grasping"]).beyond_paper is False
