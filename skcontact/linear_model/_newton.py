"""Newton / IRLS solver of binary kernel logistic regression in the dual, and its numba helpers.

:func:`newton_binary` minimises ``C sum_i s_i log(1 + exp(-y_i f_i)) + theta^T K theta / 2``
with ``f = K theta + b`` on a training Gram matrix ``K`` (see its Notes for the system solved).
"""

import numpy as np
from numba import njit, types
from numba.np.linalg import _LAPACK, ensure_lapack

__all__ = ["newton_binary"]

# LAPACK ``dpotrf`` as numba binds it (scipy's LAPACK, resolved by symbol name, so the compiled
# solver stays in numba's on-disk cache); called without the GIL.
ensure_lapack()
_DPOTRF = _LAPACK().numba_xxpotrf(types.float64)
_KIND_D = ord("d")
_UPLO_U = ord("U")
# status codes of the compiled solver, in the order of _STATUS
_STATUS = ("converged", "max_iter", "line_search", "not_pd")
_CONVERGED, _MAX_ITER, _LINE_SEARCH, _NOT_PD = range(4)

# |y f| beyond this is treated as this value when forming the Newton weights. The weights are
# then ~1e-130 (instead of underflowing to 0 against a residual that overflows to inf); the
# gradient is unaffected to machine precision.
_MARGIN_CLIP = 600.0
# Armijo sufficient-decrease constant and the longest backtracking sequence.
_ARMIJO = 1e-4
_MAX_HALVINGS = 40
# Relative objective change treated as "flat" (rounding level) by the line search.
_FLAT = 64 * np.finfo(float).eps
# Chord (simplified-Newton) steps reuse the last factorisation once the last full Newton step
# moved the decision values by at most _CHORD_START, and are kept while each contracts the
# previous step by at least _CHORD_RATE.
_CHORD_START = 0.5
_CHORD_RATE = 0.25


# --------------------------------------------------------------------------------------------
# compiled helpers (everything below runs without the GIL, so fits scale over threads)
# --------------------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _newton_weights(f, y, sqrt_s, c):
    """Square-root weights ``S`` and scaled working response ``C * t`` at decision values f.

    With z = y f, W = s sigma(z) sigma(-z) = S**2 and t = S f + sqrt(s) y exp(-z / 2), so that
    S * t = W f - s (p - y01) without ever dividing by S.
    """
    n = f.shape[0]
    S = np.empty(n)
    ct = np.empty(n)
    for i in range(n):
        z = y[i] * f[i]
        if z > _MARGIN_CLIP:
            z = _MARGIN_CLIP
        elif z < -_MARGIN_CLIP:
            z = -_MARGIN_CLIP
        h = 0.5 * z
        S[i] = sqrt_s[i] * 0.5 / np.cosh(h)
        ct[i] = c * (S[i] * f[i] + sqrt_s[i] * y[i] * np.exp(-h))
    return S, ct


@njit(cache=True, nogil=True)
def _fill_system(K, S, c, out):
    """Lower triangle of ``B = I + c * diag(S) K diag(S)`` into the C-ordered ``out``."""
    n = K.shape[0]
    for i in range(n):
        cs = c * S[i]
        for j in range(i):
            out[i, j] = cs * K[i, j] * S[j]
        out[i, i] = 1.0 + cs * K[i, i] * S[i]


@njit(cache=True, nogil=True)
def _symmetrize(K):
    """``(K + K.T) / 2`` (a new C-ordered array), ``max |K - K.T|`` and ``max |tril(K)|``.

    The lower triangle is computed row by row; the mirror copy works on 64 x 64 tiles so that
    the transposed writes stay in cache.
    """
    n = K.shape[0]
    out = np.empty((n, n))
    asym = 0.0
    scale = 0.0
    for i in range(n):
        for j in range(i + 1):
            a = K[i, j]
            b = K[j, i]
            asym = max(asym, abs(a - b))
            scale = max(scale, abs(a))
            out[i, j] = 0.5 * (a + b)
    tile = 64
    for i0 in range(0, n, tile):
        for j0 in range(0, i0 + 1, tile):
            for i in range(i0, min(i0 + tile, n)):
                for j in range(j0, min(j0 + tile, i)):
                    out[j, i] = out[i, j]
    return out, asym, scale


