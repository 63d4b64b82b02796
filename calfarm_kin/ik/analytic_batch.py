"""The closed form for N targets at once: the quartic in tan(q3/2) solved by Ferrari over rows.

Same algebra as `ik.analytic` (see `_analytic_arm`), vectorised with numpy: the resolvent cubic by
Cardano (or its trigonometric form), the two quadratics, a Newton polish of each root, then q1, q2
and the residual for every candidate. A row is settled when a candidate within the limits puts the
pinch point on its target to `_EXACT_M`; the nearest such candidate to the start is kept. Rows the
vectorised pass cannot settle (a double root, a degenerate quartic, or no exact candidate) go to
the scalar closed form one by one, and what that cannot reach to the DLS (reach mode, with its
final polish), so the answer for every row is what `solve_dls` would accept.
"""

from __future__ import annotations

import math

import numpy as np

from calfarm_kin.errors import CalfarmError
from calfarm_kin.ik.checks import _EXACT_M, _LIMIT_EPS, _arm_idx, _chain_for, _check_q
from calfarm_kin.ik.results import DEFAULT_TOL_M, BatchIKResult
from calfarm_kin.kinematics.scalar import _ScalarChain
from calfarm_kin.model.robot import Robot, check_side

__all__ = ["solve_analytic_batch"]

_CHUNK = 8192  # rows per vectorised block (its temporaries stay in the CPU cache)
_SCALAR_ROWS = 64  # below this many unsettled rows the DLS runs row by row (no batch tables)


def _largest_cubic_root(b, c, d):
    """Largest real root of m³ + b m² + c m + d per row (Cardano or trigonometric, one Newton)."""
    b3 = b / 3.0
    p = c - b * b3
    h = 0.5 * ((2.0 * b3 * b3 - c) * b3 + d)
    p3 = p / 3.0
    disc = h * h + p3 * p3 * p3
    sq = np.sqrt(np.maximum(disc, 0.0))
    z1 = np.cbrt(-h + sq) + np.cbrt(-h - sq)
    rad = np.sqrt(np.maximum(-p3, 0.0))
    rad3 = rad * rad * rad
    with np.errstate(divide="ignore", invalid="ignore"):
        arg = np.clip(np.where(rad3 > 0, -h / rad3, 0.0), -1.0, 1.0)
    z2 = 2.0 * rad * np.cos(np.arccos(arg) / 3.0)
    m = np.where(disc > 0, z1, z2) - b3
    df = (3.0 * m + 2.0 * b) * m + c
    f = ((m + b) * m + c) * m + d
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.where(df != 0.0, f / df, 0.0)
    return m - step


def _quartic_roots(c4, c3, c2, c1, c0, t_lo, t_hi):
    """Real roots in [t_lo, t_hi] of the quartics, as (root, row, slot) of the K roots found,
    and an (N,) mask of the rows the vectorised Ferrari cannot handle (leading coefficient ~0,
    biquadratic)."""
    scale = np.abs(c4) + np.abs(c3) + np.abs(c2) + np.abs(c1) + np.abs(c0)
    odd = ~(np.abs(c4) >= 1e-13 * scale)
    inv = 1.0 / np.where(odd, 1.0, c4)
    b, c, d, e = c3 * inv, c2 * inv, c1 * inv, c0 * inv
    bb = b * b
    p = c - 0.375 * bb
    qq = d - 0.5 * b * c + 0.125 * bb * b
    r = e - 0.25 * b * d + 0.0625 * bb * c - 0.01171875 * bb * bb
    big = np.maximum(1.0, np.maximum(np.abs(p), np.abs(r)))
    odd |= np.abs(qq) < 1e-14 * big * np.sqrt(big)
    m = _largest_cubic_root(p, 0.25 * p * p - r, -0.125 * qq * qq)
    real = (m > 0) & ~odd
    s = np.sqrt(np.where(real, 2.0 * m, 1.0))
    h = qq / (2.0 * s)
    base = 0.5 * p + m
    shift = 0.25 * b
    roots, rows, slots = [], [], []
    k = 0
    for lin, const in ((-s, base + h), (s, base - h)):
        disc = lin * lin - 4.0 * const
        ok = real & (disc >= -1e-10 * np.maximum(1.0, np.maximum(lin * lin, np.abs(const))))
        sel = np.flatnonzero(ok)
        sq = np.sqrt(np.maximum(disc[sel], 0.0))
        for sign in (1.0, -1.0):
            t = (-lin[sel] + sign * sq) * 0.5 - shift[sel]
            keep = (t >= t_lo) & (t <= t_hi)
            roots.append(t[keep])
            rows.append(sel[keep])
            slots.append(np.full(int(keep.sum()), k, dtype=np.int8))
            k += 1
    t, row, slot = np.concatenate(roots), np.concatenate(rows), np.concatenate(slots)
    a4, a3, a2, a1, a0 = c4[row], c3[row], c2[row], c1[row], c0[row]
    f = (((a4 * t + a3) * t + a2) * t + a1) * t + a0
    for _ in range(2):  # Newton, kept only where it helps (double roots)
        df = ((4.0 * a4 * t + 3.0 * a3) * t + 2.0 * a2) * t + a1
        tn = t - np.divide(f, df, out=np.zeros_like(f), where=df != 0.0)
        fn = (((a4 * tn + a3) * tn + a2) * tn + a1) * tn + a0
        better = np.abs(fn) < np.abs(f)
        t = np.where(better, tn, t)
        f = np.where(better, fn, f)
    return t, row, slot, odd


