"""Input checks, the per-robot chain cache and result building shared by the IK solvers."""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np

from calfarm_kin.design import SIDES
from calfarm_kin.errors import CalfarmError
from calfarm_kin.ik.results import IKResult
from calfarm_kin.kinematics.chain import arm_base_placement, arm_chain
from calfarm_kin.kinematics.scalar import _ScalarChain
from calfarm_kin.model.robot import Robot, check_side

__all__ = ["check_targets"]


_LIMIT_EPS = 1e-9  # joint values this close outside a limit count as on it (then clipped)


_STALL_M = 1e-10  # less residual progress than this for 3 iterations: stationary


_EXACT_M = 1e-8  # residual below which a closed-form candidate counts as exact


_FROZEN_MAX = 64  # chains kept per arm for distinct leg/base configurations (oldest dropped)


_F64 = np.dtype(np.float64)  # native float64 (a byte-swapped one is another dtype object)


_unpack3 = struct.Struct("=3d").unpack_from  # three native doubles at a byte offset


class _ArmCache:
    """What every solve of one arm looks up, kept on the robot (one `Robot.cached` look-up per
    call): the arm's index in q, the chains per frozen leg/base configuration, the base chain."""

    __slots__ = ("idx", "cut", "nq", "chains", "local")

    def __init__(self, robot: Robot, side: str):
        idx = robot.arm_q_indices(check_side(side))
        if np.array_equal(idx, np.arange(idx[0], idx[0] + 3)):
            self.idx = slice(int(idx[0]), int(idx[0]) + 3)
            self.cut = (8 * self.idx.start, 8 * self.idx.stop)  # byte offsets in q.tobytes()
        else:
            self.idx, self.cut = idx, None
        self.nq = int(robot.model.nq)
        self.chains: dict = {}
        self.local = None


_ARM_KEYS = {side: ("ik-arm", side) for side in SIDES}


def _arm_cache(robot: Robot, side: str) -> _ArmCache:
    """This arm's cache on the robot; CalfarmError on a bad side."""
    key = _ARM_KEYS.get(side) if side.__class__ is str else None
    if key is None:
        key = _ARM_KEYS[check_side(side)]  # raises, naming the sides (else a str subclass)
    return robot.cached(key, lambda: _ArmCache(robot, side))


def _chain_for(robot: Robot, side: str, q: np.ndarray) -> _ScalarChain:
    """Cached scalar chain of `side` with legs and base frozen at q (its own arm values ignored)."""
    return _chain_idx(robot, side, q)[0]


def _chain_idx(robot: Robot, side: str, q: np.ndarray, idx=None):
    """(scalar chain, arm index) of `side` with legs and base frozen at q, cached on the robot."""
    ac = _arm_cache(robot, side)
    return _cached_chain(robot, side, ac, q, q.tobytes()), ac.idx


def _cached_chain(robot: Robot, side: str, ac: _ArmCache, q: np.ndarray, q_bytes: bytes):
    """The chain for q's legs and base (q_bytes = q.tobytes()), built on a miss."""
    if ac.cut is not None:
        a, b = ac.cut
        frozen_key = q_bytes[:a] + q_bytes[b:]
    else:
        frozen = q.copy()
        frozen[ac.idx] = 0.0
        frozen_key = frozen.tobytes()
    sc = ac.chains.get(frozen_key)
    if sc is None:
        q = _check_q(robot, q)  # a cached chain vouches for its key's values (see _prepare)
        frozen = q.copy()
        frozen[ac.idx] = 0.0
        sc = _local_chain(robot, side).moved(
            arm_base_placement(robot, side, frozen), lambda: arm_chain(robot, side, frozen)
        )
        if len(ac.chains) >= _FROZEN_MAX:
            ac.chains.pop(next(iter(ac.chains)))
        ac.chains[frozen_key] = sc
    return sc


def _local_chain(robot: Robot, side: str) -> _ScalarChain:
    """Scalar chain of `side` with its arm base at the world origin (cached on the robot)."""
    ac = _arm_cache(robot, side)
    if ac.local is None:
        chain = arm_chain(robot, side)
        ac.local = _ScalarChain(
            dataclasses.replace(chain, base_rotation=np.eye(3), base_translation=np.zeros(3))
        )
    return ac.local


def _arm_idx(robot: Robot, side: str):
    """This arm's (q1, q2, q3) positions in q: a slice when contiguous, else an index array."""
    return _arm_cache(robot, side).idx


def _target_error(target) -> CalfarmError:
    return CalfarmError(f"target must be three finite numbers (x, y, z) in metres, got {target!r}")


