"""Figures for contact sets, kernels, clusterings and learning curves.

matplotlib is an optional extra (``pip install skcontact[plot]``); it is imported only when a
function of this module is called.
"""

import numbers
from collections.abc import Mapping, Sequence

import numpy as np

from ._optional import import_optional

__all__ = [
    "plot_coclustering",
    "plot_contacts",
    "plot_hyperparameter_histograms",
    "plot_kernel_matrix",
    "plot_learning_curves",
    "plot_towers",
]


def _pyplot():
    return import_optional("matplotlib.pyplot", extra="plot", purpose="skcontact.plotting")


def _new_axes(ax, **subplot_kw):
    if ax is not None:
        return ax
    plt = _pyplot()
    fig = plt.figure(figsize=(6.4, 4.8), layout="constrained")
    return fig.add_subplot(**subplot_kw)


def _curve_fields(result):
    """Return (sizes, mean, stderr) from a result object or its ``to_dict`` form."""
    if isinstance(result, Mapping):
        get = result.__getitem__
    else:

        def get(name):
            return getattr(result, name)

    try:
        sizes = np.asarray(get("train_sizes"), dtype=float)
        mean = np.asarray([np.nan if v is None else v for v in get("mean_accuracy")], dtype=float)
        stderr = np.asarray(
            [np.nan if v is None else v for v in get("stderr_accuracy")], dtype=float
        )
    except (KeyError, AttributeError, TypeError) as exc:
        raise TypeError(
            "each learning-curve result needs train_sizes, mean_accuracy and stderr_accuracy "
            f"(a LearningCurveResult or its to_dict()); got {type(result).__name__}."
        ) from exc
    if not (sizes.shape == mean.shape == stderr.shape) or sizes.ndim != 1:
        raise ValueError(
            "train_sizes, mean_accuracy and stderr_accuracy must be 1-D of equal length, got "
            f"shapes {sizes.shape}, {mean.shape}, {stderr.shape}."
        )
    return sizes, mean, stderr


# ---------------------------------------------------------------------------- learning curves
def plot_learning_curves(
    results,
    ax=None,
    *,
    title="Learning curves",
    percent=True,
    xscale="linear",
    capsize=3.0,
    marker="o",
):
    """Plot accuracy against training-set size with one-standard-error bars.

    Parameters
    ----------
    results : dict of str to LearningCurveResult, or one LearningCurveResult
        Curves to draw, keyed by their legend label (e.g. ``{"Bhat": ..., "NEL": ...}``).
        A value may also be the ``to_dict()`` form of a result (as read back from JSON).
    ax : matplotlib Axes, default=None
        Axes to draw on; a new figure is created when ``None``.
    title : str or None, default="Learning curves"
        Axes title.
    percent : bool, default=True
        Show accuracy in percent (otherwise as a fraction in [0, 1]).
    xscale : {"linear", "log"}, default="linear"
        Scale of the training-size axis.
    capsize : float, default=3.0
        Length of the error-bar caps in points.
    marker : str, default="o"
        Marker of the curve points.

    Returns
    -------
    ax : matplotlib Axes
        The axes; each curve is an ``ErrorbarContainer`` in ``ax.containers`` whose data line
        holds ``(train_sizes, mean_accuracy)`` (times 100 with ``percent=True``).

    Examples
    --------
    >>> import numpy as np
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skcontact.model_selection import LearningCurveResult
    >>> from skcontact.plotting import plot_learning_curves
    >>> res = LearningCurveResult(
    ...     train_sizes=np.array([10, 20]), mean_accuracy=np.array([0.6, 0.7]),
    ...     stderr_accuracy=np.array([0.05, 0.04]), per_sample_accuracy=np.zeros((2, 4)),
    ...     test_counts=np.ones((2, 4), int), n_folds=2, n_resamples=1)
    >>> ax = plot_learning_curves({"Bhat": res})
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('training set size', 'accuracy (%)')
    """
    if not isinstance(results, Mapping) or {"train_sizes", "mean_accuracy"} <= set(results):
        results = {None: results}
    if len(results) == 0:
        raise ValueError("results is empty; pass at least one learning curve.")
    ax = _new_axes(ax)
    scale = 100.0 if percent else 1.0
    for name, result in results.items():
        sizes, mean, stderr = _curve_fields(result)
        ax.errorbar(
            sizes,
            scale * mean,
            yerr=np.nan_to_num(scale * stderr, nan=0.0),
            label=None if name is None else str(name),
            marker=marker,
            markersize=4,
            capsize=capsize,
            linewidth=1.5,
        )
    ax.set_xscale(xscale)
    ax.set_xlabel("training set size")
    ax.set_ylabel("accuracy (%)" if percent else "accuracy")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if any(name is not None for name in results):
        ax.legend(loc="lower right")
    return ax


