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


@pytest.mark.parametrize("name", ["clustering", "towers"])
def test_reproduce_writes_json_and_figures(name, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "results"
    assert main(["reproduce", name, "--quick", "--output", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert f"=== {name}" in printed and "Paper reports:" in printed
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


def test_python_dash_m_entry_point(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "skcontact", "reproduce", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "--quick" in proc.stdout and "--n-jobs" in proc.stdout