@njit(cache=True, nogil=True)
def _objective(f, y, s, c, theta, k_theta):
    """``c * sum_i s_i log(1 + exp(-y_i f_i)) + theta . K theta / 2``."""
    loss = 0.0
    pen = 0.0
    for i in range(f.shape[0]):
        m = -y[i] * f[i]
        if m > 0:
            loss += s[i] * (m + np.log1p(np.exp(-m)))
        else:
            loss += s[i] * np.log1p(np.exp(m))
        pen += theta[i] * k_theta[i]
    return c * loss + 0.5 * pen


@njit(cache=True, nogil=True)
def _residual(f, y, s, c, theta):
    """Dual residual ``theta + c s (p - y01)`` and ``c sum_i s_i (p_i - y01_i)``."""
    n = f.shape[0]
    r = np.empty(n)
    gamma = 0.0
    for i in range(n):
        z = y[i] * f[i]
        if z >= 0:
            e = np.exp(-z)
            q = e / (1.0 + e)
        else:
            q = 1.0 / (1.0 + np.exp(z))
        g = -c * s[i] * y[i] * q
        r[i] = theta[i] + g
        gamma += g
    return r, gamma


@njit(cache=True, nogil=True)
def _slope(f, y, s, c, d_f, k_theta, d_theta):
    """Directional derivative of the objective along (d_theta, d_b) (with d_f = K d_theta + d_b)."""
    g = 0.0
    pen = 0.0
    for i in range(f.shape[0]):
        z = y[i] * f[i]
        # d loss / d f_i = -y_i sigma(-z_i)
        if z >= 0:
            e = np.exp(-z)
            q = e / (1.0 + e)
        else:
            q = 1.0 / (1.0 + np.exp(z))
        g -= s[i] * y[i] * q * d_f[i]
        pen += k_theta[i] * d_theta[i]
    return c * g + pen


@njit(cache=True, nogil=True)
def _sym_matvec(K, a):
    """``K @ a`` for a symmetric C-ordered K, as row updates (contiguous, vectorisable)."""
    n = K.shape[0]
    out = np.zeros(n)
    m = n - n % 4
    for j in range(0, m, 4):  # four rows per pass over out: fewer loads and stores of out
        a0, a1, a2, a3 = a[j], a[j + 1], a[j + 2], a[j + 3]
        for i in range(n):
            out[i] += (a0 * K[j, i] + a1 * K[j + 1, i]) + (a2 * K[j + 2, i] + a3 * K[j + 3, i])
    for j in range(m, n):
        aj = a[j]
        for i in range(n):
            out[i] += aj * K[j, i]
    return out


@njit(cache=True, nogil=True)
def _dot(a, b):
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@njit(cache=True, nogil=True)
def _max_abs(a):
    m = 0.0
    for i in range(a.shape[0]):
        m = max(m, abs(a[i]))
    return m


@njit(cache=True, nogil=True)
def _cholesky(work):
    """Factor ``B = L L^T`` in place (lower triangle of the C-ordered work); False if not PD.

    LAPACK sees the C-ordered array as its Fortran-ordered transpose, whose upper triangle is
    the lower triangle of ``work``: ``dpotrf("U")`` leaves ``U = L^T`` there, i.e. L in the
    lower triangle of ``work``. The strict upper triangle is not referenced.
    """
    n = work.shape[0]
    return _DPOTRF(_KIND_D, _UPLO_U, n, work.ctypes, n) == 0