# ---------------------------------------------------------------------------- matrices
def _check_matrix(K, name):
    K = np.asarray(K, dtype=float)
    if K.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got shape {K.shape}.")
    if not np.all(np.isfinite(K)):
        i, j = np.argwhere(~np.isfinite(K))[0]
        raise ValueError(f"{name} contains a non-finite value at ({i}, {j}).")
    return K


def _group_boundaries(sorted_labels):
    """Start positions of each run of equal labels, and the runs' labels."""
    change = np.flatnonzero(sorted_labels[1:] != sorted_labels[:-1]) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, sorted_labels.size]
    return starts, ends, sorted_labels[starts]


def plot_kernel_matrix(
    K,
    ax=None,
    *,
    labels=None,
    cmap="viridis",
    vmin=None,
    vmax=None,
    colorbar=True,
    title="Kernel matrix",
):
    """Show a kernel (Gram) matrix as a heatmap.

    Parameters
    ----------
    K : array-like of shape (n_samples, n_samples) or (n_samples, n_train)
        Kernel values, e.g. the output of a kernel transformer.
    ax : matplotlib Axes, default=None
        Axes to draw on; a new figure is created when ``None``.
    labels : array-like of shape (n_samples,), default=None
        True labels of a square ``K``. Rows and columns are then reordered by label (stable
        sort), white lines mark the group boundaries and the ticks name the groups.
    cmap : str or Colormap, default="viridis"
        Colour map.
    vmin, vmax : float, default=None
        Colour range (default: the data range).
    colorbar : bool, default=True
        Add a colour bar labelled "kernel value".
    title : str or None, default="Kernel matrix"
        Axes title.

    Returns
    -------
    ax : matplotlib Axes
        The axes; the heatmap is ``ax.images[0]`` (its array is the possibly reordered
        matrix).

    Examples
    --------
    >>> import numpy as np
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skcontact.plotting import plot_kernel_matrix
    >>> K = np.array([[1.0, 0.1, 0.8], [0.1, 1.0, 0.2], [0.8, 0.2, 1.0]])
    >>> ax = plot_kernel_matrix(K, labels=["a", "b", "a"])
    >>> ax.images[0].get_array()[0, 1]  # rows/columns ordered a, a, b
    np.float64(0.8)
    """
    K = _check_matrix(K, "K")
    ax = _new_axes(ax)
    groups = None
    if labels is not None:
        labels = np.asarray(labels)
        if K.shape[0] != K.shape[1]:
            raise ValueError(f"labels need a square kernel matrix, got shape {K.shape}.")
        if labels.shape != (K.shape[0],):
            raise ValueError(
                f"labels must have shape ({K.shape[0]},) to match K, got {labels.shape}."
            )
        order = np.argsort(labels, kind="stable")
        K = K[np.ix_(order, order)]
        groups = _group_boundaries(labels[order])
    image = ax.imshow(
        K,
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        interpolation="nearest",
        aspect="equal" if K.shape[0] == K.shape[1] else "auto",
    )
    if groups is not None:
        starts, ends, names = groups
        for b in starts[1:]:
            ax.axhline(b - 0.5, color="white", linewidth=1.5)
            ax.axvline(b - 0.5, color="white", linewidth=1.5)
        centres = (starts + ends - 1) / 2.0
        ax.set_xticks(centres, [str(v) for v in names])
        ax.set_yticks(centres, [str(v) for v in names])
        ax.set_xlabel("samples (grouped by label)")
        ax.set_ylabel("samples (grouped by label)")
    else:
        ax.set_xlabel("sample j")
        ax.set_ylabel("sample i")
    if colorbar:
        ax.figure.colorbar(image, ax=ax, label="kernel value")
    if title:
        ax.set_title(title)
    return ax


