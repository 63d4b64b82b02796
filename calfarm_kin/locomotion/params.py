"""`LocoConfig`: the numbers of the walking controller and the learned-policy path, each with unit
and source (group "locomotion" of `parameter_table()`).

`loco_param(name)` reads a default at call time; `LOCO_PARAMETERS` lists the same rows.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from calfarm_kin.quantities import close_names, quantity, register_table

__all__ = [
    "LocoConfig",
    "DEFAULT_LOCO",
    "LocoParam",
    "LOCO_PARAMETERS",
    "loco_param",
    "loco_parameter_table",
]


@register_table("locomotion")
@dataclass(frozen=True)
class LocoConfig:
    """Gait, balance-QP gains, command limits, fall test, payload and policy numbers."""

    # --- gait
    gait_period_s: float = quantity(
        0.5,
        "s",
        "choice: trot cycle 0.5 s (two 0.25 s swings, 12.5 control ticks each at 50 Hz); Go2's "
        "own trot runs 0.4-0.5 s",
    )
    duty_factor: float = quantity(
        0.5,
        "1",
        "trot: each diagonal pair in stance half the cycle",
    )
    swing_clearance_m: float = quantity(
        0.11,
        "m",
        "measured: swing apex 11 cm above the line between lift-off and touchdown (Go2 default "
        "trot foot raise 0.08 m); blind over a 6 cm step met at seeded distances 10/10 (9 cm: "
        "9/10, 7 cm: 19/20 at one distance)",
    )
    flat_clearance_m: float = quantity(
        0.07,
        "m",
        "choice: swing apex of the skills' flat-floor walker (`WalkerOptions.flat_floor`), the "
        "one their planted stances were tuned on",
    )
    swing_lift_fraction: float = quantity(
        0.15,
        "1",
        "measured: a swing foot lifts for the first 15 % of the swing before it moves forward, "
        "and lowers for the last 15 %: blind over a 6 cm step 10/10 (moving all the way "
        "tripped 5/10, 10 % 1/5)",
    )
    lift_fade_m_s: float = quantity(
        0.6,
        "m/s",
        "choice: the lift-first swing is whole up to 0.6 m/s and fades out by 1.2 m/s",
    )
    stand_speed_m_s: float = quantity(
        0.5,
        "m/s",
        "choice: on a zero command the feet plant at the first touchdown with the base slower "
        "than this (the planted stance brings it to rest)",
    )
    step_up_error_m_s: float = quantity(
        0.4,
        "m/s",
        "choice: pushed off the commanded velocity by more than this, the trot steps faster",
    )
    step_up_rate: float = quantity(
        2.0,
        "1",
        "measured: the gait clock runs up to 2x faster (at twice step_up_error_m_s); a 1.5 m/s "
        "lateral kick at 0.5 m/s, 10 phases: 2 falls (1.5x: 5, a fixed clock: 7)",
    )
    carry_gait_period_s: float = quantity(
        0.7,
        "s",
        "measured: with a 0.5 kg box in a gripper the 0.5 s trot shakes it out of the pads in "
        "~5 s, a 0.7 s trot keeps it ~2x longer; a 1 s trot holds it but falls under random "
        "commands",
    )
    carry_clearance_m: float = quantity(
        0.04,
        "m",
        "measured with carry_gait_period_s (same runs)",
    )
    raibert_gain_s: float = quantity(
        0.18,
        "s",
        "capture-point gain sqrt(h/g) at h = 0.31 m (Raibert 1986; MIT Cheetah 3 footholds)",
    )
    foothold_max_offset_m: float = quantity(
        0.12,
        "m",
        "choice: footholds kept within 12 cm of the hip's nominal spot (leg workspace)",
    )
    # --- blind ground sensing (`ground.py`)
    touchdown_force_n: float = quantity(
        15.0,
        "N",
        "measured: a foot sensor above 15 N, or 3 sigma of its stated noise if more, has touched "
        "down (a trotting stance foot bears ~75 N); a second reading to confirm it cost 3/10 "
        "falls over a 6 cm step",
    )
    reach_down_m: float = quantity(
        0.01,
        "m",
        "measured: a swing aims 1 cm below the ground it expects, so it lands by touch (2 cm "
        "landed harder: the estimate's velocity error on a harsh-state turn 0.058 m/s, not 0.05)",
    )
    probe_speed_m_s: float = quantity(
        0.4,
        "m/s",
        "choice: a foot that found no ground at its planned touchdown reaches down this fast",
    )
    probe_depth_m: float = quantity(
        0.12,
        "m",
        "choice: and at most this far below where it expected the ground (a 6-10 cm step down)",
    )
    terrain_lean: float = quantity(
        0.7,
        "1",
        "choice: the body pitches / rolls by 0.7 of the ground plane's slope (legs keep their "
        "range on a 15 deg slope)",
    )
    ground_filter_s: float = quantity(
        0.15,
        "s",
        "choice: time constant of the ground plane the base height and lean follow",
    )
    # --- body feedback of the balance QP (accelerations per unit error)
    kp_height_1_s2: float = quantity(
        120.0,
        "1/s^2",
        "choice: base height loop, ~1.7 Hz",
    )
    kd_height_1_s: float = quantity(
        20.0,
        "1/s",
        "choice: ~critically damped height loop",
    )
    kp_xy_1_s2: float = quantity(
        20.0,
        "1/s^2",
        "choice: base position loop on the integrated command",
    )
    kd_xy_1_s: float = quantity(
        6.0,
        "1/s",
        "choice: base velocity tracking",
    )
    kp_att_1_s2: float = quantity(
        150.0,
        "1/s^2",
        "choice: roll / pitch / yaw loop",
    )
    kd_att_1_s: float = quantity(
        18.0,
        "1/s",
        "choice: ~critically damped attitude loop",
    )
    max_pos_error_m: float = quantity(
        0.05,
        "m",
        "choice: the desired base never runs ahead > 5 cm",
    )
    max_yaw_error_rad: float = quantity(
        0.2,
        "rad",
        "choice: the desired yaw never runs ahead > 0.2",
    )
    # --- contact forces
    qp_friction: float = quantity(
        0.3,
        "1",
        "choice: friction pyramid of the QP below the lowest floor friction walked (0.4)",
    )
    fz_min_n: float = quantity(
        3.0,
        "N",
        "choice: stance feet keep pressing (no unloading)",
    )
    fz_max_n: float = quantity(
        160.0,
        "N",
        "choice: ~ the calf torque limit 45 N m over 0.28 m",
    )
    qp_regularisation: float = quantity(
        0.0001,
        "1",
        "choice: small force-norm penalty of the QP",
    )
    # --- command limits of the controller (clipped and reported beyond)
    vx_max_m_s: float = quantity(
        0.6,
        "m/s",
        "choice: forward/backward speed the trot is tuned for",
    )
    vy_max_m_s: float = quantity(
        0.3,
        "m/s",
        "choice: lateral speed limit",
    )
    wz_max_rad_s: float = quantity(
        1.0,
        "rad/s",
        "choice: yaw-rate limit",
    )
    carry_vx_max_m_s: float = quantity(
        0.3,
        "m/s",
        "choice: command limits of the carry trot",
    )
    carry_vy_max_m_s: float = quantity(
        0.15,
        "m/s",
        "choice: command limits of the carry trot",
    )
    carry_wz_max_rad_s: float = quantity(
        0.5,
        "rad/s",
        "choice: command limits of the carry trot",
    )
    cmd_accel_m_s2: float = quantity(
        1.0,
        "m/s^2",
        "choice: commands ramp at 1 m/s^2 (1 rad/s^2)",
    )
    # --- falls
    fall_height_m: float = quantity(
        0.16,
        "m",
        "choice: base below 16 cm = fallen (stance 0.33 m)",
    )
    fall_tilt_rad: float = quantity(
        1.0,
        "rad",
        "choice: body tilted > 57 deg = fallen",
    )
    # --- payload (the paper's basket carry stands for a 0.5 kg object in one gripper)
    payload_box_half_m: float = quantity(
        0.015,
        "m",
        "choice: 30 mm cube, fits the 40 mm gripper",
    )
    # --- learned-policy path (paper Sec. IV-B / V-A)
    policy_hz: float = quantity(
        50.0,
        "Hz",
        "paper Sec. IV-B: actions applied at 50 Hz",
    )
    policy_physics_hz: float = quantity(
        200.0,
        "Hz",
        "paper Sec. V-A: 200 Hz physics, decimation 4",
    )
    policy_episode_s: float = quantity(
        20.0,
        "s",
        "paper Sec. V-A: 20 s episodes",
    )
    action_scale_rad: float = quantity(
        0.25,
        "rad",
        "assumption: residual scale of Isaac Lab's velocity task (not stated in the paper)",
    )
    rand_friction_min: float = quantity(
        0.3,
        "1",
        "paper Sec. V-A: friction randomised in [0.3, 1.2]",
    )
    rand_friction_max: float = quantity(
        1.2,
        "1",
        "paper Sec. V-A",
    )
    rand_restitution_min: float = quantity(
        0.0,
        "1",
        "paper Sec. V-A: restitution in [0, 0.15]",
    )
    rand_restitution_max: float = quantity(
        0.15,
        "1",
        "paper Sec. V-A",
    )
    rand_base_mass_min_kg: float = quantity(
        -1.0,
        "kg",
        "paper Sec. V-A: added base mass [-1, +3] kg",
    )
    rand_base_mass_max_kg: float = quantity(
        3.0,
        "kg",
        "paper Sec. V-A",
    )


DEFAULT_LOCO = LocoConfig()


@dataclass(frozen=True)
class LocoParam:
    name: str
    value: float
    unit: str
    source: str


LOCO_PARAMETERS: tuple[LocoParam, ...] = tuple(
    LocoParam(f.name, getattr(DEFAULT_LOCO, f.name), f.metadata["unit"], f.metadata["source"])
    for f in dataclasses.fields(LocoConfig)
)

_NAMES = tuple(p.name for p in LOCO_PARAMETERS)
_NAME_SET = frozenset(_NAMES)  # a hashed look-up: the walker reads ~25 parameters per tick


def loco_param(name: str) -> float:
    """Value (SI units) of a locomotion parameter; KeyError names close ones."""
    if name not in _NAME_SET:
        raise KeyError(f"unknown locomotion parameter {name!r}{close_names(name, _NAMES)}")
    value: float = getattr(DEFAULT_LOCO, name)
    return value


def loco_parameter_table() -> list[dict[str, str | float]]:
    return [dict(name=p.name, value=p.value, unit=p.unit, source=p.source) for p in LOCO_PARAMETERS]
