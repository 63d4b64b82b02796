"""Position IK of one arm's pinch point over (q1, q2, q3): the paper's DLS, a QP, a closed form.

Every solver moves only one side's slider, pitch and yaw, holds legs, base and grippers at the
given q, never returns a configuration outside the joint limits, and reports an `IKResult` whose
`residual_m` is the true distance between the pinch point and the target. Unreachable targets are
not errors: the result is the best effort with `success=False`.

For speed, single solves run on `_ScalarChain`, a scalar float form of `kinematics.ArmChain`
(constants derived from the chain read out of the Pinocchio model, evaluated with `math`; its
`fk_jac_rows` is the numpy form the batched DLS uses), cached per (robot, side, frozen legs and
base). `workspace_distance`, the ground truth for unreachable targets, refines with `ArmChain`
itself and scipy, independently of the solvers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .kinematics import ArmChain, arm_base_placement, arm_chain
from .model import Robot, check_side

__all__ = [
    "IKResult", "BatchIKResult", "BimanualResult", "solve_dls", "solve_qp", "solve_analytic",
    "solve_dls_batch", "solve_bimanual", "workspace_distance", "track_step", "DEFAULT_TOL_M",
]

DEFAULT_TOL_M = 1e-4
_LIMIT_EPS = 1e-9        # joint values this close outside a limit count as on it (then clipped)
_STALL_M = 1e-10         # less residual progress than this for 3 iterations: stationary
_EXACT_M = 1e-8          # residual below which a closed-form candidate counts as exact
_BATCH_STALL = 1            # batched rows stop after this many iterations without progress
_BATCH_GRID = (6, 14, 14)   # batched DLS start table: slider x pitch x yaw samples


@dataclass
class IKResult:
    """One IK answer. `q` is the full configuration; only `side`'s (q1, q2, q3) differ from it."""

    q: np.ndarray
    arm_q: np.ndarray          # (q1 [m], q2 [rad], q3 [rad])
    success: bool              # residual_m <= tol_m
    residual_m: float          # |pinch point - target|
    iterations: int            # solver iterations summed over all starts
    side: str
    solver: str
    start_residual_m: float = math.nan   # residual at the (limit-projected) start
    starts: int = 1                      # starting configurations tried
    polish: str = ""                     # "" | "closed-form" | "boundary-newton": who had the
                                         # last word after the solver's own iterations


@dataclass
class BatchIKResult:
    """N answers of `solve_dls_batch`; row i belongs to target i."""

    q: np.ndarray              # (N, nq)
    arm_q: np.ndarray          # (N, 3)
    success: np.ndarray        # (N,) bool
    residual_m: np.ndarray     # (N,)
    iterations: np.ndarray     # (N,) summed over starts
    side: str
    polish: np.ndarray | None = None   # (N,) "" | "closed-form" | "boundary-newton"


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
        self._chain = chain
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
        (self.ap, self.ax, self.aa), (self.bp, self.bx, self.ba) = parts[0], parts[1]
        self.gp, self.gx, self.ga = parts[2]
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
        m = self.m if abs(self.m) > 1e-9 else 1.0
        k1, k2 = -self.Pa / m, -self.Pb / m
        self.quartic_consts = (k1, k2, k1 * k1, k2 * k2, 2.0 * k1 * k2)
        self.fk, self.fk_jac = self._compile()

    _DIRECTIONS = ("S", "A", "a", "b", "g0")
    _DIRECTION_TUPLES = ("ap", "ax", "aa", "bp", "bx", "ba", "gp", "gx", "ga", "S_t", "A_t",
                         "ac_t", "bc_t", "g0_t")

    @property
    def chain(self) -> ArmChain:
        """The (numpy) ArmChain this scalar chain evaluates, built on first use after `moved`."""
        if self._chain is None:
            self._chain = self._make_chain()
        return self._chain

    def moved(self, base: pin.SE3, make_chain) -> "_ScalarChain":
        """This chain, built with the arm base at the origin, with the arm base placed at `base`.

        Everything but the pitch origin is a direction, so moving the base is one rotation of the
        constants (scalars such as dot products stay): far cheaper than rebuilding the chain.
        """
        new = object.__new__(_ScalarChain)
        new.__dict__.update(self.__dict__)
        new.__dict__.pop("_KT", None)
        rot, t = base.rotation, base.translation
        for name in self._DIRECTIONS:
            setattr(new, name, rot @ getattr(self, name))
        for name in self._DIRECTION_TUPLES:
            setattr(new, name, _v(rot @ np.array(getattr(self, name))))
        new.o = rot @ self.o + t
        new.o_t = _v(new.o)
        new._chain, new._make_chain = None, make_chain
        new.fk, new.fk_jac = new._compile()
        return new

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
    return _chain_idx(robot, side, q)[0]


