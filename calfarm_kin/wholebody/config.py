"""Options and results of the whole-body planted-stance solver."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from calfarm_kin.errors import CalfarmError
from calfarm_kin.results import Result

__all__ = ["WholeBodyConfig", "WholeBodyResult"]


# clockwise seen from above (placo's polygon constraint takes the inside to the right of each edge)


_PRIORITIES = ("hard", "soft")


_AVOIDANCE = ("retry", "always", "off")


_LIMIT_SLACK = 1e-9  # joint values closer than this outside a limit are clipped silently


_BINDING_Q = 1e-4  # a joint this close to a limit (rad or m) counts as binding


_BINDING_COM_M = 1e-3  # CoM margin this close to the required margin counts as binding


_WORKING_DRIFT_M = 1e-3  # foot drift a step may leave while iterating (removed by the projection)


_PROJECTION_STEPS = 20


@dataclass(frozen=True)
class WholeBodyConfig:
    """Weights, priorities and tolerances of the whole-body problem (defaults measured to work).

    `dt_s` is the step time the velocity limits are applied with: the control period when
    tracking, a trust region (how far each iteration may move) for the offline solve.
    """

    com_margin_m: float = 0.02
    target_weight: float = 10.0
    base_orientation_weight: float = 0.1
    posture_weight: float = 1e-4
    regularization_weight: float = 1e-5
    base_pose_weight: float = 1.0  # only used when a base pose is commanded
    # soft pull of the CoM (xy) toward the centre of the support polygon: spreads the load over
    # the four legs; PD-held legs in MuJoCo tip forward when the trunk hangs over the front feet
    # (analysis/wholebody.py measures it; 0 = off)
    com_centering_weight: float = 0.1
    foot_priority: str = "hard"
    com_priority: str = "hard"
    joint_limits: bool = True
    velocity_limits: bool = True
    dt_s: float = 0.02
    max_iterations: int = 400
    refine_scale: float = 1e-2  # posture and base weights are scaled by this in the last phase
    step_tolerance: float = 1e-7  # converged when the step norm falls below this
    target_tolerance_m: float = 1e-3
    foot_drift_tolerance_m: float = 1e-6
    hold_untargeted_arms: bool = True  # an arm without a target keeps its joints where q has them
    check_collisions: bool = True  # report arm parts touching the robot or the floor as failed
    # "retry": solve without collision constraints, and again with them if the result collides;
    # "always": with them from the start; "off": never (collisions are still reported)
    collision_avoidance: str = "retry"
    collision_margin_m: float = 0.001  # clearance kept by the collision constraints
    collision_trigger_m: float = 0.02  # pairs closer than this enter the QP

    def check(self) -> "WholeBodyConfig":
        """Return self, or raise CalfarmError naming the field that is out of range."""
        for name in (
            "target_weight",
            "base_orientation_weight",
            "posture_weight",
            "regularization_weight",
            "base_pose_weight",
            "dt_s",
            "refine_scale",
            "step_tolerance",
            "target_tolerance_m",
            "foot_drift_tolerance_m",
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CalfarmError(
                    f"WholeBodyConfig.{name} must be a positive finite number, got {v!r}"
                )
        if not (math.isfinite(self.com_centering_weight) and self.com_centering_weight >= 0):
            raise CalfarmError(
                f"WholeBodyConfig.com_centering_weight must be >= 0, "
                f"got {self.com_centering_weight!r}"
            )
        if not (math.isfinite(self.com_margin_m) and self.com_margin_m >= 0):
            raise CalfarmError(
                f"WholeBodyConfig.com_margin_m must be >= 0 m, got {self.com_margin_m!r}"
            )
        for name in ("foot_priority", "com_priority"):
            if getattr(self, name) not in _PRIORITIES:
                raise CalfarmError(
                    f"WholeBodyConfig.{name} must be one of {list(_PRIORITIES)}, "
                    f"got {getattr(self, name)!r}"
                )
        if self.collision_avoidance not in _AVOIDANCE:
            raise CalfarmError(
                f"WholeBodyConfig.collision_avoidance must be one of "
                f"{list(_AVOIDANCE)}, got {self.collision_avoidance!r}"
            )
        if not (0 <= self.collision_margin_m < self.collision_trigger_m):
            raise CalfarmError(
                "WholeBodyConfig needs 0 <= collision_margin_m < collision_trigger_m, "
                f"got {self.collision_margin_m!r}, {self.collision_trigger_m!r}"
            )
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 1):
            raise CalfarmError(
                f"WholeBodyConfig.max_iterations must be an int >= 1, got {self.max_iterations!r}"
            )
        return self


@dataclass
class WholeBodyResult(Result):
    """A whole-body configuration and what it achieves, measured with Pinocchio."""

    q: np.ndarray  # Pinocchio order, within joint limits
    success: bool
    iterations: int
    converged: bool  # the step norm fell below the tolerance
    targets: dict[str, np.ndarray]  # side -> requested pinch point [m]
    target_residuals_m: dict[str, float]  # side -> |pinch point - target|
    foot_drift_m: dict[str, float]  # foot frame -> distance from where it started
    com_margin_m: float  # signed distance of the CoM (xy) inside the polygon
    required_com_margin_m: float
    failed: dict[str, str] = field(default_factory=dict)  # task/constraint name -> why
    binding: list[str] = field(default_factory=list)  # constraints active at q
    solve_time_s: float = 0.0
    qp_time_s: float = 0.0  # time spent inside placo's solve()
    collision_retry: bool = False  # solved again with collision constraints on

    @property
    def max_foot_drift_m(self) -> float:
        return max(self.foot_drift_m.values())

    def report(self) -> str:
        """One human-readable paragraph: success, residuals, and what failed and why."""
        state = "converged" if self.converged else "not converged"
        lines = [
            f"whole-body solve: {'success' if self.success else 'FAILED'} after "
            f"{self.iterations} iterations ({state})"
        ]
        for side, r in self.target_residuals_m.items():
            lines.append(f"  target {side}: residual {r * 1e3:.3f} mm")
        lines.append(
            f"  max foot drift {self.max_foot_drift_m:.2e} m; CoM margin "
            f"{self.com_margin_m * 1e3:.1f} mm "
            f"(required {self.required_com_margin_m * 1e3:.1f} mm)"
        )
        if self.binding:
            lines.append("  binding: " + ", ".join(self.binding))
        for name, why in self.failed.items():
            lines.append(f"  FAILED {name}: {why}")
        return "\n".join(lines)