def _fk_rows(sc: _ScalarChain, q1, q2, q3):
    """Pinch points (3, K) of the rows (q1, q2, q3)."""
    K = sc.memo.get("KT")
    if K is None:
        sc.fk_jac_rows(np.zeros(1), np.zeros(1), np.zeros(1))  # builds and stores KT
        K = sc.memo["KT"]
    c2, s2, c3, s3 = np.cos(q2), np.sin(q2), np.cos(q3), np.sin(q3)
    p = K @ np.array([c2 * c3, c2 * s3, c2, s2 * c3, s2 * s3, s2, c3, s3, np.ones_like(c2)])
    return p + sc.o[:, None] + sc.S[:, None] * q1


def _consts(sc: _ScalarChain) -> dict:
    """Matrices of the vectorised pass, derived once per chain."""
    hit = sc.memo.get("analytic-batch")
    if hit is None:
        A, S = np.array(sc.A_t), np.array(sc.S_t)
        V = np.array([sc.ac_t, sc.bc_t, sc.g0_t]).T  # v = V @ (cos, sin, 1)
        hit = {
            "AS": np.array([A, S]).T,
            "o": np.array(sc.o_t),
            "S": S[:, None],
            "V": V,
            "AxV": np.cross(A, V.T).T,
            "Pv": np.array([sc.Pa, sc.Pb, sc.Pg]),
        }
        sc.memo["analytic-batch"] = hit
    return hit


def _candidates(sc: _ScalarChain, G: np.ndarray):
    """Closed-form candidates within the limits: arm q (3, K), squared residuals (K,), their rows
    (K,) and slots (K,) (which of the quartic's 4 roots), and the (N,) rows left out."""
    c = _consts(sc)
    D = G - c["o"]
    Ad, dS = (D @ c["AS"]).T
    dd = np.einsum("ij,ij->i", D, D)
    k1, k2, Fcc, Fss, Fcs = sc.quartic_consts
    k0 = (Ad - sc.Pg) * (1.0 / sc.m)
    u = k0 - dS
    F0 = k0 * (k0 - 2.0 * dS) + dd - (sc.a_sq + sc.g_sq)
    Fc = (2.0 * k1) * u - 2.0 * sc.ag
    Fs = (2.0 * k2) * u - 2.0 * sc.bg
    t, row, slot, odd = _quartic_roots(
        F0 - Fc + Fcc,
        2.0 * (Fs - Fcs),
        2.0 * (F0 - Fcc) + 4.0 * Fss,
        2.0 * (Fs + Fcs),
        F0 + Fc + Fcc,
        *sc.t_range,
    )
    w = 1.0 / (1.0 + t * t)
    csp = np.array([(1.0 - t * t) * w, 2.0 * t * w, np.ones_like(t)])
    q1 = k0[row] + k1 * csp[0] + k2 * csp[1]
    v = c["V"] @ csp
    W = D[row].T - c["S"] * q1
    a_vxw = np.einsum("ij,ij->j", W, c["AxV"] @ csp)  # A . (v x w) = w . (A x v)
    av = c["Pv"] @ csp
    aw = Ad[row] - q1 * sc.m
    arm = np.stack(
        [
            q1,
            np.arctan2(a_vxw, np.einsum("ij,ij->j", v, W) - av * aw),
            sc.yaw_mid + 2.0 * np.arctan(t),
        ]
    )
    lo, hi = np.array(sc.lower)[:, None], np.array(sc.upper)[:, None]
    eps = 1e-6  # as the scalar form: a double root's rounding
    inside = np.all((arm >= lo - eps) & (arm <= hi + eps), axis=0)
    arm = np.clip(arm[:, inside], lo, hi)
    row, slot = row[inside], slot[inside]
    e = _fk_rows(sc, arm[0], arm[1], arm[2]) - G[row].T
    return arm, np.einsum("ij,ij->j", e, e), row, slot, odd


