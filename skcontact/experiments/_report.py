"""Plain-text tables, reference figures from the paper and result files for the experiments."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ExperimentResult", "format_table", "learning_curve_table"]


@dataclass
class ExperimentResult:
    """What one experiment produced.

    Parameters
    ----------
    name : str
        Experiment name (``"grasping"``, ...).
    tables : list of (str, str)
        ``(title, text)`` pairs, printed in order.
    paper : str
        The figures the paper reports for this experiment, for comparison.
    data : dict
        JSON-serialisable results written to ``<output>/<name>.json``.
    figures : list of str
        Paths of the PNG figures written.
    seconds : float
        Wall-clock time of the experiment.
    dataset : str, default=""
        One line: what the dataset is and why the numbers may differ from the paper's.
    """

    name: str
    tables: list = field(default_factory=list)
    paper: str = ""
    data: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)
    seconds: float = 0.0
    dataset: str = ""

    def render(self):
        """Return the printable report of the experiment."""
        lines = [f"=== {self.name} ({self.seconds:.1f} s)"]
        if self.dataset:
            lines.append("Dataset: " + self.dataset)
        for title, text in self.tables:
            lines += ["", title, text]
        if self.paper:
            lines += ["", "Paper reports: " + self.paper]
        if self.figures:
            lines += ["", "Figures: " + ", ".join(self.figures)]
        return "\n".join(lines)

    def write_json(self, output_dir):
        """Write ``data`` (plus timing) to ``<output_dir>/<name>.json`` and return the path."""
        os.makedirs(output_dir, exist_ok=True)
        path = os.path.join(output_dir, f"{self.name}.json")
        payload = {"experiment": self.name, "seconds": self.seconds, **self.data}
        with open(path, "w", encoding="utf-8") as handle:
            json.dump(_jsonable(payload), handle, indent=2, sort_keys=True)
        return path


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating | float):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def format_table(row_header, row_labels, columns):
    """Format a table with one row per label and one column per entry of ``columns``.

    Parameters
    ----------
    row_header : str
        Title of the first column.
    row_labels : sequence
        Row labels.
    columns : dict of str to sequence of str
        Column title -> cell strings, one per row.

    Returns
    -------
    str
        The table, columns aligned.
    """
    header = [row_header, *columns]
    rows = [
        [str(label), *(col[i] for col in columns.values())] for i, label in enumerate(row_labels)
    ]
    widths = [max(len(r[k]) for r in [header, *rows]) for k in range(len(header))]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    sep = "  ".join("-" * w for w in widths)
    return "\n".join([fmt.format(*header), sep, *(fmt.format(*r) for r in rows)])


def learning_curve_table(curves, row_header="train size"):
    """Table of mean ± standard error accuracy (%) per training size for several methods.

    Parameters
    ----------
    curves : dict of str to learning-curve result
        Objects with ``train_sizes``, ``mean_accuracy`` and ``stderr_accuracy``.
    row_header : str, default="train size"
        First column title.

    Returns
    -------
    str
        The formatted table.
    """
    sizes = next(iter(curves.values())).train_sizes
    columns = {
        name: [
            f"{100 * m:5.1f} ± {100 * s:4.1f}"
            for m, s in zip(curve.mean_accuracy, curve.stderr_accuracy, strict=True)
        ]
        for name, curve in curves.items()
    }
    return format_table(row_header, [int(s) for s in sizes], columns)