def plot_coclustering(labels, ax=None, *, order=None, cmap="Greys", title="Co-clustering"):
    """Show the co-clustering matrix ``M[i, j] = 1`` if samples i and j share a cluster.

    Parameters
    ----------
    labels : array-like of shape (n_samples,)
        Cluster labels (e.g. ``SpectralContactClustering().fit(X).labels_``).
    ax : matplotlib Axes, default=None
        Axes to draw on; a new figure is created when ``None``.
    order : array-like of int of shape (n_samples,), default=None
        Permutation used for rows and columns, e.g. ``np.argsort(true_labels,
        kind="stable")`` to see how the clusters split the true interaction types. ``None``
        keeps the given order.
    cmap : str or Colormap, default="Greys"
        Colour map (0 = different clusters, 1 = same cluster).
    title : str or None, default="Co-clustering"
        Axes title; the number of clusters is appended.

    Returns
    -------
    ax : matplotlib Axes
        The axes; ``ax.images[0].get_array()`` is the (reordered) 0/1 matrix.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skcontact.plotting import plot_coclustering
    >>> ax = plot_coclustering([0, 1, 0])
    >>> ax.images[0].get_array().tolist()
    [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0]]
    """
    labels = np.asarray(labels)
    if labels.ndim != 1:
        raise ValueError(f"labels must be 1-D, got shape {labels.shape}.")
    n = labels.size
    if order is not None:
        order = np.asarray(order)
        if (
            order.shape != (n,)
            or not np.issubdtype(order.dtype, np.integer)
            or not np.array_equal(np.sort(order), np.arange(n))
        ):
            raise ValueError(f"order must be a permutation of range({n}).")
        labels = labels[order]
    M = (labels[:, None] == labels[None, :]).astype(float)
    ax = _new_axes(ax)
    ax.imshow(M, cmap=cmap, vmin=0.0, vmax=1.0, interpolation="nearest", aspect="equal")
    ax.set_xlabel("sample j")
    ax.set_ylabel("sample i")
    if title:
        ax.set_title(f"{title} ({np.unique(labels).size} clusters)")
    return ax


# ---------------------------------------------------------------------------- contacts in 3-D
def _as_groups(points, name):
    """Split ``points`` into a list of (n_i, k) float arrays (one per colour group)."""
    if hasattr(points, "offsets") and hasattr(points, "points"):  # ContactSets
        return [np.asarray(s, dtype=float) for s in points]
    if (
        isinstance(points, Sequence)
        and not isinstance(points, str)
        and len(points)
        and all(np.ndim(p) == 2 for p in points)
    ):
        return [np.asarray(p, dtype=float) for p in points]
    arr = np.asarray(points, dtype=float)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be an (n, 3) or (n, 6) array, got shape {arr.shape}.")
    return [arr]