def _chain_idx(robot: Robot, side: str, q: np.ndarray, idx=None):
    """(cached scalar chain, arm index) of `side` with legs and base frozen at q."""
    if idx is None:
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
        return hit[1], idx
    frozen = q.copy()
    frozen[idx] = 0.0
    sc = _local_chain(robot, side).moved(
        arm_base_placement(robot, side, frozen), lambda: arm_chain(robot, side, frozen))
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = (robot.model, sc)
    return sc, idx


_LOCAL: dict = {}


def _local_chain(robot: Robot, side: str) -> _ScalarChain:
    """Scalar chain of `side` with its arm base at the world origin (cached per model)."""
    key = (id(robot.model), side)
    hit = _LOCAL.get(key)
    if hit is None or hit[0] is not robot.model:
        chain = arm_chain(robot, side)
        local = dataclasses.replace(chain, base_rotation=np.eye(3),
                                    base_translation=np.zeros(3))
        hit = (robot.model, _ScalarChain(local))
        _LOCAL[key] = hit
    return hit[1]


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
    if isinstance(target, np.ndarray):
        if target.shape != (3,):
            raise _target_error(target)
        target = target.tolist()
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
            and math.isfinite(q.dot(q))):
        return q
    return robot.check_q(q)


def _prepare(robot: Robot, target, side: str, q):
    """(target floats, q, scalar chain, arm index); ValueError on a bad side, target or q."""
    idx = _arm_idx(robot, side)             # checks the side first
    g = _check_target(target)
    q = _check_q(robot, q)
    return g, q, _chain_idx(robot, side, q, idx)[0], idx


_CHECKED: set = set()


