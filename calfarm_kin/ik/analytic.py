"""Closed-form IK of the slider-pitch-yaw arm: a quartic in tan(q3/2), then q1 and q2 directly."""

from __future__ import annotations

import math

import numpy as np

from calfarm_kin.ik.checks import _EXACT_M, _clip3, _dist, _prepare, _result
from calfarm_kin.ik.results import DEFAULT_TOL_M, IKResult
from calfarm_kin.ik.steps import _dls_step
from calfarm_kin.kinematics.scalar import _ScalarChain
from calfarm_kin.model.robot import Robot

__all__ = ["solve_analytic"]


def _largest_cubic_root(b: float, c: float, d: float) -> float:
    """Largest real root of m³ + b m² + c m + d (Cardano / trigonometric, one Newton polish)."""
    b3 = b / 3.0
    p = c - b * b3
    qq = (2.0 * b3 * b3 - c) * b3 + d
    h = 0.5 * qq
    p3 = p / 3.0
    disc = h * h + p3 * p3 * p3
    if disc > 0:
        sq = math.sqrt(disc)
        u, v = -h + sq, -h - sq
        z = math.copysign(abs(u) ** (1.0 / 3.0), u) + math.copysign(abs(v) ** (1.0 / 3.0), v)
    elif p == 0:
        z = 0.0
    else:
        rad = math.sqrt(-p3)
        arg = -h / (rad * rad * rad)
        z = 2.0 * rad * math.cos(math.acos(1.0 if arg > 1.0 else -1.0 if arg < -1.0 else arg) / 3.0)
    m = z - b3
    df = (3.0 * m + 2.0 * b) * m + c
    if df != 0.0:
        m -= (((m + b) * m + c) * m + d) / df
    return m


def _real_quartic_roots(c4, c3, c2, c1, c0, t_lo=-math.inf, t_hi=math.inf) -> list[float]:
    """Real roots of c4 t⁴ + ... + c0 in [t_lo, t_hi] (Ferrari), each Newton-polished;
    near-double roots kept."""
    scale = abs(c4) + abs(c3) + abs(c2) + abs(c1) + abs(c0)
    if scale == 0:
        return []
    if abs(c4) < 1e-13 * scale:  # a root at infinity: the remaining cubic
        r = np.roots([c3, c2, c1, c0])
        return [float(v.real) for v in r if abs(v.imag) < 1e-7 and t_lo <= v.real <= t_hi]
    inv = 1.0 / c4
    b, c, d, e = c3 * inv, c2 * inv, c1 * inv, c0 * inv
    bb = b * b
    p = c - 0.375 * bb
    qq = d - 0.5 * b * c + 0.125 * bb * b
    r = e - 0.25 * b * d + 0.0625 * bb * c - 0.01171875 * bb * bb
    if abs(qq) < 1e-14 * max(1.0, abs(p), abs(r)) ** 1.5:
        pairs = []  # (linear, constant) of monic quadratics in y
        disc = p * p - 4.0 * r
        if disc >= -1e-10 * max(1.0, p * p, abs(r)):
            sq = math.sqrt(max(disc, 0.0))
            for z in ((-p + sq) * 0.5, (-p - sq) * 0.5):
                if z >= -1e-12:
                    pairs.append((0.0, -max(z, 0.0)))
    else:
        m = _largest_cubic_root(p, 0.25 * p * p - r, -0.125 * qq * qq)
        if m <= 0:
            return []
        s = math.sqrt(2.0 * m)
        h = qq / (2.0 * s)
        base = 0.5 * p + m
        pairs = ((-s, base + h), (s, base - h))
    roots = []
    shift = 0.25 * b
    for lin, const in pairs:
        disc = lin * lin - 4.0 * const
        if disc < 0.0:
            if disc < -1e-10 * max(1.0, lin * lin, abs(const)):
                continue
            disc = 0.0
        sq = math.sqrt(disc)
        for y in ((-lin + sq) * 0.5, (-lin - sq) * 0.5):
            t = y - shift
            if not t_lo <= t <= t_hi:
                continue
            f = (((c4 * t + c3) * t + c2) * t + c1) * t + c0
            for _ in range(2):  # Newton, kept only while it helps (double roots)
                df = ((4.0 * c4 * t + 3.0 * c3) * t + 2.0 * c2) * t + c1
                if df == 0.0:
                    break
                tn = t - f / df
                fn = (((c4 * tn + c3) * tn + c2) * tn + c1) * tn + c0
                if abs(fn) >= abs(f):
                    break
                t, f = tn, fn
            roots.append(t)
    return roots


def _refine(sc: _ScalarChain, s, g, iters: int = 12):
    """A few undamped Newton steps within the limits on a closed-form candidate whose root came
    out of the quartic only to ~sqrt(eps) (a double root)."""
    q, r = s, _dist(sc.fk(*s), g)
    for _ in range(iters):
        p, j1, j2, j3 = sc.fk_jac(*q)
        d = _dls_step(
            j1, j2, j3, g[0] - p[0], g[1] - p[1], g[2] - p[2], 1e-16, q, sc.lower, sc.upper
        )
        qn = _clip3((q[0] + d[0], q[1] + d[1], q[2] + d[2]), sc.lower, sc.upper)
        rn = _dist(sc.fk(*qn), g)
        if rn >= r:
            break
        q, r = qn, rn
        if r <= 0.1 * _EXACT_M:
            break
    return q