def plot_contacts(
    points,
    normals=None,
    ax=None,
    *,
    normal_length=None,
    labels=None,
    title="Contacts",
    s=30.0,
):
    """Draw contacts in 3-D: positions as points, normals as arrows.

    Parameters
    ----------
    points : array-like of shape (n, 3) or (n, 6), or a sequence of such arrays / ContactSets
        Contact positions in metres. With six columns and ``normals=None`` the last three
        columns are drawn as the normals (or forces). A sequence of arrays (or a
        ``ContactSets``) draws each set in its own colour.
    normals : array-like of shape (n, 3), or a sequence matching ``points``, default=None
        Surface normals (unit length, or forces) at the contacts.
    ax : mpl_toolkits.mplot3d Axes3D, default=None
        3-D axes to draw on; a new figure with 3-D axes is created when ``None``.
    normal_length : float, default=None
        Drawn length in metres of a unit normal (default: 15 % of the largest extent of the
        points, or 1 cm for a single point).
    labels : sequence of str, default=None
        Legend label of each set.
    title : str or None, default="Contacts"
        Axes title.
    s : float, default=30.0
        Marker size.

    Returns
    -------
    ax : mpl_toolkits.mplot3d Axes3D
        The axes: one scatter collection per set, followed by one arrow collection per set
        with normals; axis limits are equal in all directions.

    Examples
    --------
    >>> import numpy as np
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skcontact.plotting import plot_contacts
    >>> pts = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]])
    >>> nrm = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    >>> ax = plot_contacts(pts, nrm)
    >>> ax.get_xlabel()
    'x (m)'
    """
    groups = _as_groups(points, "points")
    if normals is None:
        normal_groups = [g[:, 3:6] if g.shape[1] >= 6 else None for g in groups]
    else:
        normal_groups = _as_groups(normals, "normals")
        if len(normal_groups) != len(groups):
            raise ValueError(f"normals has {len(normal_groups)} sets but points has {len(groups)}.")
    positions = []
    for i, g in enumerate(groups):
        if g.shape[1] < 3:
            raise ValueError(f"set {i} has {g.shape[1]} columns; 3-D positions need at least 3.")
        positions.append(g[:, :3])
    for i, (p, nrm) in enumerate(zip(positions, normal_groups)):
        if nrm is not None and nrm.shape != p.shape:
            raise ValueError(
                f"set {i}: normals have shape {nrm.shape} but positions have shape {p.shape}."
            )
        if not np.all(np.isfinite(p)) or (nrm is not None and not np.all(np.isfinite(nrm))):
            raise ValueError(f"set {i} contains a non-finite position or normal.")
    if labels is not None and len(labels) != len(groups):
        raise ValueError(f"labels has {len(labels)} entries for {len(groups)} sets.")

    if ax is None:
        ax = _new_axes(None, projection="3d")
    elif getattr(ax, "name", None) != "3d":
        raise ValueError("plot_contacts needs 3-D axes: fig.add_subplot(projection='3d').")

    everything = np.concatenate(positions, axis=0) if positions else np.empty((0, 3))
    extent = float(np.ptp(everything, axis=0).max()) if len(everything) else 0.0
    if normal_length is None:
        normal_length = 0.15 * extent if extent > 0 else 0.01
    colors = [f"C{i % 10}" for i in range(len(groups))]
    for i, p in enumerate(positions):
        label = None if labels is None else str(labels[i])
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=s, color=colors[i], label=label, depthshade=False)
    for i, (p, nrm) in enumerate(zip(positions, normal_groups)):
        if nrm is None or len(p) == 0:
            continue
        d = nrm * normal_length
        ax.quiver(
            p[:, 0],
            p[:, 1],
            p[:, 2],
            d[:, 0],
            d[:, 1],
            d[:, 2],
            color=colors[i],
            arrow_length_ratio=0.25,
            linewidth=1.2,
        )
    if len(everything):
        centre = (everything.max(axis=0) + everything.min(axis=0)) / 2.0
        half = max(extent / 2.0, 0.0) + normal_length
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    if title:
        ax.set_title(title)
    if labels is not None:
        ax.legend(loc="upper left")
    return ax


# ---------------------------------------------------------------------------- hyperparameters
def _value_key(value):
    if isinstance(value, np.ndarray):
        return ("array", tuple(value.ravel().tolist()))
    if isinstance(value, list):
        return ("list", tuple(_value_key(v) for v in value))
    try:
        hash(value)
    except TypeError:
        return ("repr", repr(value))
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value)
    return value


def _format_value(value):
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return f"{float(value):g}"
    if isinstance(value, np.ndarray | list | tuple):
        return "[" + ", ".join(_format_value(v) for v in np.ravel(value).tolist()) + "]"
    return str(value)


def _sort_values(values):
    if all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in values):
        return sorted(values, key=float)
    return sorted(values, key=_format_value)


def _hyperparameter_table(records, name, sizes):
    """Fractions of fits per (size, value) for one parameter."""
    values = {}
    counts = {}
    for rec in records:
        params = rec["params"]
        if name not in params:
            raise ValueError(
                f"parameter {name!r} is not in the selected params; available: {sorted(params)}."
            )
        key = _value_key(params[name])
        values.setdefault(key, params[name])
        counts[rec["size"], key] = counts.get((rec["size"], key), 0) + 1
    ordered = _sort_values(list(values.values()))
    keys = [_value_key(v) for v in ordered]
    table = np.zeros((len(sizes), len(keys)))
    for a, size in enumerate(sizes):
        row = np.array([counts.get((size, k), 0) for k in keys], dtype=float)
        table[a] = row / row.sum() if row.sum() else row
    return ordered, table


