"""Simulated grasps: a three-fingered hand approaching and closing on a convex primitive.

Everything here is plain geometry (no dynamics): a rigid, fixed object; a hand made of a flat
palm plate and three two-link fingers whose links are capsules; the hand first translates along
its approach direction until any part touches the object, then every finger closes in its own
fixed plane. The closing follows the Barrett hand's breakaway rule: both links turn together
(the distal one coupled to the proximal one) until a link touches; when the proximal link
touches it stops and the distal link keeps closing alone until it touches too; when the
distal link touches first the whole finger stops. The object is not pushed (as in GraspIt's
static "auto grasp").

Distances use exact signed distance functions of the primitives (boxes, cylinders, spheres;
ellipsoids exactly outside, a first-order approximation inside). Because the signed distance
of a convex set is convex, the distance from a segment or a rectangle to the object is found
exactly by golden-section search, the first contact of a translating part by a golden-section
minimum plus bisection, and the first contact of a rotating link by conservative advancement
(the largest rotation that cannot close the gap, from the link's largest lever arm) followed
by bisection.

The object primitives and their distance queries live in :mod:`._primitives`, the hand
models in :mod:`._hand_models`; both are re-exported here.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ._hand_models import (  # noqa: F401
    BARRETT_LIKE,
    LINK_NAMES,
    MAX_CONTACTS,
    PALM,
    REFLEX_LIKE,
    HandModel,
    hand_arrays,
)
from ._primitives import (  # noqa: F401
    _GOLDEN,
    BOX,
    CYLINDER,
    ELLIPSOID,
    OBJECT_TYPES,
    SPHERE,
    _plate_line,
    _plate_point,
    _seg_sdf,
    _surface_normal,
    closest_point,
    max_radius,
    plate_distance,
    sdf,
    segment_distance,
)

_GAP_TOL = 1e-6  # a link is in contact when its gap is below 1 micrometre


# ---------------------------------------------------------------------- hand kinematics
@nb.njit(cache=True)
def _finger_frame(R, o, base, closing, sign, spread, palm_pad, radius, i):
    """World base point and closing direction of finger i."""
    ang = sign[i] * spread
    ca = np.cos(ang)
    sa = np.sin(ang)
    dx = ca * closing[i, 0] - sa * closing[i, 1]
    dy = sa * closing[i, 0] + ca * closing[i, 1]
    bz = palm_pad - radius
    bw = np.empty(3)
    dw = np.empty(3)
    for k in range(3):
        bw[k] = o[k] + R[k, 0] * base[i, 0] + R[k, 1] * base[i, 1] + R[k, 2] * bz
        dw[k] = R[k, 0] * dx + R[k, 1] * dy
    return bw, dw


@nb.njit(cache=True)
def _links(bw, dw, zw, L1, L2, theta, phi):
    """Joint, knuckle and tip of a finger with proximal angle theta, distal angle phi."""
    s1 = np.sin(theta)
    c1 = np.cos(theta)
    s2 = np.sin(theta + phi)
    c2 = np.cos(theta + phi)
    k = np.empty(3)
    t = np.empty(3)
    for j in range(3):
        k[j] = bw[j] + L1 * (s1 * dw[j] + c1 * zw[j])
        t[j] = k[j] + L2 * (s2 * dw[j] + c2 * zw[j])
    return k, t


@nb.njit(cache=True)
def _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, theta, phi):
    k, t = _links(bw, dw, zw, L1, L2, theta, phi)
    gp = segment_distance(kind, a, b, c, bw, k)[0] - rho
    gd = segment_distance(kind, a, b, c, k, t)[0] - rho
    return gp, gd


@nb.njit(cache=True)
def _close_finger(kind, a, b, c, bw, dw, zw, hp):
    """Close one finger with breakaway; returns theta, phi, proximal/distal contact flags."""
    L1 = hp[3]
    L2 = hp[4]
    rho = hp[5]
    theta = hp[6]
    theta_max = hp[7]
    phi0 = hp[8]
    kappa = hp[9]
    phi_max = hp[10]
    min_step = 2e-4
    phi = phi0
    gp, gd = _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, theta, phi)
    # phase 1: both links move
    lever_d = L1 + (1.0 + kappa) * L2
    for _ in range(20000):
        if gp <= _GAP_TOL or gd <= _GAP_TOL or theta >= theta_max:
            break
        step = min(gp / L1, gd / lever_d)
        step = max(step, min_step)
        step = min(step, theta_max - theta)
        nt = theta + step
        np_ = phi0 + kappa * (nt - hp[6])
        ngp, ngd = _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, nt, np_)
        if ngp < -_GAP_TOL or ngd < -_GAP_TOL:
            lo = theta
            hi = nt
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                mgp, mgd = _finger_gaps(
                    kind, a, b, c, bw, dw, zw, L1, L2, rho, mid, phi0 + kappa * (mid - hp[6])
                )
                if min(mgp, mgd) <= 0.0:
                    hi = mid
                else:
                    lo = mid
                if hi - lo < 1e-10:
                    break
            theta = hi
            phi = phi0 + kappa * (hi - hp[6])
            gp, gd = _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, theta, phi)
            break
        theta = nt
        phi = np_
        gp = ngp
        gd = ngd
    prox = gp <= _GAP_TOL
    dist = gd <= _GAP_TOL
    if prox and not dist:
        # phase 2 (breakaway): the distal link closes alone
        for _ in range(20000):
            if gd <= _GAP_TOL or phi >= phi_max:
                break
            step = max(gd / L2, min_step)
            step = min(step, phi_max - phi)
            nphi = phi + step
            ngd = _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, theta, nphi)[1]
            if ngd < -_GAP_TOL:
                lo = phi
                hi = nphi
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, theta, mid)[1] <= 0.0:
                        hi = mid
                    else:
                        lo = mid
                    if hi - lo < 1e-10:
                        break
                phi = hi
                gd = _finger_gaps(kind, a, b, c, bw, dw, zw, L1, L2, rho, theta, phi)[1]
                break
            phi = nphi
            gd = ngd
        dist = gd <= _GAP_TOL
    return theta, phi, prox, dist


@nb.njit(cache=True)
def _part_gap(kind, a, b, c, part, P, Q, o, ex, ey, hp, t, aw):
    """Gap of hand part `part` (0 palm, 1..6 links) after translating by t along aw."""
    if part == 0:
        oo = np.empty(3)
        for k in range(3):
            oo[k] = o[k] + t * aw[k]
        return plate_distance(kind, a, b, c, oo, ex, ey, -hp[0], hp[0], -hp[1], hp[1])[0] - hp[2]
    p = np.empty(3)
    q = np.empty(3)
    for k in range(3):
        p[k] = P[part - 1, k] + t * aw[k]
        q[k] = Q[part - 1, k] + t * aw[k]
    return segment_distance(kind, a, b, c, p, q)[0] - hp[5]


@nb.njit(cache=True)
def _approach(kind, a, b, c, R, o0, T, base, closing, sign, spread, hp):
    """Travel along the palm normal until the first part of the open hand touches.

    Returns the travel distance (T when nothing is touched) and the part touched first
    (0 palm, 1..6 finger links, -1 none).
    """
    ex = R[:, 0].copy()
    ey = R[:, 1].copy()
    aw = R[:, 2].copy()
    P = np.empty((6, 3))
    Q = np.empty((6, 3))
    for i in range(3):
        bw, dw = _finger_frame(R, o0, base, closing, sign, spread, hp[2], hp[5], i)
        k, t = _links(bw, dw, aw, hp[3], hp[4], hp[6], hp[8])
        for j in range(3):
            P[2 * i, j] = bw[j]
            Q[2 * i, j] = k[j]
            P[2 * i + 1, j] = k[j]
            Q[2 * i + 1, j] = t[j]
    best = T
    first = -1
    for part in range(7):
        # the gap is a convex function of the travel: golden-section minimum, then bisection
        lo = 0.0
        hi = T
        x1 = hi - _GOLDEN * (hi - lo)
        x2 = lo + _GOLDEN * (hi - lo)
        f1 = _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, x1, aw)
        f2 = _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, x2, aw)
        for _ in range(40):
            if f1 <= 0.0 or f2 <= 0.0:
                break
            if f1 <= f2:
                hi = x2
                x2 = x1
                f2 = f1
                x1 = hi - _GOLDEN * (hi - lo)
                f1 = _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, x1, aw)
            else:
                lo = x1
                x1 = x2
                f1 = f2
                x2 = lo + _GOLDEN * (hi - lo)
                f2 = _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, x2, aw)
        if f1 <= 0.0:
            tin = x1
        elif f2 <= 0.0:
            tin = x2
        else:
            tm = 0.5 * (lo + hi)
            if _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, tm, aw) > 0.0:
                tend = _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, T, aw)
                if tend > 0.0:
                    continue
                tm = T
            tin = tm
        lo = 0.0
        hi = tin
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if _part_gap(kind, a, b, c, part, P, Q, o0, ex, ey, hp, mid, aw) <= 0.0:
                hi = mid
            else:
                lo = mid
            if hi - lo < 1e-10:
                break
        if lo < best:
            best = lo
            first = part
    return best, first


@nb.njit(cache=True)
def _add_contact(out_p, out_n, out_l, count, kind, a, b, c, x, y, z, link):
    if count >= out_p.shape[0]:
        return count
    px, py, pz, nx, ny, nz = closest_point(kind, a, b, c, x, y, z)
    out_p[count, 0] = px
    out_p[count, 1] = py
    out_p[count, 2] = pz
    out_n[count, 0] = nx
    out_n[count, 1] = ny
    out_n[count, 2] = nz
    out_l[count] = link
    return count + 1


@nb.njit(cache=True)
def _link_contacts(
    kind, a, b, c, p, q, rho, patch_tol, patch_min, link, out_p, out_n, out_l, count
):
    """Contacts of a touching link: one point, or the two ends of a line contact."""
    _d, s = segment_distance(kind, a, b, c, p, q)
    level = rho + patch_tol
    length = np.sqrt((q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2 + (q[2] - p[2]) ** 2)
    # sublevel set {s: sdf <= level} is an interval (convexity): bisect its ends
    lo = 0.0
    hi = s
    if _seg_sdf(kind, a, b, c, p, q, 0.0) <= level:
        s_lo = 0.0
    else:
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if _seg_sdf(kind, a, b, c, p, q, mid) <= level:
                hi = mid
            else:
                lo = mid
        s_lo = hi
    lo = s
    hi = 1.0
    if _seg_sdf(kind, a, b, c, p, q, 1.0) <= level:
        s_hi = 1.0
    else:
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if _seg_sdf(kind, a, b, c, p, q, mid) <= level:
                lo = mid
            else:
                hi = mid
        s_hi = lo
    if (s_hi - s_lo) * length >= patch_min:
        for sv in (s_lo, s_hi):
            count = _add_contact(
                out_p,
                out_n,
                out_l,
                count,
                kind,
                a,
                b,
                c,
                p[0] + sv * (q[0] - p[0]),
                p[1] + sv * (q[1] - p[1]),
                p[2] + sv * (q[2] - p[2]),
                link,
            )
    else:
        count = _add_contact(
            out_p,
            out_n,
            out_l,
            count,
            kind,
            a,
            b,
            c,
            p[0] + s * (q[0] - p[0]),
            p[1] + s * (q[1] - p[1]),
            p[2] + s * (q[2] - p[2]),
            link,
        )
    return count


@nb.njit(cache=True)
def _palm_contacts(kind, a, b, c, o, ex, ey, hp, patch_tol, patch_min, out_p, out_n, out_l, count):
    """Contacts of a touching palm: the argmin, or the extreme points of the contact patch."""
    ulo = -hp[0]
    uhi = hp[0]
    vlo = -hp[1]
    vhi = hp[1]
    _d, u0, v0 = plate_distance(kind, a, b, c, o, ex, ey, ulo, uhi, vlo, vhi)
    level = hp[2] + patch_tol
    # extremes of the convex patch along u (bisection on g(u) = min_v f(u, v))
    ext = np.empty((4, 2))
    for side in range(2):
        end = ulo if side == 0 else uhi
        g_end, v_end = _plate_line(kind, a, b, c, o, ex, ey, end, vlo, vhi)
        if g_end <= level:
            ext[side, 0] = end
            ext[side, 1] = v_end
        else:
            inside = u0
            outside = end
            for _ in range(40):
                mid = 0.5 * (inside + outside)
                if _plate_line(kind, a, b, c, o, ex, ey, mid, vlo, vhi)[0] <= level:
                    inside = mid
                else:
                    outside = mid
            ext[side, 0] = inside
            ext[side, 1] = _plate_line(kind, a, b, c, o, ex, ey, inside, vlo, vhi)[1]
    # extremes along v: swap roles of the plate axes
    for side in range(2):
        end = vlo if side == 0 else vhi
        g_end, u_end = _plate_line(kind, a, b, c, o, ey, ex, end, ulo, uhi)
        if g_end <= level:
            ext[2 + side, 0] = u_end
            ext[2 + side, 1] = end
        else:
            inside = v0
            outside = end
            for _ in range(40):
                mid = 0.5 * (inside + outside)
                if _plate_line(kind, a, b, c, o, ey, ex, mid, ulo, uhi)[0] <= level:
                    inside = mid
                else:
                    outside = mid
            ext[2 + side, 0] = _plate_line(kind, a, b, c, o, ey, ex, inside, ulo, uhi)[1]
            ext[2 + side, 1] = inside
    diam = 0.0
    for i in range(4):
        for j in range(i + 1, 4):
            diam = max(diam, np.hypot(ext[i, 0] - ext[j, 0], ext[i, 1] - ext[j, 1]))
    if diam < patch_min:
        x, y, z = _plate_point(o, ex, ey, u0, v0)
        return _add_contact(out_p, out_n, out_l, count, kind, a, b, c, x, y, z, PALM)
    first = count
    for i in range(4):
        dup = False
        for j in range(i):
            if np.hypot(ext[i, 0] - ext[j, 0], ext[i, 1] - ext[j, 1]) < 0.5 * patch_min:
                dup = True
        if not dup:
            x, y, z = _plate_point(o, ex, ey, ext[i, 0], ext[i, 1])
            count = _add_contact(out_p, out_n, out_l, count, kind, a, b, c, x, y, z, PALM)
    if count == first:
        x, y, z = _plate_point(o, ex, ey, u0, v0)
        count = _add_contact(out_p, out_n, out_l, count, kind, a, b, c, x, y, z, PALM)
    return count


@nb.njit(cache=True)
def simulate_grasps(
    kinds,
    params,
    rotations,
    targets,
    standoffs,
    spreads,
    base,
    closing,
    sign,
    hp,
    patch_tol,
    patch_min,
):
    """Approach and close the hand for every grasp; collect the contacts (object frame).

    Returns
    -------
    origins : (n, 3) palm origins; angles : (n, 3, 2) final (theta, phi) of each finger;
    touching : (n, 7) bool, which part touches; points, normals : (n, MAX_CONTACTS, 3);
    links : (n, MAX_CONTACTS) link id of each contact; counts : (n,) contacts per grasp;
    applied : (n,) back-off distance actually applied (0 when a finger touched first).
    """
    n = kinds.shape[0]
    origins = np.empty((n, 3))
    angles = np.empty((n, 3, 2))
    touching = np.zeros((n, 7), dtype=np.bool_)
    points = np.zeros((n, MAX_CONTACTS, 3))
    normals = np.zeros((n, MAX_CONTACTS, 3))
    links = np.full((n, MAX_CONTACTS), -1, dtype=np.int64)
    counts = np.zeros(n, dtype=np.int64)
    applied = np.zeros(n)
    reach = hp[3] + hp[4] + hp[5] + 0.02
    for g in range(n):
        kind = kinds[g]
        a = params[g, 0]
        b = params[g, 1]
        c = params[g, 2]
        R = rotations[g]
        aw = R[:, 2].copy()
        rmax = np.sqrt(a * a + b * b + c * c)
        T = rmax + reach
        o0 = np.empty(3)
        for k in range(3):
            o0[k] = targets[g, k] - T * aw[k]
        travel, first = _approach(kind, a, b, c, R, o0, T, base, closing, sign, spreads[g], hp)
        if first == PALM or first == -1:
            # back off from a palm contact; a hand whose fingertips touch first closes there
            applied[g] = min(standoffs[g], travel)
            travel -= applied[g]
        o = np.empty(3)
        for k in range(3):
            o[k] = o0[k] + travel * aw[k]
        origins[g] = o
        ex = R[:, 0].copy()
        ey = R[:, 1].copy()
        count = 0
        palm_gap = plate_distance(kind, a, b, c, o, ex, ey, -hp[0], hp[0], -hp[1], hp[1])[0] - hp[2]
        if palm_gap <= 1e-5:
            touching[g, 0] = True
            count = _palm_contacts(
                kind,
                a,
                b,
                c,
                o,
                ex,
                ey,
                hp,
                patch_tol,
                patch_min,
                points[g],
                normals[g],
                links[g],
                count,
            )
        for i in range(3):
            bw, dw = _finger_frame(R, o, base, closing, sign, spreads[g], hp[2], hp[5], i)
            theta, phi, prox, dist = _close_finger(kind, a, b, c, bw, dw, aw, hp)
            angles[g, i, 0] = theta
            angles[g, i, 1] = phi
            k, t = _links(bw, dw, aw, hp[3], hp[4], theta, phi)
            if prox:
                touching[g, 1 + 2 * i] = True
                count = _link_contacts(
                    kind,
                    a,
                    b,
                    c,
                    bw,
                    k,
                    hp[5],
                    patch_tol,
                    patch_min,
                    1 + 2 * i,
                    points[g],
                    normals[g],
                    links[g],
                    count,
                )
            if dist:
                touching[g, 2 + 2 * i] = True
                count = _link_contacts(
                    kind,
                    a,
                    b,
                    c,
                    k,
                    t,
                    hp[5],
                    patch_tol,
                    patch_min,
                    2 + 2 * i,
                    points[g],
                    normals[g],
                    links[g],
                    count,
                )
        counts[g] = count
    return origins, angles, touching, points, normals, links, counts, applied


def finger_links(hand, rotation, origin, spread, angles):
    """World joint, knuckle and tip positions of the three fingers of one grasp.

    Parameters
    ----------
    hand : HandModel
        The hand.
    rotation : ndarray of shape (3, 3)
        Palm orientation (columns: palm axes in the object frame).
    origin : ndarray of shape (3,)
        Palm origin in the object frame.
    spread : float
        Spread angle.
    angles : ndarray of shape (3, 2)
        Proximal and distal joint angles of each finger.

    Returns
    -------
    joints, knuckles, tips : ndarray of shape (3, 3)
        One row per finger.
    closing : ndarray of shape (3, 3)
        World closing direction of each finger.
    """
    base, closing, sign, hp = hand_arrays(hand)
    R = np.ascontiguousarray(rotation, dtype=np.float64)
    o = np.ascontiguousarray(origin, dtype=np.float64)
    joints = np.empty((3, 3))
    knuckles = np.empty((3, 3))
    tips = np.empty((3, 3))
    dirs = np.empty((3, 3))
    for i in range(3):
        bw, dw = _finger_frame(R, o, base, closing, sign, float(spread), hp[2], hp[5], i)
        k, t = _links(bw, dw, R[:, 2].copy(), hp[3], hp[4], angles[i, 0], angles[i, 1])
        joints[i], knuckles[i], tips[i], dirs[i] = bw, k, t, dw
    return joints, knuckles, tips, dirs


@nb.njit(cache=True)
def _taxel_kernel(
    kinds,
    params,
    rotations,
    origins,
    spreads,
    angles,
    base,
    closing,
    sign,
    hp,
    prox_s,
    dist_s,
    segments,
):
    """Taxel sensing points, their normals (object-outward convention) and gaps (object frame)."""
    n = kinds.shape[0]
    n_prox = prox_s.shape[0]
    n_dist = dist_s.shape[0]
    per_finger = n_prox + n_dist
    n_seg = segments.shape[0]
    n_tax = 3 * per_finger + n_seg
    pos = np.empty((n, n_tax, 3))
    nrm = np.empty((n, n_tax, 3))
    gap = np.empty((n, n_tax))
    rho = hp[5]
    for g in range(n):
        kind = kinds[g]
        a = params[g, 0]
        b = params[g, 1]
        c = params[g, 2]
        R = rotations[g]
        o = origins[g]
        aw = R[:, 2].copy()
        ex = R[:, 0].copy()
        ey = R[:, 1].copy()
        for i in range(3):
            bw, dw = _finger_frame(R, o, base, closing, sign, spreads[g], hp[2], hp[5], i)
            theta = angles[g, i, 0]
            phi = angles[g, i, 1]
            k, _t = _links(bw, dw, aw, hp[3], hp[4], theta, phi)
            for j in range(per_finger):
                if j < n_prox:
                    ang = theta
                    start = bw
                    s = prox_s[j]
                else:
                    ang = theta + phi
                    start = k
                    s = dist_s[j - n_prox]
                su = np.sin(ang)
                cu = np.cos(ang)
                idx = i * per_finger + j
                for m in range(3):
                    u = su * dw[m] + cu * aw[m]
                    nu = cu * dw[m] - su * aw[m]  # inner side of the link
                    pos[g, idx, m] = start[m] + s * u + rho * nu
                    nrm[g, idx, m] = -nu
                gap[g, idx] = sdf(kind, a, b, c, pos[g, idx, 0], pos[g, idx, 1], pos[g, idx, 2])
        for sgi in range(n_seg):
            idx = 3 * per_finger + sgi
            cu = 0.5 * (segments[sgi, 0] + segments[sgi, 1])
            cv = 0.5 * (segments[sgi, 2] + segments[sgi, 3])
            for m in range(3):
                pos[g, idx, m] = o[m] + cu * ex[m] + cv * ey[m] + hp[2] * aw[m]
                nrm[g, idx, m] = -aw[m]
            gap[g, idx] = (
                plate_distance(
                    kind,
                    a,
                    b,
                    c,
                    o,
                    ex,
                    ey,
                    segments[sgi, 0],
                    segments[sgi, 1],
                    segments[sgi, 2],
                    segments[sgi, 3],
                )[0]
                - hp[2]
            )
    return pos, nrm, gap