@njit(cache=True, nogil=True)
def _cho_solve(L, x):
    """Solve ``L L^T z = x`` in place (L: lower triangle of the factored work array)."""
    n = L.shape[0]
    for i in range(n):  # L z = x, row dot products
        # four partial sums: independent add chains (a fixed order, so results are reproducible)
        a0 = a1 = a2 = a3 = 0.0
        m = i - i % 4
        for k in range(0, m, 4):
            a0 += L[i, k] * x[k]
            a1 += L[i, k + 1] * x[k + 1]
            a2 += L[i, k + 2] * x[k + 2]
            a3 += L[i, k + 3] * x[k + 3]
        for k in range(m, i):
            a0 += L[i, k] * x[k]
        x[i] = (x[i] - ((a0 + a1) + (a2 + a3))) / L[i, i]
    for i in range(n - 1, -1, -1):  # L^T z = x, column updates along rows of L
        xi = x[i] / L[i, i]
        x[i] = xi
        for k in range(i):
            x[k] -= xi * L[i, k]


@njit(cache=True, nogil=True)
def _newton_direction(K, f, b, y, sqrt_s, C, fit_intercept, work):
    """Full Newton step from decision values f (intercept b): the new iterate (a, K a, b').

    Returns ``(ok, a, K a, b', S, x2, denom, has_factor)``. ``ok`` is False if the Newton
    system is not positive definite (the other values are then meaningless). Otherwise
    ``work`` holds the Cholesky factor, and with ``S``, ``x2 = B^{-1} S`` and ``denom = S .
    B^{-1} S`` (intercept only) it serves chord steps while ``has_factor`` (False when all
    weights underflowed with an intercept). See :func:`newton_binary`.
    """
    S, ct = _newton_weights(f, y, sqrt_s, C)
    _fill_system(K, S, C, work)
    if not _cholesky(work):
        return False, S, S, 0.0, S, S, 0.0, False
    if fit_intercept:
        x1 = ct.copy()
        _cho_solve(work, x1)
        x2 = S.copy()
        _cho_solve(work, x2)
        denom = _dot(S, x2)
        if denom > 0:
            beta = _dot(S, x1) / denom
            has_factor = True
        else:  # all weights underflowed: keep the intercept
            beta = C * b
            has_factor = False
        u = x1 - beta * x2
        b_new = beta / C
    else:
        u = ct.copy()
        _cho_solve(work, u)
        b_new = 0.0
        x2 = np.empty(0)
        denom = 0.0
        has_factor = True
    a = S * u
    return True, a, _sym_matvec(K, a), b_new, S, x2, denom, has_factor


@njit(cache=True, nogil=True)
def _chord_direction(K, L, S, x2, denom, fit_intercept, f, y, s, C, theta):
    """Simplified-Newton step (d_theta, K d_theta, d_b) with a frozen factorisation.

    ``L, S, x2, denom`` come from :func:`_newton_direction`. With the factor of the current
    point this is exactly the Newton step.
    """
    r, gamma = _residual(f, y, s, C, theta)
    x1 = C * (S * _sym_matvec(K, r))
    _cho_solve(L, x1)
    if fit_intercept:
        beta = (_dot(S, x1) - gamma) / denom
        u = x1 - beta * x2
        d_b = beta / C
    else:
        u = x1
        d_b = 0.0
    d_theta = S * u - r
    return d_theta, _sym_matvec(K, d_theta), d_b