def _check_params(damping, max_step, tol_m, max_iters):
    key = (damping, max_step, tol_m, max_iters)
    if key in _CHECKED:
        return
    for name, v in (("damping", damping), ("max_step", max_step), ("tol_m", tol_m)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    if not (isinstance(max_iters, (int, np.integer)) and max_iters >= 1):
        raise ValueError(f"max_iters must be a positive integer, got {max_iters!r}")
    if len(_CHECKED) < 64:
        _CHECKED.add(key)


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


def _result(q, idx, arm, res, tol, iters, side, solver, start_res, starts, polish) -> IKResult:
    out = q.copy()
    out[idx] = arm
    return IKResult(q=out, arm_q=np.array(arm), success=bool(res <= tol), residual_m=float(res),
                    iterations=int(iters), side=side, solver=solver,
                    start_residual_m=float(start_res), starts=starts, polish=polish)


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
    q1, q2, q3 = q0
    g0, g1, g2 = g
    lo1, lo2, lo3 = lo
    hi1, hi2, hi3 = hi
    fk_jac = sc.fk_jac
    best_q, best_r = q0, math.inf
    it = stall = 0
    for it in range(1, max_iters + 1):
        p, j1, j2, j3 = fk_jac(q1, q2, q3)
        e0, e1, e2 = g0 - p[0], g1 - p[1], g2 - p[2]
        r = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if r < best_r - _STALL_M:
            stall = 0
        else:
            stall += 1
            if stall >= 3:                  # a stationary point (limit or workspace boundary)
                break
        if r < best_r:
            best_q, best_r = (q1, q2, q3), r
        if r <= tol:
            return best_q, best_r, it - 1
        d1, d2, d3 = _dls_step(j1, j2, j3, e0, e1, e2, lam2, (q1, q2, q3), lo, hi)
        big = max(abs(d1), abs(d2), abs(d3))
        if big < 1e-12:
            break
        if big > max_step:
            s = max_step / big
            d1, d2, d3 = d1 * s, d2 * s, d3 * s
        q1 = min(max(q1 + d1, lo1), hi1)
        q2 = min(max(q2 + d2, lo2), hi2)
        q3 = min(max(q3 + d3, lo3), hi3)
    r = _dist(sc.fk(q1, q2, q3), g)
    if r < best_r:
        best_q, best_r = (q1, q2, q3), r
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
    for s, _ in _analytic_arm(sc, g):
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


def _grad(sc, q, g):
    """Gradient of ½|x(q) − g|², i.e. Jᵀ(x − g), and the residual."""
    p, j1, j2, j3 = sc.fk_jac(*q)
    e0, e1, e2 = p[0] - g[0], p[1] - g[1], p[2] - g[2]
    return ((j1[0] * e0 + j1[1] * e1 + j1[2] * e2, j2[0] * e0 + j2[1] * e1 + j2[2] * e2,
             j3[0] * e0 + j3[1] * e1 + j3[2] * e2), math.sqrt(e0 * e0 + e1 * e1 + e2 * e2))


def _boundary_newton(sc, q, g, lo, hi, iters: int = 40):
    """Projected Newton on ½|x(q) − g|² with the full Hessian (finite differences of the exact
    gradient), for unreachable targets: Gauss-Newton/DLS ignore the curvature term that is large
    when the residual is large, and creep along the workspace boundary. Never increases the
    residual. Returns (q, residual)."""
    h = 1e-7
    gr, r = _grad(sc, q, g)
    for _ in range(iters):
        free = [not ((q[i] <= lo[i] and gr[i] > 0) or (q[i] >= hi[i] and gr[i] < 0))
                for i in range(3)]
        gf = [gr[i] if free[i] else 0.0 for i in range(3)]
        if max(abs(v) for v in gf) < 1e-15:
            break
        H = [[0.0] * 3 for _ in range(3)]
        for k in range(3):
            qk = list(q)
            qk[k] += h
            gk, _ = _grad(sc, qk, g)
            for i in range(3):
                H[i][k] = (gk[i] - gr[i]) / h
        for i in range(3):
            for k in range(3):
                if not (free[i] and free[k]):
                    H[i][k] = 1.0 if i == k else 0.0
        mu = 0.0
        scale = abs(H[0][0]) + abs(H[1][1]) + abs(H[2][2]) + 1e-12
        d = None
        for _ in range(12):                 # Levenberg shift until the Hessian is positive
            m00, m11, m22 = H[0][0] + mu, H[1][1] + mu, H[2][2] + mu
            m01, m02, m12 = 0.5 * (H[0][1] + H[1][0]), 0.5 * (H[0][2] + H[2][0]), \
                0.5 * (H[1][2] + H[2][1])
            if m00 > 0 and m00 * m11 - m01 * m01 > 0 and \
                    m00 * (m11 * m22 - m12 * m12) - m01 * (m01 * m22 - m12 * m02) \
                    + m02 * (m01 * m12 - m11 * m02) > 0:
                y = _solve_sym3(m00, m01, m02, m11, m12, m22, -gf[0], -gf[1], -gf[2])
                d = [y[i] if free[i] else 0.0 for i in range(3)]
                break
            mu = max(2.0 * mu, 1e-6 * scale)
        if d is None:
            d = [-v for v in gf]
        a, improved = 1.0, False
        for _ in range(30):                 # backtracking on the projected step
            qn = _clip3((q[0] + a * d[0], q[1] + a * d[1], q[2] + a * d[2]), lo, hi)
            gn, rn = _grad(sc, qn, g)
            if rn < r:
                improved = True
                break
            a *= 0.5
        if not improved or r - rn < 1e-15:
            if improved:
                q, gr, r = qn, gn, rn
            break
        q, gr, r = qn, gn, rn
    return q, r


def solve_dls(robot: Robot, target, side: str, q=None, mode: str = "reach",
              damping: float = 0.003, max_step: float = 0.3, tol_m: float = DEFAULT_TOL_M,
              max_iters: int = 60, slider_cap: float | None = None,
              polish: bool = True) -> IKResult:
    """Damped least squares on the pinch point, eq. (1) of the paper.

    `damping` is λ [m]; `max_step` caps each iteration's largest joint change (m or rad);
    `max_iters` is per start. mode="track" iterates only from q's arm values (continuous motion);
    mode="reach" also starts from spread-out configurations, nearest pinch point first, and keeps
    the lowest residual; it stops at the first start within `tol_m`. With `polish` (reach only):
    if no start gets within `tol_m` but the closed form says the target is reachable, the nearest
    exact solution is returned (`polish="closed-form"`); if the target is unreachable, projected
    Newton refines the best point towards the nearest reachable one (`polish="boundary-newton"`).
    `slider_cap` [m] bounds the slider during the solve (q1 <= cap) and puts the reach starts'
    slider at the cap, so the solver extends the prismatic axis up to the cap first instead of
    folding the gripper. A start outside the limits is projected onto them.
    """
    if mode not in ("reach", "track"):
        raise ValueError(f"mode must be 'reach' or 'track', got {mode!r}")
    _check_params(damping, max_step, tol_m, max_iters)
    g, q, sc, idx = _prepare(robot, target, side, q)
    lo, hi = sc.lower, _upper_with_cap(sc, slider_cap) if slider_cap is not None else sc.upper
    a, b, c = q[idx].tolist()
    start = (min(max(a, lo[0]), hi[0]), min(max(b, lo[1]), hi[1]), min(max(c, lo[2]), hi[2]))
    start_r = _dist(sc.fk(*start), g)
    lam2 = damping * damping
    how = ""
    if mode == "track":
        best_q, best_r, iters = _dls_run(sc, start, g, lam2, max_step, tol_m, max_iters, lo, hi)
        starts = 1
    else:
        best_q, best_r, iters, starts = _multi_start(_dls_run, sc, start, start_r, g, hi, (
            g, lam2, max_step, tol_m, max_iters, lo, hi), tol_m)
        if best_r > tol_m and polish:
            best_q, best_r, how = _final_polish(sc, g, start, best_q, best_r, lo, hi)
    return _result(q, idx, best_q, best_r, tol_m, iters, side, "dls-" + mode, start_r, starts,
                   how)


def track_step(robot: Robot, q, target, side: str) -> np.ndarray:
    """One tick of the paper's closed-loop tracking: `q` with `side`'s arm moved by track-mode DLS
    from where it is (the signature control loops, the sim and the viewer pass around)."""
    return solve_dls(robot, target, side, q=q, mode="track").q


def _final_polish(sc, g, start, best_q, best_r, lo, hi):
    """Closed-form answer when reachable, projected Newton towards the boundary otherwise."""
    exact = _polish(sc, g, start, hi)
    if exact is not None:
        return exact, _dist(sc.fk(*exact), g), "closed-form"
    qn, rn = _boundary_newton(sc, best_q, g, lo, hi)
    if rn < best_r:
        return qn, rn, "boundary-newton"
    return best_q, best_r, ""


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
             slider_cap: float | None = None, posture_weight: float = 1e-7,
             polish: bool = True) -> IKResult:
    """Differential IK as a QP per iteration: min |J Δq - e|² + λ²|Δq|² + w|q + Δq - q_start|²
    subject to the joint limits and |Δq_i| <= max_step, solved by qpsolvers' `solver`.

    Modes and `slider_cap` as in `solve_dls` (reach: spread starts, keep the best). No
    closed-form polish: a reachable target the QP misses stays a miss; with `polish`, an
    unreachable one gets the projected-Newton refinement of `solve_dls`. A start exactly at a
    limit is fine; a start outside the limits is a ValueError.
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
    args = (g, solver, damping * damping, posture_weight, q_post, max_step, tol_m, max_iters,
            lo, hi)
    if mode == "track":
        best_q, best_r, iters = _qp_run(sc, start, *args)
        starts = 1
    else:
        best_q, best_r, iters, starts = _multi_start(_qp_run, sc, start, start_r, g, hi, args,
                                                     tol_m)
    how = ""
    if mode == "reach" and polish and best_r > tol_m and _polish(sc, g, start, hi) is None:
        qn, rn = _boundary_newton(sc, best_q, g, lo, hi)
        if rn < best_r:
            best_q, best_r, how = qn, rn, "boundary-newton"
    return _result(q, idx, best_q, best_r, tol_m, iters, side, f"qp-{mode}-{solver}", start_r,
                   starts, how)


# --------------------------------------------------------------------------------------------
# Closed form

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
        z = 2.0 * rad * math.cos(math.acos(1.0 if arg > 1.0 else -1.0 if arg < -1.0 else arg)
                                 / 3.0)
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
    if abs(c4) < 1e-13 * scale:           # a root at infinity: the remaining cubic
        r = np.roots([c3, c2, c1, c0])
        return [float(v.real) for v in r if abs(v.imag) < 1e-7 and t_lo <= v.real <= t_hi]
    inv = 1.0 / c4
    b, c, d, e = c3 * inv, c2 * inv, c1 * inv, c0 * inv
    bb = b * b
    p = c - 0.375 * bb
    qq = d - 0.5 * b * c + 0.125 * bb * b
    r = e - 0.25 * b * d + 0.0625 * bb * c - 0.01171875 * bb * bb
    if abs(qq) < 1e-14 * max(1.0, abs(p), abs(r)) ** 1.5:
        pairs = []                          # (linear, constant) of monic quadratics in y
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
    cands = []                              # (phi, cos phi, sin phi, q1)
    if abs(m) > 1e-9:
        k1, k2, Fcc, Fss, Fcs = sc.quartic_consts
        k0 = (Ad - Pg) / m
        u = k0 - dS
        F0 = k0 * k0 - 2.0 * k0 * dS + dd - aa - gg
        Fc = 2.0 * (k1 * u - ag)
        Fs = 2.0 * (k2 * u - bg)
        for t in _real_quartic_roots(F0 - Fc + Fcc, 2.0 * (Fs - Fcs), 2.0 * (F0 - Fcc) + 4.0 * Fss,
                                     2.0 * (Fs + Fcs), F0 + Fc + Fcc, *sc.t_range):
            w = 1.0 / (1.0 + t * t)
            cp, sp = (1.0 - t * t) * w, 2.0 * t * w
            cands.append((2.0 * math.atan(t), cp, sp, k0 + k1 * cp + k2 * sp))
    else:                                   # pitch axis normal to the slider: q3 first, then q1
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
    eps = 1e-6                  # candidates this far out may be a double root's rounding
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
                    s = _refine(sc, s, g)       # near a double root (a singular configuration)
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
    return [_result(q, idx, s, r, DEFAULT_TOL_M, 0, side, "analytic", math.nan, 0, "")
            for s, r in _analytic_arm(sc, g)]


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
        return 0.0, np.array(sols[0][0])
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

class _SeedTable:
    """Start table of the batched DLS: configurations on a grid, their pinch points in a k-d tree,
    and a voxel look-up (cell -> nearest table entry to the cell centre) for the first round,
    which costs a few numpy operations instead of a tree query per target."""

    def __init__(self, sc: _ScalarChain, cell_m: float = 0.01):
        from scipy.spatial import cKDTree

        lo, hi = sc.chain.lower, sc.chain.upper
        axes = [np.linspace(lo[i], hi[i], n + 2)[1:-1] for i, n in enumerate(_BATCH_GRID)]
        self.arm = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        pts = sc.chain.fk(self.arm)
        self.tree = cKDTree(pts)
        self.origin = pts.min(axis=0) - 0.05
        self.cell = cell_m
        self.shape = np.ceil((pts.max(axis=0) + 0.05 - self.origin) / cell_m).astype(int) + 1
        centres = self.origin + (np.stack(np.meshgrid(*[np.arange(k) for k in self.shape],
                                                      indexing="ij"), axis=-1).reshape(-1, 3)
                                 + 0.5) * cell_m
        self.lut = self.tree.query(centres)[1].reshape(tuple(self.shape))

    def first(self, targets: np.ndarray) -> np.ndarray:
        """Index of the table entry nearest each target's cell centre (clamped to the table)."""
        ijk = np.floor((targets - self.origin) / self.cell).astype(int)
        np.clip(ijk, 0, self.shape - 1, out=ijk)
        return self.lut[ijk[:, 0], ijk[:, 1], ijk[:, 2]]


