"""Results of the position-IK solvers."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ['DEFAULT_TOL_M', 'IKResult', 'BatchIKResult', 'BimanualResult']


DEFAULT_TOL_M = 1e-4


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