@njit(cache=True, nogil=True)
def _newton_solve(K, y, s, C, fit_intercept, tol, max_iter, work, theta0, b0, warm, chord_start):
    """The whole solve of :func:`newton_binary`, compiled and without the GIL.

    Returns ``(theta, b, n_iter, status_code, n_factorisations)``; ``chord_start`` is
    ``_CHORD_START`` (a negative value disables chord steps).
    """
    n = K.shape[0]
    sqrt_s = np.sqrt(s)
    if warm:
        theta = theta0.copy()
        k_theta = _sym_matvec(K, theta)
        b = b0 if fit_intercept else 0.0
    else:
        theta = np.zeros(n)
        k_theta = np.zeros(n)
        if fit_intercept:
            w_pos = 0.0
            w_neg = 0.0
            for i in range(n):
                if y[i] > 0:
                    w_pos += s[i]
                elif y[i] < 0:
                    w_neg += s[i]
            b = np.log(w_pos / w_neg)
        else:
            b = 0.0
    f = k_theta + b
    obj = _objective(f, y, s, C, theta, k_theta)
    status = _MAX_ITER
    n_iter = 0
    n_factor = 0
    # factorisation available for chord steps: L in work, S_f, x2 = B^{-1} S_f, denominator
    has_factor = False
    S_f = np.empty(0)
    x2 = np.empty(0)
    denom = 0.0
    prev_step = np.inf
    while n_iter < max_iter:
        if has_factor and prev_step <= chord_start:
            d_theta, d_k_theta, d_b = _chord_direction(
                K, work, S_f, x2, denom, fit_intercept, f, y, s, C, theta
            )
            d_f = d_k_theta + d_b
            step = _max_abs(d_f)
            if step <= tol or step <= _CHORD_RATE * prev_step:
                slope = _slope(f, y, s, C, d_f, k_theta, d_theta)
                theta_t = theta + d_theta
                k_theta_t = k_theta + d_k_theta
                f_t = f + d_f
                obj_t = _objective(f_t, y, s, C, theta_t, k_theta_t)
                if step <= tol or (slope < 0 and obj_t <= obj + _ARMIJO * slope):
                    n_iter += 1
                    theta, k_theta, f, obj = theta_t, k_theta_t, f_t, obj_t
                    b += d_b
                    prev_step = step
                    if step <= tol:
                        status = _CONVERGED
                        break
                    continue
            # the chord step was not good enough: refactorise at the current point
        n_iter += 1
        n_factor += 1
        ok, a, k_a, b_new, S_f, x2, denom, has_factor = _newton_direction(
            K, f, b, y, sqrt_s, C, fit_intercept, work
        )
        if not ok:
            status = _NOT_PD
            break
        f_new = k_a + b_new
        d_f = f_new - f
        step = _max_abs(d_f)
        if step <= tol:
            theta, k_theta, b, f = a, k_a, b_new, f_new
            status = _CONVERGED
            break
        d_theta = a - theta
        d_k_theta = k_a - k_theta
        slope = _slope(f, y, s, C, d_f, k_theta, d_theta)
        if slope >= 0:
            # Not a descent direction: the objective is flat to machine precision.
            status = _CONVERGED
            break
        t = 1.0
        accepted = False
        for _ in range(_MAX_HALVINGS):
            f_t = f + t * d_f
            theta_t = theta + t * d_theta
            k_theta_t = k_theta + t * d_k_theta
            obj_t = _objective(f_t, y, s, C, theta_t, k_theta_t)
            if obj_t <= obj + _ARMIJO * t * slope or obj_t - obj <= _FLAT * abs(obj):
                accepted = True
                break
            t *= 0.5
        if not accepted:
            status = _LINE_SEARCH
            break
        theta, k_theta, f, obj = theta_t, k_theta_t, f_t, obj_t
        b = b + t * (b_new - b)
        prev_step = step if t == 1.0 else np.inf
    return theta, b, n_iter, status, n_factor