def _batch_seeds(sc: _ScalarChain) -> _SeedTable:
    hit = sc.__dict__.get("_batch_seeds")
    if hit is None:
        hit = _SeedTable(sc)
        sc.__dict__["_batch_seeds"] = hit
    return hit


def _batch_run(sc: _ScalarChain, arm, g, lam2, max_step, tol, max_iters, tail: int = 16):
    """Vectorised eq. (1) from arm (M,3) towards g (M,3); returns best arm, residual, iterations.

    Row layout (3, M) throughout; a row stops when within tol or when its residual has not
    improved for `_BATCH_STALL` iterations in a row. Joints pushing past a limit drop out of the step (active set). Once
    `tail` rows or fewer are left, they finish on the scalar path (same iteration, no numpy
    overhead per call).
    """
    lo, hi = sc.chain.lower[:, None], sc.chain.upper[:, None]
    S0, S1, S2 = sc.S_t
    SS = (S0 * S0 + lam2, S0 * S1, S0 * S2, S1 * S1 + lam2, S1 * S2, S2 * S2 + lam2)
    n = len(arm)
    best = arm.T.copy()
    best_r = np.full(n, np.inf)
    iters = np.zeros(n, dtype=int)
    act = np.arange(n)
    q = arm.T.copy()
    gt = np.ascontiguousarray(g.T)
    stall = np.zeros(n, dtype=int)
    for it in range(max_iters + 1):
        if len(act) <= tail and it < max_iters:
            lo_t, hi_t = sc.lower, sc.upper
            for j, row in enumerate(act.tolist()):
                gj = (float(gt[0, row]), float(gt[1, row]), float(gt[2, row]))
                qj, rj, nj = _dls_run(sc, (float(q[0, j]), float(q[1, j]), float(q[2, j])), gj,
                                      lam2, max_step, tol, max_iters - it, lo_t, hi_t)
                iters[row] += nj
                if rj < best_r[row]:
                    best[:, row] = qj
                    best_r[row] = rj
            break
        p, j2, j3 = sc.fk_jac_rows(q[0], q[1], q[2])
        e = gt[:, act] - p
        r = np.sqrt((e * e).sum(axis=0))
        prev = best_r[act]
        better = r < prev
        ab = act[better]
        best[:, ab] = q[:, better]
        best_r[ab] = r[better]
        stall = np.where(r < prev - _STALL_M, 0, stall + 1)
        keep = (r > tol) & (stall < _BATCH_STALL)
        if not keep.any():
            break
        if not keep.all():
            act, q, j2, j3, e = act[keep], q[:, keep], j2[:, keep], j3[:, keep], e[:, keep]
            stall = stall[keep]
        iters[act] += 1
        b0, b1, b2 = j2
        c0, c1, c2 = j3
        y0, y1, y2 = _solve_sym3(SS[0] + b0 * b0 + c0 * c0, SS[1] + b0 * b1 + c0 * c1,
                                 SS[2] + b0 * b2 + c0 * c2, SS[3] + b1 * b1 + c1 * c1,
                                 SS[4] + b1 * b2 + c1 * c2, SS[5] + b2 * b2 + c2 * c2,
                                 e[0], e[1], e[2])
        dq = np.array([S0 * y0 + S1 * y1 + S2 * y2, b0 * y0 + b1 * y1 + b2 * y2,
                       c0 * y0 + c1 * y1 + c2 * y2])
        push = ((dq < 0) & (q <= lo)) | ((dq > 0) & (q >= hi))
        if push.any():                      # rare: redo those rows with the active set
            rows = np.flatnonzero(push.any(axis=0))
            f = np.ones((3, len(rows)))
            qr, er, jr2, jr3 = q[:, rows], e[:, rows], j2[:, rows], j3[:, rows]
            for _ in range(3):
                f1, f2, f3 = f
                a0, a1, a2 = f1 * S0, f1 * S1, f1 * S2
                b0, b1, b2 = f2 * jr2[0], f2 * jr2[1], f2 * jr2[2]
                c0, c1, c2 = f3 * jr3[0], f3 * jr3[1], f3 * jr3[2]
                y0, y1, y2 = _solve_sym3(a0 * a0 + b0 * b0 + c0 * c0 + lam2,
                                         a0 * a1 + b0 * b1 + c0 * c1, a0 * a2 + b0 * b2 + c0 * c2,
                                         a1 * a1 + b1 * b1 + c1 * c1 + lam2,
                                         a1 * a2 + b1 * b2 + c1 * c2,
                                         a2 * a2 + b2 * b2 + c2 * c2 + lam2, er[0], er[1], er[2])
                dr = np.array([a0 * y0 + a1 * y1 + a2 * y2, b0 * y0 + b1 * y1 + b2 * y2,
                               c0 * y0 + c1 * y1 + c2 * y2])
                pr = (f > 0) & (((dr < 0) & (qr <= lo)) | ((dr > 0) & (qr >= hi)))
                if not pr.any():
                    break
                f[pr] = 0.0
            dq[:, rows] = dr
        big = np.abs(dq).max(axis=0)
        np.clip(q + dq * np.minimum(1.0, max_step / np.maximum(big, 1e-300)), lo, hi, out=q)
    return best.T, best_r, iters