def _analytic_arm(sc: _ScalarChain, g) -> list[tuple[tuple[float, float, float], float]]:
    """All ((q1, q2, q3), residual) within the limits whose pinch point is g (to _EXACT_M).

    Rotating about the pitch axis A keeps v's component along A and its length, so with
    v(phi) = cos(phi) a + sin(phi) b + g0 (the yaw circle) and w = d - q1 S:
    A.v = A.d - q1 A.S and |v|^2 = |d - q1 S|^2.
    """
    (A0, A1, A2), (S0, S1, S2), m = sc.A_t, sc.S_t, sc.m
    d0, d1, d2 = g[0] - sc.o_t[0], g[1] - sc.o_t[1], g[2] - sc.o_t[2]
    dS = d0 * S0 + d1 * S1 + d2 * S2
    dd = d0 * d0 + d1 * d1 + d2 * d2
    Ad = A0 * d0 + A1 * d1 + A2 * d2
    Pa, Pb, Pg, ag, bg, aa, gg = sc.Pa, sc.Pb, sc.Pg, sc.ag, sc.bg, sc.a_sq, sc.g_sq
    cands = []  # (phi, cos phi, sin phi, q1)
    if abs(m) > 1e-9:
        k1, k2, Fcc, Fss, Fcs = sc.quartic_consts
        k0 = (Ad - Pg) / m
        u = k0 - dS
        F0 = k0 * k0 - 2.0 * k0 * dS + dd - aa - gg
        Fc = 2.0 * (k1 * u - ag)
        Fs = 2.0 * (k2 * u - bg)
        for t in _real_quartic_roots(
            F0 - Fc + Fcc,
            2.0 * (Fs - Fcs),
            2.0 * (F0 - Fcc) + 4.0 * Fss,
            2.0 * (Fs + Fcs),
            F0 + Fc + Fcc,
            *sc.t_range,
        ):
            w = 1.0 / (1.0 + t * t)
            cp, sp = (1.0 - t * t) * w, 2.0 * t * w
            cands.append((2.0 * math.atan(t), cp, sp, k0 + k1 * cp + k2 * sp))
    else:  # pitch axis normal to the slider: q3 first, then q1
        R = math.hypot(Pa, Pb)
        if R < 1e-12:
            return []
        k = (Ad - Pg) / R
        if abs(k) > 1 + 1e-12:
            return []
        psi, dphi = math.atan2(Pb, Pa), math.acos(max(-1.0, min(1.0, k)))
        for phi in (psi + dphi, psi - dphi):
            cp, sp = math.cos(phi), math.sin(phi)
            disc = dS * dS - dd + aa + gg + 2 * cp * ag + 2 * sp * bg
            if disc < -1e-14:
                continue
            sq = math.sqrt(max(disc, 0.0))
            cands += [(phi, cp, sp, dS + sq), (phi, cp, sp, dS - sq)]
    lo, hi = sc.lower, sc.upper
    eps = 1e-6  # candidates this far out may be a double root's rounding
    lo1, hi1 = lo[0] - eps, hi[0] + eps
    lo2, hi2 = lo[1] - eps, hi[1] + eps
    lo3, hi3 = lo[2] - eps, hi[2] + eps
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = sc.ac_t, sc.bc_t, sc.g0_t
    th_c, fk, wraps2, wraps3 = sc.yaw_mid, sc.fk, sc.wraps2, sc.wraps3
    tol2 = _EXACT_M * _EXACT_M
    gx, gy, gz = g
    sols = []
    for phi, cp, sp, q1 in cands:
        if not lo1 <= q1 <= hi1:
            continue
        v0, v1, v2 = cp * a0 + sp * b0 + c0, cp * a1 + sp * b1 + c1, cp * a2 + sp * b2 + c2
        w0, w1, w2 = d0 - q1 * S0, d1 - q1 * S1, d2 - q1 * S2
        a_vxw = A0 * (v1 * w2 - v2 * w1) + A1 * (v2 * w0 - v0 * w2) + A2 * (v0 * w1 - v1 * w0)
        av, aw = A0 * v0 + A1 * v1 + A2 * v2, A0 * w0 + A1 * w1 + A2 * w2
        q2 = math.atan2(a_vxw, v0 * w0 + v1 * w1 + v2 * w2 - av * aw)
        q1 = min(max(q1, lo[0]), hi[0])
        for k3 in wraps3:
            q3 = th_c + phi + k3
            if not lo3 <= q3 <= hi3:
                continue
            q3 = min(max(q3, lo[2]), hi[2])
            for k2 in wraps2:
                q2k = q2 + k2
                if not lo2 <= q2k <= hi2:
                    continue
                s = (q1, min(max(q2k, lo[1]), hi[1]), q3)
                x, y, z = fk(*s)
                r2 = (x - gx) ** 2 + (y - gy) ** 2 + (z - gz) ** 2
                if r2 > tol2:
                    s = _refine(sc, s, g)  # near a double root (a singular configuration)
                    r2 = _dist(fk(*s), g) ** 2
                    if r2 > tol2:
                        continue
                for o, _ in sols:
                    if abs(s[0] - o[0]) + abs(s[1] - o[1]) + abs(s[2] - o[2]) <= 1e-9:
                        break
                else:
                    sols.append((s, math.sqrt(r2)))
    return sols


def solve_analytic(robot: Robot, target, side: str, q=None) -> list[IKResult]:
    """Every exact (q1, q2, q3) within the limits that puts the pinch point on target; [] if none.

    Closed form: the yaw turns the pinch point on a circle, the pitch turns that circle about the
    pitch axis, the slider translates. Rotation about the pitch axis keeps the component along it
    and the distance from it, two equations in (q1, q3); eliminating q1 leaves a quartic in
    tan(q3/2), then q1 and q2 follow directly.
    """
    g, q, sc, idx = _prepare(robot, target, side, q)
    return [
        _result(q, idx, s, r, DEFAULT_TOL_M, 0, side, "analytic", math.nan, 0, "")
        for s, r in _analytic_arm(sc, g)
    ]