def newton_binary(K, y, s, C, fit_intercept, tol, max_iter, work, theta0=None, b0=None):
    """Minimise ``C sum_i s_i log(1 + exp(-y_i f_i)) + theta^T K theta / 2`` with f = K theta + b.

    Parameters
    ----------
    K : ndarray of shape (n, n)
        Symmetric positive semi-definite training Gram matrix (C-contiguous float64).
    y : ndarray of shape (n,)
        Labels in {-1, +1} (float64).
    s : ndarray of shape (n,)
        Non-negative sample weights; both classes carry positive total weight.
    C, fit_intercept, tol, max_iter
        As in :class:`skcontact.linear_model.KernelLogisticRegression`.
    work : ndarray of shape (n, n)
        Scratch space for the Newton system (C-contiguous float64, overwritten).
    theta0 : ndarray of shape (n,), default=None
        Starting dual coefficients (a warm start); None starts from zero.
    b0 : float, default=None
        Starting intercept with ``theta0`` (ignored without an intercept); None is 0.

    Returns
    -------
    theta, b, n_iter, status
        ``status`` is ``"converged"``, ``"max_iter"``, ``"line_search"`` or ``"not_pd"``.

    Notes
    -----
    Setting the gradient of the objective to zero and factoring out K (which is legitimate for
    every K, singular or not, because it selects the representer solution
    ``theta = -C s (p - y01)``), a Newton step for the new iterate (a, b') reads::

        (I + C W K) a + C W 1 b' = W f - s (p - y01),     1^T a = 0 (with intercept),

    with W = diag(s p (1 - p)). Writing a = S u with S = W^(1/2) gives the symmetric system::

        [B    S1] [u   ]   [C t]
        [1^T S 0] [C b'] = [ 0 ],   B = I + C S K S,

    whose block B has all eigenvalues >= 1: one Cholesky factorisation per Newton step, no
    jitter on K, and no K W K product. The intercept comes from a Schur complement (a second
    right-hand side of the same factorisation). Steps are safeguarded by Armijo backtracking on
    the exact objective, which is cheap because all quantities along the step are O(n) updates.

    Close to the optimum the weights W hardly change, so the last factorisation is reused for
    simplified-Newton ("chord") steps, each costing two matrix-vector products instead of a
    factorisation. With the residual r = theta + C s (p - y01) and the frozen S, the step is
    d_theta = -r + S u with::

        [B    S1] [u      ]   [C S K r          ]
        [1^T S 0] [C d_b  ] = [C 1^T s (p - y01)]

    A chord step is kept only if it contracts the previous step by at least ``_CHORD_RATE`` and
    decreases the objective; otherwise a fresh Newton step is taken.

    The whole solve is one compiled function that releases the GIL (the factorisation is
    LAPACK's ``dpotrf``, the triangular solves and products are compiled loops), so
    independent fits run in parallel on threads.
    """
    warm = theta0 is not None
    if warm:
        theta0 = np.ascontiguousarray(theta0, dtype=np.float64)
        if theta0.shape != (K.shape[0],):
            raise ValueError(
                f"theta0 has shape {theta0.shape}; a warm start needs one coefficient per "
                f"training sample, shape ({K.shape[0]},)."
            )
        b0 = 0.0 if b0 is None else float(b0)
    else:
        theta0 = np.empty(0)
        b0 = 0.0
    theta, b, n_iter, status, _ = _newton_solve(
        K,
        y,
        s,
        float(C),
        bool(fit_intercept),
        float(tol),
        int(max_iter),
        work,
        theta0,
        b0,
        warm,
        _CHORD_START,
    )
    return theta, float(b), int(n_iter), _STATUS[status]


@njit(cache=True, nogil=True)
def _newton_block(G, rows, y, C, fit_intercept, tol, max_iter, chord_start):
    """A binary fit on the square block ``G[rows][:, rows]`` of a Gram matrix.

    What ``KernelLogisticRegression.fit`` does on that block with unit sample weights
    (symmetrise, refuse an asymmetric matrix, one Newton solve) in one compiled call: the
    inner cross-validation of the protocol runs ~10^5 such small fits. ``y`` holds the
    block's labels in {-1, +1}.

    Returns ``(theta, b, n_iter, status)``; ``status`` is a :data:`_STATUS` index, or -1
    where the block is not symmetric to rounding (the caller then lets ``fit`` raise).
    """
    n = rows.shape[0]
    K = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            K[i, j] = G[rows[i], rows[j]]
    K, asym, scale = _symmetrize(K)
    if asym > 1e-6 * max(scale, np.finfo(np.float64).tiny):
        return np.zeros(n), 0.0, 0, -1
    theta, b, n_iter, status, _ = _newton_solve(
        K,
        y,
        np.ones(n),
        C,
        fit_intercept,
        tol,
        max_iter,
        np.empty((n, n)),
        np.empty(0),
        0.0,
        False,
        chord_start,
    )
    return theta, b, n_iter, status