def solve_dls_batch(robot: Robot, targets, side: str, q=None, damping: float = 0.003,
                    max_step: float = 0.3, tol_m: float = DEFAULT_TOL_M, max_iters: int = 40,
                    starts: int = 4, polish: bool = True) -> BatchIKResult:
    """Eq. (1) for N targets at once (numpy over all rows). Each target starts from the table
    entry nearest its voxel (a fixed table of configurations, by pinch point); rows still above
    `tol_m` restart together from the `starts` nearest entries, then from the spread starts of
    `solve_dls`'s reach mode; the lowest residual is kept (`starts=1`: the first round only).
    Legs and base stay at q. With `polish`, rows that still miss get `solve_dls`'s final polish
    one by one (closed form when reachable, projected Newton towards the boundary otherwise);
    `BatchIKResult.polish` says which.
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
        table = _batch_seeds(sc)
        best, best_r, iters = _batch_run(sc, table.arm[table.first(t)], t, lam2, max_step,
                                         tol_m, max_iters)
        spread = np.array(_seed_table(sc, sc.upper)[0])

        def nearest(rows):
            nn = table.tree.query(t[rows], k=starts)[1].reshape(len(rows), starts)
            return table.arm[nn]

        rounds = [nearest, lambda rows: np.broadcast_to(spread, (len(rows),) + spread.shape)]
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
    how = np.full(n, "", dtype=object)
    if polish:
        for i in np.flatnonzero(best_r > tol_m).tolist():
            g = (float(t[i, 0]), float(t[i, 1]), float(t[i, 2]))
            qi = (float(best[i, 0]), float(best[i, 1]), float(best[i, 2]))
            qi, ri, how[i] = _final_polish(sc, g, qi, qi, float(best_r[i]), sc.lower, sc.upper)
            best[i], best_r[i] = qi, ri
    qs = np.tile(q, (n, 1))
    qs[:, idx] = best
    return BatchIKResult(q=qs, arm_q=best, success=best_r <= tol_m, residual_m=best_r,
                         iterations=iters, side=side, polish=how)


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