def plot_hyperparameter_histograms(
    selected_params,
    param_names,
    *,
    sizes=None,
    axes=None,
    kind="bar",
    param_labels=None,
    cmap="viridis",
    title="Selected hyperparameters",
):
    """Distribution of the selected hyperparameter values per training size (paper Fig. 4).

    Parameters
    ----------
    selected_params : list of dict or LearningCurveResult
        Records with keys ``"size"`` and ``"params"`` (and optionally ``"searched"``), i.e.
        ``LearningCurveResult.selected_params`` or the result itself.
    param_names : str or sequence of str
        Parameters to show, one panel each, e.g.
        ``["bhattacharyyakernel__sigma_p", "bhattacharyyakernel__sigma_n"]``.
    sizes : sequence of int, default=None
        Training sizes to include (default: every size with a grid search, i.e. records
        whose ``"searched"`` flag is true, or all sizes when no record has the flag).
    axes : sequence of matplotlib Axes, default=None
        One axes per parameter; a new figure with one row of panels when ``None``.
    kind : {"bar", "heatmap"}, default="bar"
        ``"bar"``: grouped bars, one colour per training size, bar height = fraction of
        that size's fits selecting the value. ``"heatmap"``: rows = sizes, columns =
        values, colour and annotation = the same fraction.
    param_labels : sequence of str, default=None
        Axis labels for the parameters (default: the part after the last ``"__"``).
    cmap : str or Colormap, default="viridis"
        Colour map (bar colours by size, or heatmap colours).
    title : str or None, default="Selected hyperparameters"
        Figure title.

    Returns
    -------
    fig : matplotlib Figure
        The figure holding the panels.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from skcontact.plotting import plot_hyperparameter_histograms
    >>> recs = [{"size": 10, "params": {"C": 1.0}}, {"size": 10, "params": {"C": 10.0}},
    ...         {"size": 20, "params": {"C": 10.0}}]
    >>> fig = plot_hyperparameter_histograms(recs, "C")
    >>> [float(p.get_height()) for p in fig.axes[0].patches]
    [0.5, 0.5, 0.0, 1.0]
    """
    plt = _pyplot()
    if hasattr(selected_params, "selected_params"):
        selected_params = selected_params.selected_params
    records = list(selected_params)
    if not records:
        raise ValueError("selected_params is empty: no hyperparameters were selected.")
    if isinstance(param_names, str):
        param_names = [param_names]
    param_names = list(param_names)
    if not param_names:
        raise ValueError("param_names is empty.")
    if kind not in ("bar", "heatmap"):
        raise ValueError(f"kind must be 'bar' or 'heatmap', got {kind!r}.")
    if param_labels is None:
        param_labels = [name.rsplit("__", 1)[-1] for name in param_names]
    if len(param_labels) != len(param_names):
        raise ValueError("param_labels must have one entry per parameter.")
    if sizes is None:
        if any("searched" in rec for rec in records):
            records = [rec for rec in records if rec.get("searched", False)]
        sizes = sorted({int(rec["size"]) for rec in records})
    else:
        sizes = [int(v) for v in sizes]
        records = [rec for rec in records if int(rec["size"]) in set(sizes)]
    if not records:
        raise ValueError("no record matches the requested training sizes.")

    if axes is None:
        fig, axes = plt.subplots(
            1,
            len(param_names),
            figsize=(4.8 * len(param_names), 3.8),
            layout="constrained",
            squeeze=False,
        )
        axes = list(axes[0])
    else:
        axes = list(np.ravel(axes))
        if len(axes) != len(param_names):
            raise ValueError(f"axes has {len(axes)} entries for {len(param_names)} parameters.")
        fig = axes[0].figure

    colormap = plt.get_cmap(cmap)
    for ax, name, label in zip(axes, param_names, param_labels):
        values, table = _hyperparameter_table(records, name, sizes)
        ticks = [_format_value(v) for v in values]
        if kind == "bar":
            n_sizes = len(sizes)
            width = 0.8 / n_sizes
            x = np.arange(len(values))
            for a, size in enumerate(sizes):
                colour = colormap(a / max(n_sizes - 1, 1) * 0.9)
                ax.bar(
                    x - 0.4 + width * (a + 0.5),
                    table[a],
                    width=width,
                    color=colour,
                    label=f"n = {size}",
                )
            ax.set_xticks(x, ticks)
            ax.set_ylim(0, 1)
            ax.set_ylabel("fraction of fits")
            ax.grid(True, axis="y", alpha=0.3)
            ax.legend(title="training size", fontsize="small", ncols=1 + n_sizes // 6)
        else:
            image = ax.imshow(
                table, cmap=cmap, vmin=0, vmax=1, aspect="auto", interpolation="nearest"
            )
            ax.set_xticks(np.arange(len(values)), ticks)
            ax.set_yticks(np.arange(len(sizes)), [str(v) for v in sizes])
            ax.set_ylabel("training set size")
            for (a, b), frac in np.ndenumerate(table):
                ax.text(
                    b,
                    a,
                    f"{100 * frac:.0f}%",
                    ha="center",
                    va="center",
                    fontsize="small",
                    color="white" if frac < 0.5 else "black",
                )
            fig.colorbar(image, ax=ax, label="fraction of fits")
        ax.set_xlabel(label)
    if title:
        fig.suptitle(title)
    return fig


def _side_view_polygons(block):
    """Side-view (x, z) rectangles of a block's parts."""
    out = []
    for p in block.parts:
        x0, x1 = float(p.polygon[:, 0].min()), float(p.polygon[:, 0].max())
        out.append(np.array([[x0, p.z0], [x1, p.z0], [x1, p.z1], [x0, p.z1]]))
    return out


def plot_towers(result, *, axes=None, title=None, show_failures=True):
    """Side view of the towers of :func:`~skcontact.experiments.towers.build_towers`, blocks coloured one by one.

    Parameters
    ----------
    result : TowerResult
        The towers.
    axes : sequence of matplotlib Axes, default=None
        One axes per tower; None creates a figure with one panel per tower.
    title : str, default=None
        Figure title; None writes the count of blocks placed without collapse.
    show_failures : bool, default=True
        Draw each failed placement as a dashed red outline where the block was put.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Examples
    --------
    See :func:`~skcontact.experiments.towers.build_towers` for ``result``; then

    >>> fig = plot_towers(result)  # doctest: +SKIP
    >>> fig.savefig("towers.png")  # doctest: +SKIP
    """
    plt = _pyplot()
    Polygon = import_optional("matplotlib.patches", extra="plot", purpose="Plotting").Polygon
    n = len(result.records)
    if axes is None:
        fig, axes = plt.subplots(1, n, figsize=(2.6 * n + 0.6, 4.2), sharey=True, squeeze=False)
        axes = axes[0]
    else:
        axes = list(np.ravel(axes))
        fig = axes[0].figure
    cmap = plt.get_cmap("tab10")
    board = result.board
    bx0, bx1 = board.parts[0].polygon[:, 0].min(), board.parts[0].polygon[:, 0].max()
    z_top = max(
        [board.z_max] + [r["block"].z_max for rs in result.records for r in rs if r["block"]]
    )
    for t, (ax, recs) in enumerate(zip(axes, result.records)):
        for poly in _side_view_polygons(board):
            ax.add_patch(Polygon(100 * poly, closed=True, fc="0.6", ec="0.3", lw=0.8))
        n_ok = 0
        for k, rec in enumerate(recs):
            block = rec["block"]
            if block is None:
                continue
            if rec["success"]:
                n_ok += 1
                for poly in _side_view_polygons(block):
                    ax.add_patch(
                        Polygon(100 * poly, closed=True, fc=cmap(k % 10), ec="k", lw=0.8, alpha=0.9)
                    )
                c = block.center_of_mass()
                zc = 0.5 * (block.z_min + block.z_max)
                ax.text(
                    100 * c[0],
                    100 * zc,
                    f"{k + 1}",
                    ha="center",
                    va="center",
                    fontsize=9,
                    color="white",
                    fontweight="bold",
                )
            elif show_failures:
                for poly in _side_view_polygons(block):
                    ax.add_patch(
                        Polygon(100 * poly, closed=True, fill=False, ec="red", ls="--", lw=1.2)
                    )
                c = block.center_of_mass()
                ax.text(
                    100 * c[0],
                    100 * block.z_max + 0.3,
                    f"{k + 1} fell",
                    ha="center",
                    va="bottom",
                    fontsize=8,
                    color="red",
                )
        names = ", ".join(f"{k + 1} {r['name']}" for k, r in enumerate(recs))
        ax.set_title(f"tower {t + 1}: {n_ok}/{len(recs)} placed", fontsize=10)
        ax.set_xlabel(names, fontsize=7)
        ax.set_xlim(100 * bx0 - 3, 100 * bx1 + 3)
        ax.set_ylim(100 * board.z_min - 0.5, 100 * z_top + 2)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=8)
    axes[0].set_ylabel("height (cm)")
    if title is None:
        title = (
            f"Block towers by placement search: {result.n_placed} of {result.n_attempted} "
            "blocks placed without collapse (side view, cm)"
        )
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig
