"""Position IK of one arm's pinch point over (q1, q2, q3): the paper's DLS, a QP, a closed form.

Every solver moves only one side's slider, pitch and yaw, holds legs, base and grippers at the
given q, never returns a configuration outside the joint limits, and reports an `IKResult` whose
`residual_m` is the true distance between the pinch point and the target. Unreachable targets are
not errors: the result is the best effort with `success=False`.

For speed, single solves run on `_ScalarChain`, a scalar float form of `kinematics.ArmChain`
(constants derived from the chain read out of the Pinocchio model, evaluated with `math`), and the
chain is cached per (robot, side, frozen legs and base). Batched solves use `ArmChain` directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .kinematics import ArmChain, arm_chain
from .model import Robot, check_side

__all__ = [
    "IKResult", "BatchIKResult", "BimanualResult", "solve_dls", "solve_qp", "solve_analytic",
    "solve_dls_batch", "solve_bimanual", "workspace_distance", "DEFAULT_TOL_M",
]

DEFAULT_TOL_M = 1e-4
_LIMIT_EPS = 1e-9        # joint values this close outside a limit count as on it (then clipped)
_STALL_M = 1e-10         # less residual progress than this for 3 iterations: stationary
_EXACT_M = 1e-8          # residual below which a closed-form candidate counts as exact
_BATCH_GRID = (6, 14, 14)   # batched DLS start table: slider x pitch x yaw samples


@dataclass
class IKResult:
    """One IK answer. `q` is the full configuration; only `side`'s (q1, q2, q3) differ from the input."""

    q: np.ndarray
    arm_q: np.ndarray          # (q1 [m], q2 [rad], q3 [rad])
    success: bool              # residual_m <= tol_m
    residual_m: float          # |pinch point - target|
    iterations: int            # solver iterations summed over all starts
    side: str
    solver: str
    start_residual_m: float = math.nan   # residual at the (limit-projected) start
    starts: int = 1                      # starting configurations tried
    polished: bool = False               # True when the closed form supplied the answer


@dataclass
class BatchIKResult:
    """N answers of `solve_dls_batch`; row i belongs to target i."""

    q: np.ndarray              # (N, nq)
    arm_q: np.ndarray          # (N, 3)
    success: np.ndarray        # (N,) bool
    residual_m: np.ndarray     # (N,)
    iterations: np.ndarray     # (N,) summed over starts
    side: str


@dataclass
class BimanualResult:
    """Both arms solved on one configuration; `q` carries both answers."""

    q: np.ndarray
    left: IKResult
    right: IKResult
    success: bool = field(init=False)

    def __post_init__(self):
        self.success = bool(self.left.success and self.right.success)


# --------------------------------------------------------------------------------------------
# The scalar chain: p(q) = o + q1 S + Rot(A, q2) (cos q3 a + sin q3 b + g0), all in world.

def _v(x) -> tuple[float, float, float]:
    return float(x[0]), float(x[1]), float(x[2])


class _ScalarChain:
    """Float-only FK and Jacobian of an `ArmChain`, for per-solve speed without numpy calls."""

    def __init__(self, chain: ArmChain):
        rb, tb = chain.base_rotation, chain.base_translation
        w = rb @ chain.pitch_rotation                       # pitch joint frame in world (q2 = 0)
        ry, ay, pl = chain.yaw_rotation, chain.yaw_axis, chain.pinch_local
        pl_par = ay * float(ay @ pl)
        self.chain = chain
        self.o = tb + rb @ chain.pitch_translation          # pitch joint origin at q1 = 0
        self.S = rb @ chain.slide_axis
        self.A = w @ chain.pitch_axis
        self.a = w @ ry @ (pl - pl_par)                     # yaw circle: cos q3 a + sin q3 b + g0
        self.b = w @ ry @ np.cross(ay, pl)
        self.g0 = w @ (ry @ pl_par + chain.yaw_translation)
        A = self.A
        parts = []
        for x in (self.a, self.b, self.g0):
            par = A * float(A @ x)
            parts.append((_v(x - par), _v(np.cross(A, x)), _v(par)))
        (self.ap, self.ax, self.aa), (self.bp, self.bx, self.ba), (self.gp, self.gx, self.ga) = parts
        self.o_t, self.S_t, self.A_t = _v(self.o), _v(self.S), _v(self.A)
        self.lower = tuple(float(v) for v in chain.lower)
        self.upper = tuple(float(v) for v in chain.upper)
        self.m = float(A @ self.S)                          # pitch axis . slide axis
        self.yaw_mid = 0.5 * (self.lower[2] + self.upper[2])
        half = 0.5 * (self.upper[2] - self.lower[2]) + 1e-6   # yaw half-range, rad
        self.t_range = ((-math.tan(0.5 * half) - 1e-6, math.tan(0.5 * half) + 1e-6)
                        if half < 0.99 * math.pi else (-math.inf, math.inf))
        two_pi = 2.0 * math.pi                # angle offsets that can land inside the limits
        self.wraps3 = (0.0,) + ((-two_pi, two_pi) if self.upper[2] - self.lower[2] > two_pi
                                 else ())
        self.wraps2 = (0.0,) + ((-two_pi,) if self.lower[1] < -math.pi else ()) + \
            ((two_pi,) if self.upper[1] > math.pi else ())

        th = self.yaw_mid
        ac = math.cos(th) * self.a + math.sin(th) * self.b     # yaw circle re-centred on mid-range
        bc = -math.sin(th) * self.a + math.cos(th) * self.b
        self.ac_t, self.bc_t, self.g0_t = _v(ac), _v(bc), _v(self.g0)
        self.Pa, self.Pb, self.Pg = float(A @ ac), float(A @ bc), float(A @ self.g0)
        self.ag, self.bg = float(ac @ self.g0), float(bc @ self.g0)
        self.a_sq, self.g_sq = float(ac @ ac), float(self.g0 @ self.g0)
        self.fk, self.fk_jac = self._compile()

    def _compile(self):
        """fk(q1, q2, q3) -> p and fk_jac(q1, q2, q3) -> (p, J1, J2, J3) with constants bound."""
        (ap0, ap1, ap2), (ax0, ax1, ax2), (aa0, aa1, aa2) = self.ap, self.ax, self.aa
        (bp0, bp1, bp2), (bx0, bx1, bx2), (ba0, ba1, ba2) = self.bp, self.bx, self.ba
        (gp0, gp1, gp2), (gx0, gx1, gx2), (ga0, ga1, ga2) = self.gp, self.gx, self.ga
        (o0, o1, o2), S = self.o_t, self.S_t
        S0, S1, S2 = S
        cos, sin = math.cos, math.sin

        def fk(q1, q2, q3):
            c2, s2, c3, s3 = cos(q2), sin(q2), cos(q3), sin(q3)
            return (o0 + q1 * S0 + c2 * (c3 * ap0 + s3 * bp0 + gp0)
                    + s2 * (c3 * ax0 + s3 * bx0 + gx0) + c3 * aa0 + s3 * ba0 + ga0,
                    o1 + q1 * S1 + c2 * (c3 * ap1 + s3 * bp1 + gp1)
                    + s2 * (c3 * ax1 + s3 * bx1 + gx1) + c3 * aa1 + s3 * ba1 + ga1,
                    o2 + q1 * S2 + c2 * (c3 * ap2 + s3 * bp2 + gp2)
                    + s2 * (c3 * ax2 + s3 * bx2 + gx2) + c3 * aa2 + s3 * ba2 + ga2)

        def fk_jac(q1, q2, q3):
            c2, s2, c3, s3 = cos(q2), sin(q2), cos(q3), sin(q3)
            pp0, pp1, pp2 = c3 * ap0 + s3 * bp0 + gp0, c3 * ap1 + s3 * bp1 + gp1, \
                c3 * ap2 + s3 * bp2 + gp2
            px0, px1, px2 = c3 * ax0 + s3 * bx0 + gx0, c3 * ax1 + s3 * bx1 + gx1, \
                c3 * ax2 + s3 * bx2 + gx2
            p = (o0 + q1 * S0 + c2 * pp0 + s2 * px0 + c3 * aa0 + s3 * ba0 + ga0,
                 o1 + q1 * S1 + c2 * pp1 + s2 * px1 + c3 * aa1 + s3 * ba1 + ga1,
                 o2 + q1 * S2 + c2 * pp2 + s2 * px2 + c3 * aa2 + s3 * ba2 + ga2)
            j2 = (c2 * px0 - s2 * pp0, c2 * px1 - s2 * pp1, c2 * px2 - s2 * pp2)
            j3 = (c2 * (c3 * bp0 - s3 * ap0) + s2 * (c3 * bx0 - s3 * ax0) + c3 * ba0 - s3 * aa0,
                  c2 * (c3 * bp1 - s3 * ap1) + s2 * (c3 * bx1 - s3 * ax1) + c3 * ba1 - s3 * aa1,
                  c2 * (c3 * bp2 - s3 * ap2) + s2 * (c3 * bx2 - s3 * ax2) + c3 * ba2 - s3 * aa2)
            return p, S, j2, j3

        return fk, fk_jac

    def fk_jac_rows(self, q1, q2, q3):
        """Batched FK in row layout: p (3, N) and Jacobian columns J2, J3 (3, N) for the (N,)
        rows q1, q2, q3 (J1 is the constant slide axis S)."""
        K = self.__dict__.get("_KT")
        if K is None:
            K = np.array([self.ap, self.bp, self.gp, self.ax, self.bx, self.gx,
                          self.aa, self.ba, self.ga]).T.copy()
            self._KT = K
        c2, s2, c3, s3 = np.cos(q2), np.sin(q2), np.cos(q3), np.sin(q3)
        c2c3, c2s3, s2c3, s2s3 = c2 * c3, c2 * s3, s2 * c3, s2 * s3
        zero = np.zeros_like(c2)
        p = K @ np.array([c2c3, c2s3, c2, s2c3, s2s3, s2, c3, s3, np.ones_like(c2)])
        p += self.o[:, None] + self.S[:, None] * q1
        j2 = K[:, :6] @ np.array([-s2c3, -s2s3, -s2, c2c3, c2s3, c2])
        j3 = K[:, :8] @ np.array([-c2s3, c2c3, zero, -s2s3, s2c3, zero, -s3, c3])
        return p, j2, j3


# --------------------------------------------------------------------------------------------
# Chain cache and input checks

_CACHE: dict = {}
_CACHE_MAX = 64


def _chain_for(robot: Robot, side: str, q: np.ndarray) -> _ScalarChain:
    """Cached scalar chain of `side` with legs and base frozen at q (its own arm values ignored)."""
    idx = _arm_idx(robot, side)
    if isinstance(idx, slice):
        frozen_key = q[:idx.start].tobytes() + q[idx.stop:].tobytes()
    else:
        frozen = q.copy()
        frozen[idx] = 0.0
        frozen_key = frozen.tobytes()
    key = (id(robot.model), side, frozen_key)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is robot.model:
        return hit[1]
    frozen = q.copy()
    frozen[idx] = 0.0
    sc = _ScalarChain(arm_chain(robot, side, frozen))
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = (robot.model, sc)
    return sc


_IDX: dict = {}


def _arm_idx(robot: Robot, side: str):
    """This arm's (q1, q2, q3) positions in q: a slice when contiguous, else an index array."""
    key = (id(robot.model), side)
    hit = _IDX.get(key)
    if hit is None or hit[0] is not robot.model:
        idx = robot.arm_q_indices(check_side(side))
        if np.array_equal(idx, np.arange(idx[0], idx[0] + 3)):
            idx = slice(int(idx[0]), int(idx[0]) + 3)
        hit = (robot.model, idx)
        _IDX[key] = hit
    return hit[1]


def _target_error(target) -> ValueError:
    return ValueError(f"target must be three finite numbers (x, y, z) in metres, got {target!r}")


def _check_target(target) -> tuple[float, float, float]:
    if isinstance(target, np.ndarray) and target.shape != (3,):
        raise _target_error(target)
    try:
        x, y, z = target
        x, y, z = float(x), float(y), float(z)
    except (TypeError, ValueError):
        raise _target_error(target) from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise _target_error(target)
    return x, y, z


def _check_q(robot: Robot, q) -> np.ndarray:
    if q is None:
        return robot.standing_configuration()
    if (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (robot.model.nq,)
            and math.isfinite(q.sum())):
        return q
    return robot.check_q(q)


def _prepare(robot: Robot, target, side: str, q):
    check_side(side)
    g = _check_target(target)
    q = _check_q(robot, q)
    return g, q, _chain_for(robot, side, q), _arm_idx(robot, side)


def _check_params(damping, max_step, tol_m, max_iters):
    for name, v in (("damping", damping), ("max_step", max_step), ("tol_m", tol_m)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    if not (isinstance(max_iters, (int, np.integer)) and max_iters >= 1):
        raise ValueError(f"max_iters must be a positive integer, got {max_iters!r}")


def _upper_with_cap(sc: _ScalarChain, slider_cap) -> tuple[float, float, float]:
    if slider_cap is None:
        return sc.upper
    cap = float(slider_cap)
    if not (math.isfinite(cap) and sc.lower[0] <= cap <= sc.upper[0]):
        raise ValueError(f"slider_cap must be within the slider range [{sc.lower[0]}, "
                         f"{sc.upper[0]}] m, got {slider_cap!r}")
    return cap, sc.upper[1], sc.upper[2]


def _clip3(q, lo, hi):
    return tuple(min(max(q[i], lo[i]), hi[i]) for i in range(3))


def _dist(p, g) -> float:
    return math.sqrt((p[0] - g[0]) ** 2 + (p[1] - g[1]) ** 2 + (p[2] - g[2]) ** 2)


def _result(q, idx, arm, res, tol, iters, side, solver, start_res, starts, polished) -> IKResult:
    out = q.copy()
    out[idx] = arm
    return IKResult(q=out, arm_q=np.array(arm), success=bool(res <= tol), residual_m=float(res),
                    iterations=int(iters), side=side, solver=solver,
                    start_residual_m=float(start_res), starts=starts, polished=polished)


# --------------------------------------------------------------------------------------------
# DLS, eq. (1) of the paper, with step clipping, limit projection and an active set

def _solve_sym3(m00, m01, m02, m11, m12, m22, e0, e1, e2):
    """y with M y = e for a symmetric positive definite 3x3 M (cofactors)."""
    c00 = m11 * m22 - m12 * m12
    c01 = m02 * m12 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    c11 = m00 * m22 - m02 * m02
    c12 = m01 * m02 - m00 * m12
    c22 = m00 * m11 - m01 * m01
    inv = 1.0 / (m00 * c00 + m01 * c01 + m02 * c02)
    return ((c00 * e0 + c01 * e1 + c02 * e2) * inv, (c01 * e0 + c11 * e1 + c12 * e2) * inv,
            (c02 * e0 + c12 * e1 + c22 * e2) * inv)


def _dls_step(j1, j2, j3, e0, e1, e2, lam2, q, lo, hi):
    """Δq = Jᵀ(JJᵀ+λ²I)⁻¹e, with the columns of joints pushing past a limit removed (repeatedly)."""
    f1 = f2 = f3 = 1.0
    for _ in range(3):
        a0, a1, a2 = j1[0] * f1, j1[1] * f1, j1[2] * f1
        b0, b1, b2 = j2[0] * f2, j2[1] * f2, j2[2] * f2
        c0, c1, c2 = j3[0] * f3, j3[1] * f3, j3[2] * f3
        y0, y1, y2 = _solve_sym3(a0 * a0 + b0 * b0 + c0 * c0 + lam2, a0 * a1 + b0 * b1 + c0 * c1,
                                 a0 * a2 + b0 * b2 + c0 * c2, a1 * a1 + b1 * b1 + c1 * c1 + lam2,
                                 a1 * a2 + b1 * b2 + c1 * c2, a2 * a2 + b2 * b2 + c2 * c2 + lam2,
                                 e0, e1, e2)
        d1 = a0 * y0 + a1 * y1 + a2 * y2
        d2 = b0 * y0 + b1 * y1 + b2 * y2
        d3 = c0 * y0 + c1 * y1 + c2 * y2
        blocked = False
        if f1 and ((d1 < 0.0 and q[0] <= lo[0]) or (d1 > 0.0 and q[0] >= hi[0])):
            f1, blocked = 0.0, True
        if f2 and ((d2 < 0.0 and q[1] <= lo[1]) or (d2 > 0.0 and q[1] >= hi[1])):
            f2, blocked = 0.0, True
        if f3 and ((d3 < 0.0 and q[2] <= lo[2]) or (d3 > 0.0 and q[2] >= hi[2])):
            f3, blocked = 0.0, True
        if not blocked:
            break
    return d1, d2, d3


def _dls_run(sc, q0, g, lam2, max_step, tol, max_iters, lo, hi):
    """Iterate eq. (1) from q0 (inside the limits); (best q, best residual, iterations)."""
    q = q0
    best_q, best_r = q0, math.inf
    it = stall = 0
    for it in range(1, max_iters + 1):
        p, j1, j2, j3 = sc.fk_jac(q[0], q[1], q[2])
        e = (g[0] - p[0], g[1] - p[1], g[2] - p[2])
        r = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        if r < best_r - _STALL_M:
            stall = 0
        else:
            stall += 1
            if stall >= 3:                  # a stationary point (limit or workspace boundary)
                break
        if r < best_r:
            best_q, best_r = q, r
        if r <= tol:
            return best_q, best_r, it - 1
        d1, d2, d3 = _dls_step(j1, j2, j3, e[0], e[1], e[2], lam2, q, lo, hi)
        big = max(abs(d1), abs(d2), abs(d3))
        if big < 1e-12:
            break
        if big > max_step:
            s = max_step / big
            d1, d2, d3 = d1 * s, d2 * s, d3 * s
        q = (min(max(q[0] + d1, lo[0]), hi[0]), min(max(q[1] + d2, lo[1]), hi[1]),
             min(max(q[2] + d3, lo[2]), hi[2]))
    r = _dist(sc.fk(*q), g)
    if r < best_r:
        best_q, best_r = q, r
    return best_q, best_r, it


def _seed_table(sc: _ScalarChain, upper) -> tuple[list, np.ndarray]:
    """Spread-out starting configurations (slider at its top when capped) and their pinch points."""
    key = ("seeds", upper)
    hit = sc.__dict__.get("_seed_cache", {}).get(key)
    if hit is not None:
        return hit
    lo = sc.lower
    q1s = (upper[0],) if upper[0] < sc.upper[0] else tuple(lo[0] + f * (upper[0] - lo[0])
                                                            for f in (0.2, 0.8))
    q2s = tuple(lo[1] + f * (upper[1] - lo[1]) for f in (0.15, 0.5, 0.85))
    q3s = tuple(lo[2] + f * (upper[2] - lo[2]) for f in (0.15, 0.5, 0.85))
    seeds = [(a, b, c) for a in q1s for b in q2s for c in q3s]
    pts = np.array([sc.fk(*s) for s in seeds])
    sc.__dict__.setdefault("_seed_cache", {})[key] = (seeds, pts)
    return seeds, pts


def _polish(sc, g, arm_start, upper):
    """The closed-form solution nearest the start (within `upper`), or None when unreachable."""
    best, best_d = None, math.inf
    for s in _analytic_arm(sc, g):
        if s[0] > upper[0] + _LIMIT_EPS:
            continue
        d = sum((s[i] - arm_start[i]) ** 2 for i in range(3))
        if d < best_d:
            best, best_d = _clip3(s, sc.lower, upper), d
    return best


def _multi_start(run, sc, start, start_r, g, upper, args, tol):
    """Run `run` from the start and the seed table, nearest pinch point first, until one is
    within tol; (best q, best residual, iterations, starts tried)."""
    seeds, pts = _seed_table(sc, upper)
    d = pts - np.array(g)
    r2 = np.append(np.einsum("ij,ij->i", d, d), start_r * start_r)
    best_q, best_r, iters, n = start, math.inf, 0, 0
    for k in np.argsort(r2, kind="stable").tolist():
        qs, rs, its = run(sc, start if k == len(seeds) else seeds[k], *args)
        iters += its
        n += 1
        if rs < best_r:
            best_q, best_r = qs, rs
        if best_r <= tol:
            break
    return best_q, best_r, iters, n


def solve_dls(robot: Robot, target, side: str, q=None, mode: str = "reach",
              damping: float = 0.003, max_step: float = 0.3, tol_m: float = DEFAULT_TOL_M,
              max_iters: int = 60, slider_cap: float | None = None,
              polish: bool = True) -> IKResult:
    """Damped least squares on the pinch point, eq. (1) of the paper.

    `damping` is λ [m]; `max_step` caps each iteration's largest joint change (m or rad);
    `max_iters` is per start. mode="track" iterates only from q's arm values (continuous motion);
    mode="reach" also starts from spread-out configurations, nearest pinch point first, and keeps
    the lowest residual; it stops at the first start within `tol_m`, and if none gets there but the
    closed form says the target is reachable, returns that exact solution (`polished=True`).
    `slider_cap` [m] bounds the slider during the solve (q1 <= cap) and puts the reach starts'
    slider at the cap, so the solver extends the prismatic axis up to the cap first instead of
    folding the gripper. A start outside the limits is projected onto them.
    """
    if mode not in ("reach", "track"):
        raise ValueError(f"mode must be 'reach' or 'track', got {mode!r}")
    _check_params(damping, max_step, tol_m, max_iters)
    g, q, sc, idx = _prepare(robot, target, side, q)
    lo, hi = sc.lower, _upper_with_cap(sc, slider_cap)
    start = _clip3(tuple(float(v) for v in q[idx]), lo, hi)
    start_r = _dist(sc.fk(*start), g)
    lam2 = damping * damping
    if mode == "track":
        best_q, best_r, iters = _dls_run(sc, start, g, lam2, max_step, tol_m, max_iters, lo, hi)
        starts, polished = 1, False
    else:
        best_q, best_r, iters, starts = _multi_start(_dls_run, sc, start, start_r, g, hi, (
            g, lam2, max_step, tol_m, max_iters, lo, hi), tol_m)
        polished = False
        if best_r > tol_m and polish:
            exact = _polish(sc, g, start, hi)
            if exact is not None:
                best_q, best_r, polished = exact, _dist(sc.fk(*exact), g), True
    return _result(q, idx, best_q, best_r, tol_m, iters, side, "dls-" + mode, start_r, starts,
                   polished)


# --------------------------------------------------------------------------------------------
# QP differential IK through qpsolvers

def _qp_run(sc, q0, g, solver, lam2, w_post, q_post, max_step, tol, max_iters, lo, hi):
    from qpsolvers import solve_qp as _qp

    q = np.array(q0)
    lo_a, hi_a = np.array(lo), np.array(hi)
    best_q, best_r = q.copy(), math.inf
    it = stall = 0
    for it in range(1, max_iters + 1):
        p, j1, j2, j3 = sc.fk_jac(*q)
        e = np.array(g) - np.array(p)
        r = float(np.linalg.norm(e))
        if r < best_r - _STALL_M:
            stall = 0
        else:
            stall += 1
            if stall >= 3:
                break
        if r < best_r:
            best_q, best_r = q.copy(), r
        if r <= tol:
            return tuple(best_q), best_r, it - 1
        J = np.array([j1, j2, j3]).T
        P = J.T @ J + (lam2 + w_post) * np.eye(3)
        c = -J.T @ e + w_post * (q - q_post)
        lb = np.maximum(lo_a - q, -max_step)
        ub = np.minimum(hi_a - q, max_step)
        dq = _qp(P, c, lb=lb, ub=ub, solver=solver)
        if dq is None or not np.all(np.isfinite(dq)):
            break
        q = np.clip(q + dq, lo_a, hi_a)
        if np.max(np.abs(dq)) < 1e-12:
            break
    r = _dist(sc.fk(*q), g)
    if r < best_r:
        best_q, best_r = q.copy(), r
    return tuple(float(v) for v in best_q), best_r, it


def solve_qp(robot: Robot, target, side: str, q=None, mode: str = "reach",
             solver: str = "proxqp", damping: float = 0.003, max_step: float = 0.3,
             tol_m: float = DEFAULT_TOL_M, max_iters: int = 60,
             slider_cap: float | None = None, posture_weight: float = 1e-7) -> IKResult:
    """Differential IK as a QP per iteration: min |J Δq - e|² + λ²|Δq|² + w|q + Δq - q_start|²
    subject to the joint limits and |Δq_i| <= max_step, solved by qpsolvers' `solver`.

    Modes and `slider_cap` as in `solve_dls` (reach: spread starts, keep the best; no closed-form
    polish). A start exactly at a limit is fine; a start outside the limits is a ValueError.
    """
    from qpsolvers import available_solvers

    if mode not in ("reach", "track"):
        raise ValueError(f"mode must be 'reach' or 'track', got {mode!r}")
    if solver not in available_solvers:
        raise ValueError(f"QP solver {solver!r} is not installed; available: "
                         f"{sorted(available_solvers)}")
    _check_params(damping, max_step, tol_m, max_iters)
    if not (math.isfinite(posture_weight) and posture_weight >= 0):
        raise ValueError(f"posture_weight must be >= 0, got {posture_weight!r}")
    g, q, sc, idx = _prepare(robot, target, side, q)
    lo, hi = sc.lower, _upper_with_cap(sc, slider_cap)
    start = tuple(float(v) for v in q[idx])
    for i, name in enumerate(("q1", "q2", "q3")):
        if not lo[i] - _LIMIT_EPS <= start[i] <= hi[i] + _LIMIT_EPS:
            raise ValueError(f"start {name} = {start[i]:.6g} is outside its limits "
                             f"[{lo[i]:.6g}, {hi[i]:.6g}]; solve_qp needs a start within them")
    start = _clip3(start, lo, hi)
    start_r = _dist(sc.fk(*start), g)
    q_post = np.array(start)
    args = (g, solver, damping * damping, posture_weight, q_post, max_step, tol_m, max_iters, lo, hi)
    if mode == "track":
        best_q, best_r, iters = _qp_run(sc, start, *args)
        starts = 1
    else:
        best_q, best_r, iters, starts = _multi_start(_qp_run, sc, start, start_r, g, hi, args,
                                                     tol_m)
    return _result(q, idx, best_q, best_r, tol_m, iters, side, f"qp-{mode}-{solver}", start_r,
                   starts, False)


# --------------------------------------------------------------------------------------------
# Closed form

def _largest_cubic_root(b: float, c: float, d: float) -> float:
    """Largest real root of m³ + b m² + c m + d."""
    p = c - b * b / 3.0
    qq = 2.0 * b ** 3 / 27.0 - b * c / 3.0 + d
    disc = (qq / 2.0) ** 2 + (p / 3.0) ** 3
    if disc > 0:
        sq = math.sqrt(disc)
        z = math.copysign(abs(-qq / 2 + sq) ** (1 / 3), -qq / 2 + sq) + \
            math.copysign(abs(-qq / 2 - sq) ** (1 / 3), -qq / 2 - sq)
    elif p == 0:
        z = 0.0
    else:
        rad = math.sqrt(-p / 3.0)
        arg = max(-1.0, min(1.0, (3.0 * qq / (2.0 * p)) / rad))
        z = 2.0 * rad * math.cos(math.acos(arg) / 3.0)
    m = z - b / 3.0
    for _ in range(2):                      # Newton polish
        f = ((m + b) * m + c) * m + d
        df = (3.0 * m + 2.0 * b) * m + c
        if df == 0:
            break
        m -= f / df
    return m


def _real_quartic_roots(c4, c3, c2, c1, c0, t_lo=-math.inf, t_hi=math.inf) -> list[float]:
    """Real roots of c4 t⁴ + ... + c0 in [t_lo, t_hi] (Ferrari), each Newton-polished;
    near-double roots kept."""
    scale = max(abs(c4), abs(c3), abs(c2), abs(c1), abs(c0))
    if scale == 0:
        return []
    if abs(c4) < 1e-13 * scale:           # a root at infinity: the remaining cubic
        r = np.roots([c3, c2, c1, c0])
        return [float(v.real) for v in r if abs(v.imag) < 1e-7 and t_lo <= v.real <= t_hi]
    b, c, d, e = c3 / c4, c2 / c4, c1 / c4, c0 / c4
    bb = b * b
    p = c - 0.375 * bb
    qq = d - 0.5 * b * c + 0.125 * bb * b
    r = e - 0.25 * b * d + 0.0625 * bb * c - 0.01171875 * bb * bb
    pairs = []                              # (linear, constant) of monic quadratics in y
    if abs(qq) < 1e-14 * max(1.0, abs(p), abs(r)) ** 1.5:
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
        pairs = [(-s, 0.5 * p + m + h), (s, 0.5 * p + m - h)]
    roots = []
    shift = 0.25 * b
    for lin, const in pairs:
        disc = lin * lin - 4.0 * const
        if disc < -1e-10 * max(1.0, lin * lin, abs(const)):
            continue
        sq = math.sqrt(disc) if disc > 0 else 0.0
        for y in ((-lin + sq) * 0.5, (-lin - sq) * 0.5):
            t = y - shift
            if not t_lo <= t <= t_hi:
                continue
            f = (((c4 * t + c3) * t + c2) * t + c1) * t + c0
            for _ in range(2):              # Newton, kept only while it helps (double roots)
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


def _dot(x, y) -> float:
    return float(x[0] * y[0] + x[1] * y[1] + x[2] * y[2])


def _refine(sc: _ScalarChain, s, g, iters: int = 12):
    """A few undamped Newton steps within the limits on a closed-form candidate whose root came
    out of the quartic only to ~sqrt(eps) (a double root)."""
    q, r = s, _dist(sc.fk(*s), g)
    for _ in range(iters):
        p, j1, j2, j3 = sc.fk_jac(*q)
        d = _dls_step(j1, j2, j3, g[0] - p[0], g[1] - p[1], g[2] - p[2], 1e-16, q, sc.lower,
                      sc.upper)
        qn = _clip3((q[0] + d[0], q[1] + d[1], q[2] + d[2]), sc.lower, sc.upper)
        rn = _dist(sc.fk(*qn), g)
        if rn >= r:
            break
        q, r = qn, rn
        if r <= 0.1 * _EXACT_M:
            break
    return q


def _analytic_arm(sc: _ScalarChain, g) -> list[tuple[float, float, float]]:
    """All (q1, q2, q3) within the limits whose pinch point is g (to _EXACT_M).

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
    cands = []                              # (phi, q1)
    if abs(m) > 1e-9:
        k0, k1, k2 = (Ad - Pg) / m, -Pa / m, -Pb / m
        F0 = k0 * k0 - 2 * k0 * dS + dd - aa - gg
        Fc = 2 * k0 * k1 - 2 * k1 * dS - 2 * ag
        Fs = 2 * k0 * k2 - 2 * k2 * dS - 2 * bg
        Fcc, Fss, Fcs = k1 * k1, k2 * k2, 2 * k1 * k2
        for t in _real_quartic_roots(F0 - Fc + Fcc, 2 * Fs - 2 * Fcs, 2 * F0 - 2 * Fcc + 4 * Fss,
                                     2 * Fs + 2 * Fcs, F0 + Fc + Fcc, *sc.t_range):
            phi = 2.0 * math.atan(t)
            cands.append((phi, k0 + k1 * math.cos(phi) + k2 * math.sin(phi)))
    else:                                   # pitch axis normal to the slider: q3 first, then q1
        R = math.hypot(Pa, Pb)
        if R < 1e-12:
            return []
        k = (Ad - Pg) / R
        if abs(k) > 1 + 1e-12:
            return []
        psi, dphi = math.atan2(Pb, Pa), math.acos(max(-1.0, min(1.0, k)))
        for phi in (psi + dphi, psi - dphi):
            vv = aa + gg + 2 * math.cos(phi) * ag + 2 * math.sin(phi) * bg
            disc = dS * dS - dd + vv
            if disc < -1e-14:
                continue
            sq = math.sqrt(max(disc, 0.0))
            cands += [(phi, dS + sq), (phi, dS - sq)]
    lo, hi = sc.lower, sc.upper
    eps = 1e-6                  # candidates this far out may be a double root's rounding
    lo1, hi1 = lo[0] - eps, hi[0] + eps
    lo2, hi2 = lo[1] - eps, hi[1] + eps
    lo3, hi3 = lo[2] - eps, hi[2] + eps
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = sc.ac_t, sc.bc_t, sc.g0_t
    th_c, fk = sc.yaw_mid, sc.fk
    sols = []
    for phi, q1 in cands:
        if not lo1 <= q1 <= hi1:
            continue
        cp, sp = math.cos(phi), math.sin(phi)
        v0, v1, v2 = cp * a0 + sp * b0 + c0, cp * a1 + sp * b1 + c1, cp * a2 + sp * b2 + c2
        w0, w1, w2 = d0 - q1 * S0, d1 - q1 * S1, d2 - q1 * S2
        a_vxw = A0 * (v1 * w2 - v2 * w1) + A1 * (v2 * w0 - v0 * w2) + A2 * (v0 * w1 - v1 * w0)
        av, aw = A0 * v0 + A1 * v1 + A2 * v2, A0 * w0 + A1 * w1 + A2 * w2
        q2 = math.atan2(a_vxw, v0 * w0 + v1 * w1 + v2 * w2 - av * aw)
        q1 = min(max(q1, lo[0]), hi[0])
        for q3 in [th_c + phi + k for k in sc.wraps3]:
            if not lo3 <= q3 <= hi3:
                continue
            q3 = min(max(q3, lo[2]), hi[2])
            for q2k in [q2 + k for k in sc.wraps2]:
                if not lo2 <= q2k <= hi2:
                    continue
                s = (q1, min(max(q2k, lo[1]), hi[1]), q3)
                x, y, z = fk(*s)
                if (x - g[0]) ** 2 + (y - g[1]) ** 2 + (z - g[2]) ** 2 > _EXACT_M * _EXACT_M:
                    s = _refine(sc, s, g)       # near a double root (a singular configuration)
                    if _dist(fk(*s), g) > _EXACT_M:
                        continue
                if all(abs(s[0] - o[0]) + abs(s[1] - o[1]) + abs(s[2] - o[2]) > 1e-9
                       for o in sols):
                    sols.append(s)
    return sols


def solve_analytic(robot: Robot, target, side: str, q=None) -> list[IKResult]:
    """Every exact (q1, q2, q3) within the limits that puts the pinch point on target; [] if none.

    Closed form: the yaw turns the pinch point on a circle, the pitch turns that circle about the
    pitch axis, the slider translates. Rotation about the pitch axis keeps the component along it
    and the distance from it, two equations in (q1, q3); eliminating q1 leaves a quartic in
    tan(q3/2), then q1 and q2 follow directly.
    """
    g, q, sc, idx = _prepare(robot, target, side, q)
    return [_result(q, idx, s, _dist(sc.fk(*s), g), DEFAULT_TOL_M, 0, side, "analytic", math.nan,
                    0, False) for s in _analytic_arm(sc, g)]


# --------------------------------------------------------------------------------------------
# Distance to the reachable set (ground truth for unreachable targets)

def _grid(sc: _ScalarChain):
    hit = sc.__dict__.get("_grid")
    if hit is None:
        from scipy.spatial import cKDTree

        lo, hi = sc.chain.lower, sc.chain.upper
        axes = [np.linspace(lo[i], hi[i], n) for i, n in enumerate((15, 61, 81))]
        arm = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        pts = sc.chain.fk(arm)
        hit = (arm, pts, cKDTree(pts))
        sc.__dict__["_grid"] = hit
    return hit


def workspace_distance(robot: Robot, target, side: str, q=None) -> tuple[float, np.ndarray]:
    """(distance [m], nearest arm q) from target to the set of pinch points within the limits.

    0 when the closed form finds a solution; otherwise the grid points (of a dense FK grid) nearest
    the target refined by scipy's bounded least squares (trf). Independent of the DLS/QP solvers.
    """
    from scipy.optimize import least_squares

    g, q, sc, _ = _prepare(robot, target, side, q)
    sols = _analytic_arm(sc, g)
    if sols:
        return 0.0, np.array(sols[0])
    arm, _, tree = _grid(sc)
    _, nn = tree.query(np.array(g), k=24)
    chain, ga = sc.chain, np.array(g)
    span = chain.upper - chain.lower
    starts = []
    for i in nn:
        if all(np.max(np.abs(arm[i] - s) / span) > 0.05 for s in starts):
            starts.append(arm[i])
        if len(starts) == 6:
            break
    best_r, best_x = math.inf, None
    for x0 in starts:
        res = least_squares(lambda x: chain.fk(x)[0] - ga, x0,
                            jac=lambda x: chain.fk_jacobian(x)[1][0],
                            bounds=(chain.lower, chain.upper), method="trf",
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        x = np.clip(res.x, chain.lower, chain.upper)
        r = _dist(sc.fk(*x), g)
        if r < best_r:
            best_r, best_x = r, x
    return best_r, best_x


# --------------------------------------------------------------------------------------------
# Batched DLS

def _batch_seeds(sc: _ScalarChain):
    hit = sc.__dict__.get("_batch_seeds")
    if hit is None:
        from scipy.spatial import cKDTree

        lo, hi = sc.chain.lower, sc.chain.upper
        axes = [np.linspace(lo[i], hi[i], n + 2)[1:-1] for i, n in enumerate(_BATCH_GRID)]
        arm = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        hit = (arm, cKDTree(sc.chain.fk(arm)))
        sc.__dict__["_batch_seeds"] = hit
    return hit


def _batch_run(sc: _ScalarChain, arm, g, lam2, max_step, tol, max_iters):
    """Vectorised eq. (1) from arm (M,3) towards g (M,3); returns best arm, residual, iterations.

    Row layout (3, M) throughout; a row stops when within tol, when its step vanishes or when its
    residual stops improving. Joints pushing past a limit drop out of the step (active set).
    """
    lo, hi = sc.chain.lower[:, None], sc.chain.upper[:, None]
    S0, S1, S2 = sc.S_t
    n = len(arm)
    best = arm.T.copy()
    best_r = np.full(n, np.inf)
    iters = np.zeros(n, dtype=int)
    act = np.arange(n)
    q = arm.T.copy()
    gt = np.ascontiguousarray(g.T)
    for _ in range(max_iters + 1):
        p, j2, j3 = sc.fk_jac_rows(q[0], q[1], q[2])
        e = gt[:, act] - p
        r = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        prev = best_r[act]
        better = r < prev
        ab = act[better]
        best[:, ab] = q[:, better]
        best_r[ab] = r[better]
        keep = (r > tol) & (prev - r > 1e-9)
        if not keep.any():
            break
        if not keep.all():
            act, q, j2, j3, e = act[keep], q[:, keep], j2[:, keep], j3[:, keep], e[:, keep]
        iters[act] += 1
        f = np.ones_like(q)
        at_lo, at_hi = q <= lo, q >= hi
        for _ in range(3):
            f1, f2, f3 = f
            a0, a1, a2 = f1 * S0, f1 * S1, f1 * S2
            b0, b1, b2 = f2 * j2[0], f2 * j2[1], f2 * j2[2]
            c0, c1, c2 = f3 * j3[0], f3 * j3[1], f3 * j3[2]
            y0, y1, y2 = _solve_sym3(a0 * a0 + b0 * b0 + c0 * c0 + lam2,
                                     a0 * a1 + b0 * b1 + c0 * c1, a0 * a2 + b0 * b2 + c0 * c2,
                                     a1 * a1 + b1 * b1 + c1 * c1 + lam2,
                                     a1 * a2 + b1 * b2 + c1 * c2,
                                     a2 * a2 + b2 * b2 + c2 * c2 + lam2, e[0], e[1], e[2])
            dq = np.array([a0 * y0 + a1 * y1 + a2 * y2, b0 * y0 + b1 * y1 + b2 * y2,
                           c0 * y0 + c1 * y1 + c2 * y2])
            push = (f > 0) & (((dq < 0) & at_lo) | ((dq > 0) & at_hi))
            if not push.any():
                break
            f[push] = 0.0
        big = np.max(np.abs(dq), axis=0)
        scale = np.minimum(1.0, max_step / np.maximum(big, 1e-300))
        q = np.clip(q + dq * scale, lo, hi)
    return best.T, best_r, iters


def solve_dls_batch(robot: Robot, targets, side: str, q=None, damping: float = 0.003,
                    max_step: float = 0.3, tol_m: float = DEFAULT_TOL_M, max_iters: int = 40,
                    starts: int = 4) -> BatchIKResult:
    """Eq. (1) for N targets at once (numpy over all rows). Each target starts from the nearest
    entry of a fixed table of configurations (by pinch point); rows still above `tol_m` restart
    together from the next `starts - 1` nearest entries, then from the spread starts of
    `solve_dls`'s reach mode; the lowest residual is kept. Legs and base stay at q. No closed-form
    polish: the result is what DLS finds (`starts=1`: the first round only).
    """
    check_side(side)
    _check_params(damping, max_step, tol_m, max_iters)
    t = np.asarray(targets, dtype=float)
    if t.ndim != 2 or t.shape[1] != 3 or not np.all(np.isfinite(t)):
        raise ValueError(f"targets must be an (N, 3) array of finite numbers in metres, got "
                         f"shape {t.shape}" + ("" if t.ndim != 2 or t.shape[1] != 3 else
                                              " with non-finite entries"))
    if not (isinstance(starts, (int, np.integer)) and starts >= 1):
        raise ValueError(f"starts must be a positive integer, got {starts!r}")
    q = _check_q(robot, q)
    sc = _chain_for(robot, side, q)
    idx = _arm_idx(robot, side)
    n = len(t)
    best = np.tile(np.asarray(q[idx], dtype=float).clip(sc.chain.lower, sc.chain.upper), (n, 1))
    best_r = np.full(n, np.inf)
    iters = np.zeros(n, dtype=int)
    lam2 = damping * damping
    if n:
        seed_arm, tree = _batch_seeds(sc)
        _, nn = tree.query(t, k=starts)
        nn = nn.reshape(n, starts)
        best, best_r, iters = _batch_run(sc, seed_arm[nn[:, 0]], t, lam2, max_step, tol_m,
                                         max_iters)
        spread = np.array(_seed_table(sc, sc.upper)[0])
        rounds = [lambda rows: seed_arm[nn[rows, 1:]],
                  lambda rows: np.broadcast_to(spread, (len(rows),) + spread.shape)]
        for init_of in rounds[: (2 if starts > 1 else 0)]:
            todo = np.flatnonzero(best_r > tol_m)
            if not len(todo):
                break
            init = init_of(todo)
            extra = init.shape[1]
            if extra == 0:
                continue
            rows = np.repeat(todo, extra)
            a, r, its = _batch_run(sc, init.reshape(-1, 3), t[rows], lam2, max_step, tol_m,
                                   max_iters)
            np.add.at(iters, rows, its)
            r = r.reshape(len(todo), extra)
            k = np.argmin(r, axis=1)
            rk = r[np.arange(len(todo)), k]
            better = rk < best_r[todo]
            pick = a.reshape(len(todo), extra, 3)[np.arange(len(todo)), k]
            best[todo[better]] = pick[better]
            best_r[todo[better]] = rk[better]
    qs = np.tile(q, (n, 1))
    qs[:, idx] = best
    return BatchIKResult(q=qs, arm_q=best, success=best_r <= tol_m, residual_m=best_r,
                         iterations=iters, side=side)


# --------------------------------------------------------------------------------------------

def solve_bimanual(robot: Robot, left_target, right_target, q=None, solver: str = "dls",
                   **kwargs) -> BimanualResult:
    """Both arms on one configuration: each arm's IK with the other arm's answer carried into q.

    `solver` is "dls" or "qp"; keyword arguments go to that solver.
    """
    fn = {"dls": solve_dls, "qp": solve_qp}.get(solver)
    if fn is None:
        raise ValueError(f"solver must be 'dls' or 'qp', got {solver!r}")
    left = fn(robot, left_target, "left", q, **kwargs)
    right = fn(robot, right_target, "right", left.q, **kwargs)
    left.q = right.q.copy()
    return BimanualResult(q=right.q.copy(), left=left, right=right)
