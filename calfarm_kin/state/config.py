"""`EstimatorConfig`: the base estimator's noise model, each number with unit and source."""

from __future__ import annotations

from dataclasses import dataclass

from calfarm_kin.quantities import check_quantities, quantity, register_table

__all__ = ["EstimatorConfig", "DEFAULT_ESTIMATOR"]


@register_table("estimator")
@dataclass(frozen=True)
class EstimatorConfig:
    """Process and measurement noise of the linear Kalman filter (`state.BaseEstimator`)."""

    process_position_m: float = quantity(
        0.002,
        "m/sqrt(s)",
        "design: base position random walk beyond the integrated velocity (legged_control: "
        "imu_process_noise_position 0.02 at 500 Hz)",
        lo=0.0,
    )
    process_velocity_m_s: float = quantity(
        0.05,
        "m/s/sqrt(s)",
        "design: accelerometer noise and bias integrated into the velocity",
        lo=0.0,
    )
    process_foot_m: float = quantity(
        0.002,
        "m/sqrt(s)",
        "design: a stance foot's slip on the floor",
        lo=0.0,
    )
    foot_position_m: float = quantity(
        0.003,
        "m",
        "design: leg kinematics error of a foot relative to the base (link lengths, encoder "
        "offsets, the sphere foot's roll)",
        lo=0.0,
    )
    foot_velocity_m_s: float = quantity(
        0.05,
        "m/s",
        "design: leg odometry velocity error of a stance foot (joint velocity noise x leg "
        "length, the foot's roll)",
        lo=0.0,
    )
    foot_height_m: float = quantity(
        0.005,
        "m",
        "design: a stance foot on the flat floor (the sphere's height within 5 mm)",
        lo=0.0,
    )
    touchdown_s: float = quantity(
        0.02,
        "s",
        "design: a foot's rows count once it has borne weight this long (the touchdown impact "
        "and slip are over; MIT Cheetah's contact trust window)",
        lo=0.0,
    )
    swing_inflation: float = quantity(
        1.0e4,
        "1",
        "MIT Cheetah / legged_control: a swing foot's noise is made so large that its "
        "measurements carry no weight",
        lo=1.0,
    )

    def __post_init__(self) -> None:
        check_quantities(self)  # the table's ranges: no negative noise, a swing foot inflated


DEFAULT_ESTIMATOR = EstimatorConfig()
