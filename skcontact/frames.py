"""Interaction frames: expressing world-frame contacts relative to the interaction.

Section 2.2 of Kroemer et al. (2018). An interaction frame is an origin ``rho`` and three
orthonormal axes ``a_x, a_y, a_z`` given in world coordinates, stored as the columns of a
rotation matrix ``R = [a_x, a_y, a_z]``. A contact with world position ``p`` and direction
(normal or force) ``u`` becomes ``p' = R^T (p - rho)`` and ``u' = R^T u``.

The frame is either known completely (e.g. the palm pose in blind grasping) or only through an
origin and its first axis (e.g. the object's centre and gravity, or a revolute joint). In the
second case the remaining axes are chosen from the contacts themselves, see
:func:`interaction_frame`.

The geometry is available as a plain function (:func:`interaction_frame`) and as the
scikit-learn transformer :class:`ContactFrameAligner`.
"""

from __future__ import annotations

import copy
import numbers
import warnings
from typing import ClassVar

import joblib
import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from ._contact_sets import check_contact_sets
from ._estimator import CachedParamNamesMixin
from ._frame_geometry import _axis_frames, _check_vector, _same_value, _set_means
from ._geometry import _row_norms, _unit_rows

__all__ = ["ContactFrameAligner", "interaction_frame"]

#: Direction of gravity in the world frame used by default (z up).
GRAVITY = np.array([0.0, 0.0, -1.0])

# GRAVITY as the rows of a constant default axis become, normalised (it is a unit vector;
# computed the same way so that nothing depends on that).
_UNIT_GRAVITY = np.where(
    _unit_rows(GRAVITY[None])[1][:, None], GRAVITY, _unit_rows(GRAVITY[None])[0]
)
_UNIT_GRAVITY.setflags(write=False)

_ORTHONORMAL_TOL = 1e-6
_UNIT_TOL = 1e-6  # as in the extractors: relative error on a normal's length


