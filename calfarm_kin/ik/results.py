"""Results of the position-IK solvers."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from calfarm_kin.results import Result

__all__ = ["DEFAULT_TOL_M", "IKResult", "BatchIKResult", "BimanualResult"]

DEFAULT_TOL_M = 1e-4


@dataclass
class IKResult(Result):
    """One IK answer. `q` is the full configuration; only `side`'s (q1, q2, q3) differ from it."""

    q: np.ndarray
    arm_q: np.ndarray  # (q1 [m], q2 [rad], q3 [rad])
    success: bool  # residual_m <= tol_m
    residual_m: float  # |pinch point - target|
    iterations: int  # solver iterations summed over all starts
    side: str
    method: str  # "dls-reach" | "dls-track" | "qp-reach" | "qp-track" | "analytic"
    start_residual_m: float = math.nan  # residual at the (limit-projected) start
    starts: int = 1  # starting configurations tried
    polish: str = ""  # "" | "closed-form" | "boundary-newton": who had the
    # last word after the solver's own iterations
    tol_m: float = DEFAULT_TOL_M

    def report(self) -> str:
        """One line: reached or not, by how much, after what."""
        verdict = "reached" if self.success else "NOT reached"
        how = f", polished by {self.polish}" if self.polish else ""
        return (
            f"{self.method} {self.side}: target {verdict}, residual {self.residual_m * 1e3:.3f}"
            f" mm (tolerance {self.tol_m * 1e3:.3f} mm) after {self.iterations} iterations "
            f"from {self.starts} start(s){how}; arm q = "
            f"({self.arm_q[0]:.4f} m, {self.arm_q[1]:.4f} rad, {self.arm_q[2]:.4f} rad)"
        )


@dataclass
class BatchIKResult(Result):
    """N answers of `solve_dls_batch`; row i belongs to target i."""

    q: np.ndarray  # (N, nq)
    arm_q: np.ndarray  # (N, 3)
    success: np.ndarray  # (N,) bool
    residual_m: np.ndarray  # (N,)
    iterations: np.ndarray  # (N,) summed over starts
    side: str
    polish: np.ndarray | None = None  # (N,) "" | "closed-form" | "boundary-newton"
    tol_m: float = DEFAULT_TOL_M

    def report(self) -> str:
        n = len(self.success)
        ok = int(np.count_nonzero(self.success))
        worst = float(np.max(self.residual_m)) if n else 0.0
        return (
            f"batched DLS {self.side}: {ok}/{n} targets reached (tolerance "
            f"{self.tol_m * 1e3:.3f} mm), largest residual {worst * 1e3:.3f} mm"
        )


@dataclass
class BimanualResult(Result):
    """Both arms solved on one configuration; `q` carries both answers, `arms[side]` each one."""

    q: np.ndarray
    arms: dict[str, IKResult]
    success: bool = field(init=False)

    def __post_init__(self):
        self.success = bool(all(r.success for r in self.arms.values()))

    @property
    def left(self) -> IKResult:
        return self.arms["left"]

    @property
    def right(self) -> IKResult:
        return self.arms["right"]

    def report(self) -> str:
        return "\n".join(r.report() for r in self.arms.values())
