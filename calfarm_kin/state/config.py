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
        0.4,
        "m/s",
        "measured: leg odometry velocity of a stance foot, slip included (a trotting sphere "
        "foot slides ~40 mm/s); recorded runs replayed, docs/robot.md: at 0.05 m/s the "
        "velocity rows carried the slip into the position, 8 cm over a cabinet approach",
        lo=0.0,
    )
    foot_height_m: float = quantity(
        0.005,
        "m",
        "design: a stance foot on the flat floor (the sphere's height within 5 mm)",
        lo=0.0,
    )
    uneven_foot_height_m: float = quantity(
        1.0,
        "m",
        "design: told the ground is not flat (a terrain scene), the stance feet's height rows "
        "carry no weight: the height is leg odometry alone (drifts ~3 cm/m)",
        lo=0.0,
    )
    touchdown_s: float = quantity(
        0.1,
        "s",
        "measured: a foot's rows count once it has borne weight this long (MIT Cheetah's "
        "contact trust window): 60 % of the slip is in the first fifth of the 0.25 s stance; "
        "recorded runs replayed, docs/robot.md: 8.4 cm drift at 0.02 s, 1 cm at 0.1 s",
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