def _pick(arm, r2, row, slot, start, n):
    """Per row: the exact candidate nearest the start; (arm (N,3), r2 (N,), settled (N,))."""
    d = ((arm - start[:, None]) ** 2).sum(axis=0)
    d[r2 > _EXACT_M * _EXACT_M] = np.inf
    best_d = np.full(n, np.inf)
    pick = np.zeros(n, dtype=np.intp)
    for k in range(4):  # each slot holds a row at most once
        ks = np.flatnonzero(slot == k)
        rk = row[ks]
        better = d[ks] < best_d[rk]
        best_d[rk[better]] = d[ks[better]]
        pick[rk[better]] = ks[better]
    settled = np.isfinite(best_d)
    best = np.full((n, 3), np.nan)
    best[settled] = arm[:, pick[settled]].T
    best_r2 = np.full(n, np.inf)
    best_r2[settled] = r2[pick[settled]]
    return best, best_r2, settled


def solve_analytic_batch(
    robot: Robot, targets, side: str, q=None, *, tol_m: float = DEFAULT_TOL_M, fallback: bool = True
) -> BatchIKResult:
    """The closed form for N targets (N, 3) at once; for each the exact solution within the limits
    nearest q's arm values. Rows it cannot settle get the scalar closed form, then (with
    `fallback`) `solve_dls`'s reach mode; `BatchIKResult.method` says who answered each row."""
    from calfarm_kin.ik.analytic import _analytic_arm
    from calfarm_kin.ik.dls import solve_dls

    check_side(side)
    if not (isinstance(tol_m, (int, float)) and math.isfinite(tol_m) and tol_m > 0):
        raise CalfarmError(f"tol_m must be a positive finite number, got {tol_m!r}")
    t = np.asarray(targets, dtype=float)
    if t.ndim != 2 or t.shape[1] != 3 or not np.all(np.isfinite(t)):
        raise CalfarmError(
            f"targets must be an (N, 3) array of finite numbers in metres, got "
            f"shape {t.shape}"
            + ("" if t.ndim != 2 or t.shape[1] != 3 else " with non-finite entries")
        )
    q = _check_q(robot, q)
    sc = _chain_for(robot, side, q)
    idx = _arm_idx(robot, side)
    n = len(t)
    start = np.clip(np.asarray(q[idx], dtype=float), sc.lower, sc.upper)
    method = np.full(n, "analytic", dtype=object)
    how = np.full(n, "", dtype=object)
    iters = np.zeros(n, dtype=int)
    if abs(sc.m) > 1e-9 and n:
        best, best_r2 = np.empty((n, 3)), np.empty(n)
        settled = np.empty(n, dtype=bool)
        for c0 in range(0, n, _CHUNK):  # cache-sized blocks: no page faults per temporary
            sl = slice(c0, min(n, c0 + _CHUNK))
            arm, r2, row, slot, odd = _candidates(sc, t[sl])
            best[sl], best_r2[sl], settled[sl] = _pick(
                arm, r2, row, slot, start, sl.stop - sl.start
            )
            settled[sl] &= ~odd
    else:  # pitch axis normal to the slider: scalar form only
        best, best_r2, settled = np.tile(start, (n, 1)), np.full(n, np.inf), np.zeros(n, bool)
    best_r = np.sqrt(best_r2)
    for i in np.flatnonzero(~settled).tolist():
        g = (float(t[i, 0]), float(t[i, 1]), float(t[i, 2]))
        sols = [s for s, _ in _analytic_arm(sc, g) if s[0] <= sc.upper[0] + _LIMIT_EPS]
        if sols:
            k = int(np.argmin([sum((s[j] - start[j]) ** 2 for j in range(3)) for s in sols]))
            best[i] = sols[k]
            best_r[i] = math.sqrt(sum(v * v for v in np.subtract(sc.fk(*sols[k]), g)))
            settled[i] = True
    rest = np.flatnonzero(~settled)
    if fallback and len(rest):
        method[rest] = "dls"
        qs = q.copy()
        if len(rest) <= _SCALAR_ROWS:
            for i in rest.tolist():
                res = solve_dls(robot, t[i], side, qs, tol_m=tol_m)
                best[i], best_r[i], iters[i], how[i] = (
                    res.arm_q,
                    res.residual_m,
                    res.iterations,
                    res.polish,
                )
        else:
            from calfarm_kin.ik.batch import solve_dls_batch

            res = solve_dls_batch(robot, t[rest], side, qs, tol_m=tol_m)
            best[rest], best_r[rest], iters[rest], how[rest] = (
                res.arm_q,
                res.residual_m,
                res.iterations,
                res.polish,
            )
    elif len(rest):
        method[rest] = "none"
        best[rest] = start
        p = sc.fk_jac_rows(*best[rest].T)[0]
        best_r[rest] = np.linalg.norm(p.T - t[rest], axis=1)
    qs = np.empty((n, len(q)))
    qs[:] = q
    qs[:, idx] = best
    return BatchIKResult(
        q=qs,
        arm_q=best,
        success=best_r <= tol_m,
        residual_m=best_r,
        iterations=iters,
        side=side,
        polish=how,
        tol_m=tol_m,
        method=method,
    )
