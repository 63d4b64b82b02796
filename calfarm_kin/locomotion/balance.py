"""Balance QP on the centroidal dynamics: stance-foot forces that make a desired body wrench.

min ||A f - w||^2_S + reg ||f||^2 over the forces f of the stance feet, subject to a friction
pyramid |fx|, |fy| <= mu fz and fz in [fz_min, fz_max]; A maps foot forces to the net force and
the moment about the centre of mass. Solved by daqp through qpsolvers (proxqp as a fallback).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.locomotion.params import loco_param

try:
    import daqp as _daqp
except ImportError:  # qpsolvers' proxqp then
    _daqp = None

__all__ = ["BalanceResult", "BalanceQP", "balance_qp", "wrench_matrix"]

_WEIGHTS = np.array([1.0, 1.0, 10.0, 20.0, 20.0, 10.0])  # z force and roll/pitch moments first


@dataclass
class BalanceResult:
    # (4, 3) world-frame ground reaction force on each foot (0 in swing)
    forces_n: NDArray[np.float64]
    wrench_error: NDArray[np.float64]  # (6,) A f - w
    solved: bool


def wrench_matrix(r_feet: ArrayLike) -> NDArray[np.float64]:
    """(6, 3k) map from k foot forces to [net force; moment about the CoM]; r_feet (k, 3)."""
    r = np.asarray(r_feet, float).reshape(-1, 3)
    a = np.zeros((6, 3 * len(r)))
    for axis in range(3):
        a[axis, axis::3] = 1.0
    _set_moment_rows(a, r)
    return a


def _set_moment_rows(a: NDArray[np.float64], r: NDArray[np.float64]) -> None:
    """Write [skew(r_1) ... skew(r_k)] into rows 3-5 of `a` (6, 3k) (their zeros stay)."""
    a[3, 1::3], a[3, 2::3] = -r[:, 2], r[:, 1]
    a[4, 0::3], a[4, 2::3] = r[:, 2], -r[:, 0]
    a[5, 0::3], a[5, 1::3] = -r[:, 1], r[:, 0]


class _Pattern:
    """The parts of the QP one stance pattern fixes: which feet, the friction pyramid, the
    bounds (as daqp takes them), the regularisation; and the wrench matrix, rewritten per call."""

    def __init__(
        self, stance: NDArray[np.bool_], mu: float, fmin: float, fmax: float, reg: float
    ) -> None:
        self.idx = np.flatnonzero(stance)
        k = len(self.idx)
        self.k = k
        self.reg = reg * np.eye(3 * k)
        g = np.zeros((4 * k, 3 * k))
        for i in range(k):
            for j, (axis, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
                g[4 * i + j, 3 * i + axis] = sign
                g[4 * i + j, 3 * i + 2] = -mu
        self.g = g
        self.lb = np.tile([-mu * fmax, -mu * fmax, fmin], k)
        self.ub = np.tile([mu * fmax, mu * fmax, fmax], k)
        self.daqp_upper = np.concatenate([self.ub, np.zeros(4 * k)])
        self.daqp_lower = np.concatenate([self.lb, np.full(4 * k, -1e30)])
        self.daqp_sense = np.zeros(7 * k, dtype=np.int32)
        self.a = wrench_matrix(np.zeros((k, 3)))


class BalanceQP:
    """`balance_qp` with the constant parts of each stance pattern built once (the walker
    solves one every tick and meets two or three patterns). mu, fz_min_n, fz_max_n of None
    read the parameters at each call, as `balance_qp` does."""

    def __init__(
        self,
        *,
        mu: float | None = None,
        fz_min_n: float | None = None,
        fz_max_n: float | None = None,
        solver: str = "daqp",
    ) -> None:
        self.mu, self.fz_min_n, self.fz_max_n, self.solver = mu, fz_min_n, fz_max_n, solver
        self._patterns: dict[tuple[bytes, float, float, float, float], _Pattern] = {}

    def _pattern(self, stance: ArrayLike) -> _Pattern:
        mu = loco_param("qp_friction") if self.mu is None else self.mu
        fmin = loco_param("fz_min_n") if self.fz_min_n is None else self.fz_min_n
        fmax = loco_param("fz_max_n") if self.fz_max_n is None else self.fz_max_n
        reg = loco_param("qp_regularisation")
        bools = np.asarray(stance, bool)
        key = (bools.tobytes(), mu, fmin, fmax, reg)
        pattern = self._patterns.get(key)
        if pattern is None:
            pattern = self._patterns[key] = _Pattern(bools, mu, fmin, fmax, reg)
        return pattern

    def solve(self, r_feet: ArrayLike, stance: ArrayLike, wrench: ArrayLike) -> BalanceResult:
        """Forces for the stance feet (bools `stance` (4,)) given foot positions relative to the
        CoM (4, 3); `wrench` (6,) as in `balance_qp`."""
        pat = self._pattern(stance)
        forces = np.zeros((4, 3))
        w = np.asarray(wrench, float)
        k = pat.k
        if k == 0:
            return BalanceResult(forces, -w, False)
        a = pat.a
        _set_moment_rows(a, np.asarray(r_feet, float)[pat.idx])
        a_ts = a.T * _WEIGHTS
        p = a_ts @ a + pat.reg
        q = -a_ts @ w
        f: NDArray[np.float64] | None = None
        if self.solver == "daqp":
            f = _solve_daqp(p, q, pat)
        if f is None:
            f = qpsolvers.solve_qp(
                p,
                q,
                pat.g,
                np.zeros(4 * k),
                lb=pat.lb,
                ub=pat.ub,
                solver="proxqp" if self.solver == "daqp" else self.solver,
            )
        solved = f is not None
        if f is None:  # fall back to an even vertical split of the weight
            f = np.tile([0.0, 0.0, max(w[2], 0.0) / k], k)
        forces[pat.idx] = f.reshape(k, 3)
        return BalanceResult(forces, a @ f - w, solved)


def _solve_daqp(
    p: NDArray[np.float64], q: NDArray[np.float64], pat: _Pattern
) -> NDArray[np.float64] | None:
    """daqp directly (no qpsolvers conversion: this QP runs every control tick); None if absent."""
    if _daqp is None:
        return None
    x, _, flag, _ = _daqp.solve(p, q, pat.g, pat.daqp_upper, pat.daqp_lower, pat.daqp_sense)
    return np.asarray(x) if flag >= 1 else None


def balance_qp(
    r_feet: ArrayLike,
    stance: ArrayLike,
    wrench: ArrayLike,
    *,
    mu: float | None = None,
    fz_min_n: float | None = None,
    fz_max_n: float | None = None,
    solver: str = "daqp",
) -> BalanceResult:
    """Forces for the stance feet (bools `stance` (4,)) given foot positions relative to the CoM.

    `wrench` (6,) is the desired [force; moment about the CoM] the feet must apply to the body,
    gravity included (standing still: [0, 0, m g, 0, 0, 0]). Builds the QP afresh; a caller
    solving every tick keeps a `BalanceQP`.
    """
    qp = BalanceQP(mu=mu, fz_min_n=fz_min_n, fz_max_n=fz_max_n, solver=solver)
    return qp.solve(r_feet, stance, wrench)