@validate_params(
    {
        "points": ["array-like"],
        "origin": ["array-like", None],
        "axis": ["array-like"],
        "handedness": [StrOptions({"right", "left"})],
        "reference": ["array-like", None],
        "tol": [Interval(numbers.Real, 0.0, 1.0, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def interaction_frame(
    points, origin=None, axis=GRAVITY, *, handedness="right", reference=None, tol=1e-9
):
    """Interaction frame of one contact set from an origin and a first axis.

    Implements Section 2.2 of Kroemer et al. (2018). The positions are translated to the
    origin ``rho`` and projected onto the plane normal to ``a_x``,
    ``p'_j = (p_j - rho) - a_x^T (p_j - rho) a_x``. The second axis ``a_y`` is the eigenvector
    of the second-moment matrix ``S = n^{-1} sum_j p'_j p'_j^T`` with the largest eigenvalue,
    signed so that ``sum_j a_y^T (p_j - rho) >= 0``, and ``a_z = a_x x a_y`` (right-handed)
    or ``a_z = -(a_x x a_y)`` (left-handed).

    Degenerate cases are resolved by a fixed, documented rule, so the result is always finite
    and deterministic. Let ``r`` be the *reference direction*: ``reference`` projected onto the
    plane and normalised, or, when ``reference`` is None or (nearly) parallel to ``a_x``, the
    world basis vector ``e_k`` with the smallest ``|a_x[k]|`` (lowest ``k`` on ties) projected
    and normalised.

    - *No spread in the plane* (empty set, a single contact on the axis, all contacts on the
      axis: ``trace(S) <= tol^2 * n^{-1} sum_j |p_j - rho|^2``): ``a_y = r``.
    - *Tied eigenvalues* (``lambda_1 - lambda_2 <= tol * trace(S)``, e.g. contacts spread
      evenly around the axis): ``a_y`` is the direction of the projected mean of the contacts
      (which lies in the tied eigenspace and satisfies the sign rule); if that mean is zero too
      (relative to ``tol``), ``a_y = r``.
    - *Sign undecided* (``|sum_j a_y^T p'_j| <= tol * sqrt(n * sum_j |p'_j|^2)``, e.g. contacts
      symmetric about the origin): the sign whose angle to ``r``, measured positive from
      ``r`` towards ``a_x x r``, lies in ``(-90, 90]`` degrees is taken.

    Away from these cases the frame is equivariant: moving the contacts, the origin and the
    axis by one rigid motion moves the frame with them. In the degenerate cases it depends on
    the world-fixed reference direction (no equivariant choice exists there).

    Parameters
    ----------
    points : array-like of shape (n_contacts, 3)
        Contact positions in world coordinates; may be empty.
    origin : array-like of shape (3,), default=None
        The frame origin ``rho``; None uses the mean of the points (the zero vector for an
        empty set).
    axis : array-like of shape (3,), default=(0, 0, -1)
        The first axis ``a_x`` (normalised here), by default gravity for a z-up world.
    handedness : {"right", "left"}, default="right"
        Orientation of the frame: ``det(R) = +1`` or ``-1``.
    reference : array-like of shape (3,), default=None
        Reference direction used to resolve degenerate cases, see above.
    tol : float, default=1e-9
        Relative tolerance that decides degenerate cases.

    Returns
    -------
    rotation : ndarray of shape (3, 3)
        Orthonormal matrix whose columns are ``a_x, a_y, a_z`` in world coordinates.
    origin : ndarray of shape (3,)
        The origin used.

    See Also
    --------
    ContactFrameAligner : Applies the frames to whole datasets of contact sets.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.frames import interaction_frame
    >>> pts = np.array([[2.0, 0.0, 0.0], [-1.0, 0.0, 1.0], [0.0, 0.1, 0.0]])
    >>> R, rho = interaction_frame(pts, origin=np.zeros(3), axis=[0, 0, -1])
    >>> np.round(R, 6)
    array([[ 0.,  1.,  0.],
           [ 0.,  0., -1.],
           [-1.,  0.,  0.]])
    >>> np.round(R.T @ pts[0], 6) + 0.0
    array([0., 2., 0.])
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.size == 0:
        pts = pts.reshape(0, 3)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be an array of shape (n_contacts, 3), got {pts.shape}.")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points contains NaN or infinite values.")
    offsets = np.array([0, pts.shape[0]], dtype=np.int64)
    axis = _check_vector(axis, "axis", unit=True)
    ref = None if reference is None else _check_vector(reference, "reference", unit=True)
    rho = _set_means(pts, offsets)[0] if origin is None else _check_vector(origin, "origin")
    R = _axis_frames(
        pts, offsets, rho[None], axis[None], handedness=handedness, reference=ref, tol=tol
    )[0]
    return R, rho


# ---------------------------------------------------------------------------- transformer


def _default_columns(d):
    if d == 3:
        return (0, 1, 2), ()
    if d == 6:
        return (0, 1, 2), ((3, 4, 5),)
    if d == 9:
        return (0, 1, 2), ((3, 4, 5), (6, 7, 8))
    raise ValueError(
        f"Contacts have {d} features; default columns exist only for d = 3 (positions), "
        "6 (positions, normals) and 9 (positions, normals, forces). Pass position_columns "
        "and direction_columns."
    )


# Resolved default columns per number of features d; transform needs them several times per
# call. Explicit columns (lists, arrays, tuples) are resolved and checked every time.
_RESOLVED_COLUMNS = {}


def _resolve_columns(position_columns, direction_columns, d):
    if position_columns is not None or direction_columns is not None or type(d) is not int:
        return _resolve_columns_uncached(position_columns, direction_columns, d)
    known = _RESOLVED_COLUMNS.get(d)
    if known is None:
        known = _resolve_columns_uncached(position_columns, direction_columns, d)
        for array in known:
            array.setflags(write=False)
        _RESOLVED_COLUMNS[d] = known
    return known


def _resolve_columns_uncached(position_columns, direction_columns, d):
    default_pos, default_dir = (
        _default_columns(d)
        if (position_columns is None or direction_columns is None)
        else (None, None)
    )
    pos = default_pos if position_columns is None else position_columns
    dirs = default_dir if direction_columns is None else direction_columns
    pos = np.asarray(pos)
    if pos.shape != (3,) or not np.issubdtype(pos.dtype, np.integer):
        raise ValueError(f"position_columns must be 3 integers, got {position_columns!r}.")
    dirs = np.asarray(dirs)
    if dirs.size == 0:
        dirs = np.empty((0, 3), dtype=np.int64)
    elif not np.issubdtype(dirs.dtype, np.integer) or dirs.size % 3:
        raise ValueError(
            "direction_columns must be a sequence of column triples (or a flat list of 3k "
            f"integers), got {direction_columns!r}."
        )
    dirs = dirs.reshape(-1, 3)
    used = np.concatenate([pos, dirs.ravel()])
    if np.any(used < 0) or np.any(used >= d):
        raise ValueError(f"Column indices must lie in [0, {d}); got {used.tolist()}.")
    if np.unique(used).size != used.size:
        raise ValueError(f"position_columns and direction_columns overlap: {used.tolist()}.")
    return pos.astype(np.int64), dirs.astype(np.int64)


def _tag(params):
    """Provenance tag of the aligner's output (a hash of its parameters)."""
    return "ContactFrameAligner:" + joblib.hash(params)


class ContactFrameAligner(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Express world-frame contact sets in per-sample interaction frames.

    Each contact's position columns are translated and rotated, ``p' = R^T (p - rho)``; its
    direction columns (normals, forces) are rotated, ``u' = R^T u``; any other column passes
    through unchanged. ``R = [a_x, a_y, a_z]`` holds the frame axes in world coordinates.

    Two kinds of frame (Section 2.2 of Kroemer et al., 2018):

    - ``frame="full"``: the whole frame is known per sample (e.g. the palm pose), from the
      metadata entry ``rotation_key`` (``(n_samples, 3, 3)``, columns = axes) or one constant
      ``rotation``.
    - ``frame="axis"``: only the origin and the first axis ``a_x`` are known (e.g. the
      object's centre and gravity); ``a_y`` and ``a_z`` are chosen from the contacts' second
      moments, see :func:`interaction_frame` (including its rule for degenerate cases).

    The transformer is stateless: ``fit`` only records the number of contact features, and
    every set is mapped independently of all others. The output keeps the input's provenance
    (:meth:`ContactSets.map` with a tag hashed from the parameters), so two folds of one
    dataset aligned alike are views of one derived dataset, which a kernel downstream uses to
    share Gram matrices between folds.

    Parameters
    ----------
    frame : {"axis", "full"}, default="axis"
        Whether the frame is built from an origin and one axis, or given completely.
    origin : {"auto", "metadata", "mean"} or array-like of shape (3,), default="auto"
        Frame origin ``rho``: the metadata entry ``origin_key`` (``"metadata"``), the mean of
        each set's contact positions (``"mean"``; the zero vector for an empty set), one
        constant point, or ``"auto"``: the metadata entry if present, else the mean.
    axis : {"auto", "metadata"} or array-like of shape (3,), default="auto"
        First axis ``a_x`` for ``frame="axis"`` (normalised; must be non-zero): the metadata
        entry ``axis_key``, one constant vector, or ``"auto"``: the metadata entry if present,
        else gravity ``(0, 0, -1)`` of a z-up world.
    rotation : "metadata" or array-like of shape (3, 3), default="metadata"
        Frame axes for ``frame="full"``: the metadata entry ``rotation_key`` or one constant
        matrix. It must be orthonormal (``|R^T R - I| <= 1e-6``); it is used as given.
    origin_key, axis_key, rotation_key : str, default="origin", "axis", "rotation"
        Metadata names of the per-sample origin ``(n, 3)``, axis ``(n, 3)`` and rotation
        ``(n, 3, 3)``.
    position_columns : array-like of 3 int, default=None
        Columns holding the position. None: ``(0, 1, 2)`` (only defined, like the direction
        default, for d = 3, 6 or 9).
    direction_columns : sequence of int triples, default=None
        Columns holding direction vectors (rotated only), e.g. ``[(3, 4, 5)]``. None: none for
        d = 3, the normals ``(3, 4, 5)`` for d = 6, normals and forces ``(3, 4, 5), (6, 7, 8)``
        for d = 9. Pass ``[]`` to rotate none.
    handedness : {"right", "left"}, default="right"
        For ``frame="axis"``: ``a_z = a_x x a_y`` (``det R = +1``) or its negative
        (``det R = -1``). Ignored for ``frame="full"``.
    reference : array-like of shape (3,), default=None
        For ``frame="axis"``: reference direction resolving degenerate sets, see
        :func:`interaction_frame`.
    tol : float, default=1e-9
        For ``frame="axis"``: relative tolerance that decides degenerate sets.
    normal_columns : "auto", None or sequence of int triples, default="auto"
        Direction columns that hold unit normals: a normal of length off 1 by more than 1e-6
        is renormalised with a ``UserWarning`` and a zero normal raises ``ValueError``;
        other direction columns (forces) are rotated as they are. ``"auto"``: ``(3, 4, 5)``
        when ``direction_columns`` is None and d is 6 or 9 (the default layouts), none
        otherwise. None or ``[]``: no column is treated as a normal (e.g. forces in
        columns 3:6).

    Attributes
    ----------
    n_contact_features_ : int
        Number of features per contact seen in :meth:`fit` (the per-contact width, named as
        in the kernels). There is no ``n_features_in_``: the input is contact sets, not a
        2-D array, and scikit-learn requires that attribute only of array estimators.

    See Also
    --------
    interaction_frame : The frame of one set as a plain function.

    Notes
    -----
    The output metadata is the input metadata plus ``"frame_rotation"`` ``(n, 3, 3)`` and
    ``"frame_origin"`` ``(n, 3)``, the frames used (in world coordinates). Input entries such
    as ``"origin"`` and ``"axis"`` are kept unchanged, i.e. still in world coordinates.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import ContactSets
    >>> from skcontact.frames import ContactFrameAligner
    >>> X = ContactSets.from_list(
    ...     [np.array([[1.0, 1.0, 0.0, 0.0, 0.0, 1.0]])],
    ...     metadata={"origin": [[1.0, 0.0, 0.0]], "rotation": [np.eye(3)[:, [1, 2, 0]]]},
    ... )
    >>> Xt = ContactFrameAligner(frame="full").fit_transform(X)
    >>> Xt[0]
    array([[1., 0., 0., 0., 1., 0.]])
    >>> sorted(Xt.metadata)
    ['frame_origin', 'frame_rotation', 'origin', 'rotation']
    """

    def __init__(
        self,
        frame="axis",
        origin="auto",
        axis="auto",
        rotation="metadata",
        *,
        origin_key="origin",
        axis_key="axis",
        rotation_key="rotation",
        position_columns=None,
        direction_columns=None,
        handedness="right",
        reference=None,
        tol=1e-9,
        normal_columns="auto",
    ):
        self.frame = frame
        self.origin = origin
        self.axis = axis
        self.rotation = rotation
        self.origin_key = origin_key
        self.axis_key = axis_key
        self.rotation_key = rotation_key
        self.position_columns = position_columns
        self.direction_columns = direction_columns
        self.handedness = handedness
        self.reference = reference
        self.tol = tol
        self.normal_columns = normal_columns

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        return tags

    _parameter_constraints: ClassVar[dict] = {
        "frame": [StrOptions({"axis", "full"})],
        "origin": [StrOptions({"auto", "metadata", "mean"}), "array-like"],
        "axis": [StrOptions({"auto", "metadata"}), "array-like"],
        "rotation": [StrOptions({"metadata"}), "array-like"],
        "origin_key": [str],
        "axis_key": [str],
        "rotation_key": [str],
        "position_columns": ["array-like", None],
        "direction_columns": ["array-like", None],
        "normal_columns": [StrOptions({"auto"}), "array-like", None],
        "handedness": [StrOptions({"right", "left"})],
        "reference": ["array-like", None],
        "tol": [Interval(numbers.Real, 0.0, 1.0, closed="left")],
    }

    # ------------------------------------------------------------------ validation
    def _validate_params_for(self, X):
        """Checks that depend on the data (the parameters' types are checked at fit)."""
        if self.reference is not None:
            _check_vector(self.reference, "reference", unit=True)
        if len(X) or X.n_features:
            _resolve_columns(self.position_columns, self.direction_columns, X.n_features)
            self._normal_columns(X.n_features)
        self._origin_mode(X)
        if self.frame == "axis":
            mode = self._axis_mode(X)
            if mode == "metadata":
                axes = self._metadata(X, self.axis_key, (3,), "axis")
                _, none = _unit_rows(axes)
                if np.any(none):
                    i = int(np.flatnonzero(none)[0])
                    raise ValueError(f"Sample {i}: metadata[{self.axis_key!r}] is a zero vector.")
            elif not isinstance(self.axis, str):
                _check_vector(self.axis, "axis", unit=True)
        else:
            if isinstance(self.rotation, str):
                rots = self._metadata(X, self.rotation_key, (3, 3), "rotation")
            else:
                rot = np.asarray(self.rotation, dtype=np.float64)
                if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
                    raise ValueError(
                        f"rotation must be a finite (3, 3) array, got shape {rot.shape}."
                    )
                rots = rot[None]
            err = np.abs(np.swapaxes(rots, 1, 2) @ rots - np.eye(3)).max(axis=(1, 2))
            if np.any(err > _ORTHONORMAL_TOL):
                i = int(np.flatnonzero(err > _ORTHONORMAL_TOL)[0])
                where = (
                    f"Sample {i}: metadata[{self.rotation_key!r}]"
                    if isinstance(self.rotation, str)
                    else "rotation"
                )
                raise ValueError(
                    f"{where} is not orthonormal (max |R^T R - I| = {err[i]:.3g}); its columns "
                    "must be the frame axes in world coordinates."
                )

    def _normal_columns(self, d):
        """The column triples holding unit normals, shape (k, 3)."""
        cols = self.normal_columns
        if isinstance(cols, str):
            if self.direction_columns is None and d in (6, 9):
                return np.array([[3, 4, 5]], dtype=np.int64)
            return np.empty((0, 3), dtype=np.int64)
        if cols is None:
            return np.empty((0, 3), dtype=np.int64)
        cols = np.asarray(cols)
        if cols.size == 0:
            return np.empty((0, 3), dtype=np.int64)
        _, dirs = _resolve_columns(self.position_columns, self.direction_columns, d)
        if not np.issubdtype(cols.dtype, np.integer) or cols.size % 3:
            raise ValueError(
                "normal_columns must be a sequence of column triples (or a flat list of 3k "
                f"integers), got {self.normal_columns!r}."
            )
        cols = cols.reshape(-1, 3).astype(np.int64)
        known = {tuple(t) for t in dirs.tolist()}
        for t in cols.tolist():
            if tuple(t) not in known:
                raise ValueError(
                    f"normal_columns {tuple(t)} is not one of the direction_columns "
                    f"{sorted(known)}; normals must be direction columns (rotated, not moved)."
                )
        return cols

    def _check_normals(self, X):
        """Reject zero normals, warn about non-unit ones; return (triples, any non-unit)."""
        cols = self._normal_columns(X.n_features)
        renorm = False
        for t in cols:
            u = X.points[:, t]
            norms = _row_norms(u)
            off = ~(np.abs(norms - 1.0) <= _UNIT_TOL)
            if not np.any(off):
                continue
            rows = np.flatnonzero(off)
            _, zero = _unit_rows(u[rows])
            columns = tuple(int(c) for c in t)
            j = int(rows[np.flatnonzero(zero)[0]]) if np.any(zero) else int(rows[0])
            i = int(np.searchsorted(X.offsets, j, side="right") - 1)
            where = f"Sample {i}: contact {j - int(X.offsets[i])}"
            if np.any(zero):
                raise ValueError(
                    f"{where} has a zero normal vector in columns {columns}; normals must be "
                    "unit vectors (pass normal_columns=None if these columns are not normals)."
                )
            warnings.warn(
                f"{where} has a normal of length {norms[j]:.6g} in columns {columns}; "
                "normals are renormalised to unit length (pass normal_columns=None if these "
                "columns are not normals).",
                UserWarning,
                stacklevel=3,
            )
            renorm = True
        return cols, renorm

    def _origin_mode(self, X):
        origin = self.origin
        if isinstance(origin, str):
            if origin == "auto":
                return "metadata" if self.origin_key in X.metadata else "mean"
            if origin == "metadata":
                self._metadata(X, self.origin_key, (3,), "origin")
                return "metadata"
            return "mean"
        _check_vector(origin, "origin")
        return "constant"

    def _axis_mode(self, X):
        axis = self.axis
        if isinstance(axis, str):
            if axis == "auto":
                return "metadata" if self.axis_key in X.metadata else "constant"
            self._metadata(X, self.axis_key, (3,), "axis")
            return "metadata"
        return "constant"

    @staticmethod
    def _metadata(X, key, shape, what):
        if key not in X.metadata:
            raise ValueError(
                f"X has no metadata entry {key!r} for the frame {what}; available entries: "
                f"{sorted(X.metadata)}. Attach it to the ContactSets or pass a constant {what}."
            )
        arr = np.asarray(X.metadata[key], dtype=np.float64)
        if arr.shape[1:] != shape:
            raise ValueError(
                f"metadata[{key!r}] must have shape (n_samples, {', '.join(map(str, shape))}), "
                f"got {arr.shape}."
            )
        bad = ~np.isfinite(arr.reshape(arr.shape[0], -1)).all(axis=1)
        if np.any(bad):
            raise ValueError(
                f"Sample {int(np.flatnonzero(bad)[0])}: metadata[{key!r}] is not finite."
            )
        return arr

    # ------------------------------------------------------------------ API
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Validate the parameters and record the number of contact features.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_i, d) or ndarray (n, max_n, d)
            World-frame contact sets (with the metadata the parameters refer to).
        y : None
            Ignored.

        Returns
        -------
        self : ContactFrameAligner
            The transformer.
        """
        X = check_contact_sets(X)
        self._validate_params_for(X)
        self.n_contact_features_ = X.n_features
        # transform skips scikit-learn's parameter validation (and the hash of the
        # parameters) while the parameters equal these validated ones.
        params = self.get_params()
        self._fit_params_tag = (copy.deepcopy(params), _tag(params))
        return self

    def _validated_tag(self, params):
        """The provenance tag of ``params`` if they equal the ones ``fit`` validated."""
        known = getattr(self, "_fit_params_tag", None)
        if known is None:
            return None
        fitted, tag = known
        if fitted.keys() != params.keys():
            return None
        if all(_same_value(params[k], fitted[k]) for k in params):
            return tag
        return None

    def transform(self, X):
        """Express each set in its interaction frame.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_i, d) or ndarray (n, max_n, d)
            World-frame contact sets. Works without a prior :meth:`fit` (stateless); after
            one, ``d`` must match.

        Returns
        -------
        ContactSets
            The sets in interaction-frame coordinates, same shape and provenance-linked to
            ``X`` (derived :attr:`~ContactSets.source`, same :attr:`~ContactSets.indices`),
            with metadata ``"frame_rotation"`` and ``"frame_origin"`` added.
        """
        # Stateless: the parameters may have changed since fit (or there was none); they are
        # validated again unless they equal the ones fit validated.
        params = self.get_params()
        tag = self._validated_tag(params)
        if tag is None:
            self._validate_params()
            tag = _tag(params)
        X = check_contact_sets(X, n_features=getattr(self, "n_contact_features_", None))
        self._validate_params_for(X)
        self._check_normals(X)
        if len(X) == 0:
            metadata = dict(X.metadata)
            metadata["frame_rotation"] = np.empty((0, 3, 3))
            metadata["frame_origin"] = np.empty((0, 3))
            return X.derive(X.points, tag=tag, metadata=metadata)
        self._check_overflow(X)
        return X.map(self._align, tag=tag)

    def _check_overflow(self, X):
        """Raise, naming the sample, if a contact of ``X`` overflows in its frame."""
        # |R^T (p - rho)| <= sqrt(3) (|p| + |rho|) entrywise: below 1e307 nothing can overflow,
        # so only data that large pays for aligning the view on its own to look.
        pos_cols, _ = _resolve_columns(self.position_columns, self.direction_columns, X.n_features)
        big = X.points.size and np.max(np.abs(X.points[:, pos_cols])) > 1e307
        if not big and self._origin_mode(X) == "metadata":
            big = np.max(np.abs(np.asarray(X.metadata[self.origin_key], dtype=np.float64))) > 1e307
        elif not big and self._origin_mode(X) == "constant":
            big = np.max(np.abs(np.asarray(self.origin, dtype=np.float64))) > 1e307
        if not big:
            return
        points = self._align(X, keep_overflow=True)[0]
        finite = np.isfinite(points).all(axis=1)
        if not np.all(finite):
            j = int(np.flatnonzero(~finite)[0])
            i = int(np.searchsorted(X.offsets, j, side="right") - 1)
            raise ValueError(
                f"Sample {i}: contact {j - int(X.offsets[i])} overflows float64 in the "
                "interaction frame (its coordinates relative to the origin exceed ~1e308); "
                "express positions in metres or move the origin closer to the contacts."
            )

    def _frames(self, X):
        """Per-sample (rotations, origins) for validated sets ``X``."""
        n = len(X)
        pos_cols, _ = _resolve_columns(self.position_columns, self.direction_columns, X.n_features)
        positions = X.points[:, pos_cols]
        mode = self._origin_mode(X)
        if mode == "metadata":
            origins = np.asarray(X.metadata[self.origin_key], dtype=np.float64).reshape(n, 3)
        elif mode == "mean":
            origins = _set_means(positions, X.offsets)
        else:
            origins = np.tile(np.asarray(self.origin, dtype=np.float64), (n, 1))
        if self.frame == "full":
            if isinstance(self.rotation, str):
                rots = np.array(X.metadata[self.rotation_key], dtype=np.float64).reshape(n, 3, 3)
            else:
                rots = np.tile(np.asarray(self.rotation, dtype=np.float64), (n, 1, 1))
            return rots, origins
        # Axes of any finite magnitude are normalised (overflow-safe). Rows the validation
        # rejects (zero or non-finite axes) can only occur outside the requested view when a
        # whole root is mapped; keep them finite there.
        if self._axis_mode(X) == "metadata":
            axes = np.asarray(X.metadata[self.axis_key], dtype=np.float64).reshape(n, 3)
            axes, none = _unit_rows(axes)
            axes = np.where(none[:, None], GRAVITY, axes)
        elif isinstance(self.axis, str):
            axes = np.tile(_UNIT_GRAVITY, (n, 1))
        else:
            # One constant axis: normalised once (row by row, so the same values as
            # normalising every copy).
            axis, none = _unit_rows(np.asarray(self.axis, dtype=np.float64).reshape(1, 3))
            axes = np.tile(np.where(none[:, None], GRAVITY, axis), (n, 1))
        ref = None if self.reference is None else _check_vector(self.reference, "", unit=True)
        rots = _axis_frames(
            positions,
            X.offsets,
            origins,
            axes,
            handedness=self.handedness,
            reference=ref,
            tol=self.tol,
        )
        return rots, origins

    def _align(self, X, keep_overflow=False):
        """The set-by-set mapping handed to :meth:`ContactSets.map`."""
        pos_cols, dir_cols = _resolve_columns(
            self.position_columns, self.direction_columns, X.n_features
        )
        rots, origins = self._frames(X)
        # Keep rows outside a validated view finite (see _frames). Inside the view origins and
        # frames are finite: means and second moments are computed overflow-safe, and a
        # contact that overflows relative to its origin is reported by transform.
        origins = np.where(np.isfinite(origins), origins, 0.0)
        bad = ~np.isfinite(rots).all(axis=(1, 2))
        rots[bad] = np.eye(3)
        rep = np.repeat(np.arange(len(X)), X.counts)
        rt = rots[rep]  # (n_total, 3, 3)
        points = X.points
        normal_cols = self._normal_columns(X.n_features)
        if normal_cols.size:
            # Renormalise the non-unit normals (transform warned); unit ones stay bitwise.
            points = points.copy()
            for cols in normal_cols:
                u = points[:, cols]
                off = ~(np.abs(_row_norms(u) - 1.0) <= _UNIT_TOL)
                if np.any(off):
                    points[np.ix_(off, cols)] = _unit_rows(u[off])[0]
        out = points.copy()
        out[:, pos_cols] = np.einsum("kji,kj->ki", rt, points[:, pos_cols] - origins[rep])
        for cols in dir_cols:
            out[:, cols] = np.einsum("kji,kj->ki", rt, points[:, cols])
        if not keep_overflow:
            # Contacts of the view that overflow were reported by transform; rows outside it
            # must stay finite for the derived dataset.
            out[~np.isfinite(out)] = 0.0
        metadata = dict(X.metadata)
        metadata["frame_rotation"] = rots
        metadata["frame_origin"] = origins
        return out, X.offsets, metadata