def _check_target(target) -> tuple[float, float, float]:
    if target.__class__ is np.ndarray and target.dtype is _F64 and target.shape == (3,):
        x, y, z = target.tolist()
        if math.isfinite(x + y + z):  # the common case; else the checks below say what is wrong
            return x, y, z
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


def check_targets(targets) -> dict[str, tuple[float, float, float]]:
    """{side: (x, y, z)} of a multi-arm call, checked; CalfarmError naming the bad entry."""
    if not isinstance(targets, dict) or not targets:
        raise CalfarmError(
            f"targets must be a non-empty dict {{side: (x, y, z)}} with sides from "
            f"{list(SIDES)}, got {targets!r}"
        )
    out = {}
    for side, target in targets.items():
        if side not in SIDES:
            raise CalfarmError(f"targets has side {side!r}; sides are {list(SIDES)}")
        out[side] = _check_target(target)
    return out


def _check_q(robot: Robot, q) -> np.ndarray:
    if q is None:
        return robot.standing_configuration()
    if (
        type(q) is np.ndarray
        and q.dtype == np.float64
        and q.shape == (robot.model.nq,)
        and math.isfinite(q.dot(q))
    ):
        return q
    return robot.check_q(q)


def _prepare(robot: Robot, target, side: str, q):
    """(target floats, q, scalar chain, arm index, q.tobytes()); CalfarmError on a bad side,
    target or q.

    One cache look-up per call. Fast path: a native float64 q of the right size whose legs and
    base match a cached chain (those values were checked finite when it was built) needs only
    its three arm values checked; anything else goes through `Robot.check_q`.
    """
    key = _ARM_KEYS.get(side) if side.__class__ is str else None  # _arm_cache, inline
    if key is None:
        key = _ARM_KEYS[check_side(side)]  # the side is checked first
    ac = robot.cached(key, lambda: _ArmCache(robot, side))
    g = None
    if target.__class__ is np.ndarray and target.dtype is _F64 and target.shape == (3,):
        g = tuple(target.tolist())  # _check_target's fast path, inline
        if not math.isfinite(g[0] + g[1] + g[2]):
            g = None
    if g is None:
        g = _check_target(target)
    cut = ac.cut
    if q.__class__ is np.ndarray and q.dtype is _F64 and q.shape == (ac.nq,) and cut:
        q_bytes = q.tobytes()
        a, b = cut
        sc = ac.chains.get(q_bytes[:a] + q_bytes[b:])
        if sc is not None:
            x, y, z = _unpack3(q_bytes, a)
            if math.isfinite(x + y + z):
                return g, q, sc, ac.idx, q_bytes
    q = _check_q(robot, q)
    q_bytes = q.tobytes()
    return g, q, _cached_chain(robot, side, ac, q, q_bytes), ac.idx, q_bytes


_CHECKED: set = set()


def _check_params(damping, max_step, tol_m, max_iterations):
    key = (damping, max_step, tol_m, max_iterations)
    if key in _CHECKED:
        return
    for name, v in (("damping", damping), ("max_step", max_step), ("tol_m", tol_m)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise CalfarmError(f"{name} must be a positive finite number, got {v!r}")
    if not (isinstance(max_iterations, (int, np.integer)) and max_iterations >= 1):
        raise CalfarmError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    if len(_CHECKED) < 64:
        _CHECKED.add(key)


def _upper_with_cap(sc: _ScalarChain, slider_cap) -> tuple[float, float, float]:
    if slider_cap is None:
        return sc.upper
    cap = float(slider_cap)
    if not (math.isfinite(cap) and sc.lower[0] <= cap <= sc.upper[0]):
        raise CalfarmError(
            f"slider_cap must be within the slider range [{sc.lower[0]}, "
            f"{sc.upper[0]}] m, got {slider_cap!r}"
        )
    return cap, sc.upper[1], sc.upper[2]


def _clip3(q, lo, hi):
    return tuple(min(max(q[i], lo[i]), hi[i]) for i in range(3))


def _dist(p, g) -> float:
    return math.sqrt((p[0] - g[0]) ** 2 + (p[1] - g[1]) ** 2 + (p[2] - g[2]) ** 2)


def _result(q_bytes, idx, arm, res, tol, iters, side, method, start_res, starts, polish):
    """The IKResult of one solve; its full `q` (q_bytes with the arm set) is built when read."""
    return IKResult._lazy(
        q_bytes,
        idx,
        arm,
        {
            "success": bool(res <= tol),
            "residual_m": float(res),
            "iterations": int(iters),
            "side": side,
            "method": method,
            "start_residual_m": float(start_res),
            "starts": starts,
            "polish": polish,
            "tol_m": tol,
        },
    )
