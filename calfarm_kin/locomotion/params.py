"""Design numbers of the walking controller and the learned-policy path: value, unit, source.

Same (value, unit, source) style as `calfarm_kin.design`; the lead may fold this table into it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["LocoParam", "LOCO_PARAMETERS", "loco_param", "loco_parameter_table"]


@dataclass(frozen=True)
class LocoParam:
    name: str
    value: float
    unit: str
    source: str


LOCO_PARAMETERS: tuple[LocoParam, ...] = (
    # --- gait
    LocoParam(
        "gait_period_s",
        0.5,
        "s",
        "choice: trot cycle 0.5 s (two 0.25 s swings, 12.5 control ticks each at 50 Hz); "
        "Go2's own trot runs 0.4-0.5 s",
    ),
    LocoParam("duty_factor", 0.5, "1", "trot: each diagonal pair in stance half the cycle"),
    LocoParam(
        "swing_clearance_m",
        0.07,
        "m",
        "choice: swing apex 7 cm above the floor (Go2 default trot foot raise 0.08 m)",
    ),
    LocoParam(
        "raibert_gain_s",
        0.18,
        "s",
        "capture-point gain sqrt(h/g) at h = 0.31 m (Raibert 1986; MIT Cheetah 3 footholds)",
    ),
    LocoParam(
        "foothold_max_offset_m",
        0.12,
        "m",
        "choice: footholds kept within 12 cm of the hip's nominal spot (leg workspace)",
    ),
    # --- body feedback of the balance QP (accelerations per unit error)
    LocoParam("kp_height_1_s2", 120.0, "1/s^2", "choice: base height loop, ~1.7 Hz"),
    LocoParam("kd_height_1_s", 20.0, "1/s", "choice: ~critically damped height loop"),
    LocoParam("kp_xy_1_s2", 20.0, "1/s^2", "choice: base position loop on the integrated command"),
    LocoParam("kd_xy_1_s", 6.0, "1/s", "choice: base velocity tracking"),
    LocoParam("kp_att_1_s2", 150.0, "1/s^2", "choice: roll / pitch / yaw loop"),
    LocoParam("kd_att_1_s", 18.0, "1/s", "choice: ~critically damped attitude loop"),
    LocoParam("max_pos_error_m", 0.05, "m", "choice: the desired base never runs ahead > 5 cm"),
    LocoParam("max_yaw_error_rad", 0.2, "rad", "choice: the desired yaw never runs ahead > 0.2"),
    # --- contact forces
    LocoParam(
        "qp_friction",
        0.3,
        "1",
        "choice: friction pyramid of the QP below the lowest floor friction walked (0.4)",
    ),
    LocoParam("fz_min_n", 3.0, "N", "choice: stance feet keep pressing (no unloading)"),
    LocoParam("fz_max_n", 160.0, "N", "choice: ~ the calf torque limit 45 N m over 0.28 m"),
    LocoParam("qp_regularisation", 1e-4, "1", "choice: small force-norm penalty of the QP"),
    # --- command limits of the controller (clipped and reported beyond)
    LocoParam("vx_max_m_s", 0.6, "m/s", "choice: forward/backward speed the trot is tuned for"),
    LocoParam("vy_max_m_s", 0.3, "m/s", "choice: lateral speed limit"),
    LocoParam("wz_max_rad_s", 1.0, "rad/s", "choice: yaw-rate limit"),
    LocoParam("cmd_accel_m_s2", 1.0, "m/s^2", "choice: commands ramp at 1 m/s^2 (1 rad/s^2)"),
    # --- falls
    LocoParam("fall_height_m", 0.16, "m", "choice: base below 16 cm = fallen (stance 0.33 m)"),
    LocoParam("fall_tilt_rad", 1.0, "rad", "choice: body tilted > 57 deg = fallen"),
    # --- payload (the paper's basket carry stands for a 0.5 kg object in one gripper)
    LocoParam("payload_box_half_m", 0.015, "m", "choice: 30 mm cube, fits the 40 mm gripper"),
    # --- learned-policy path (paper Sec. IV-B / V-A)
    LocoParam("policy_hz", 50.0, "Hz", "paper Sec. IV-B: actions applied at 50 Hz"),
    LocoParam("policy_physics_hz", 200.0, "Hz", "paper Sec. V-A: 200 Hz physics, decimation 4"),
    LocoParam("policy_episode_s", 20.0, "s", "paper Sec. V-A: 20 s episodes"),
    LocoParam(
        "action_scale_rad",
        0.25,
        "rad",
        "assumption: residual scale of Isaac Lab's velocity task (not stated in the paper)",
    ),
    LocoParam("rand_friction_min", 0.3, "1", "paper Sec. V-A: friction randomised in [0.3, 1.2]"),
    LocoParam("rand_friction_max", 1.2, "1", "paper Sec. V-A"),
    LocoParam("rand_restitution_min", 0.0, "1", "paper Sec. V-A: restitution in [0, 0.15]"),
    LocoParam("rand_restitution_max", 0.15, "1", "paper Sec. V-A"),
    LocoParam("rand_base_mass_min_kg", -1.0, "kg", "paper Sec. V-A: added base mass [-1, +3] kg"),
    LocoParam("rand_base_mass_max_kg", 3.0, "kg", "paper Sec. V-A"),
)

_BY_NAME = {p.name: p for p in LOCO_PARAMETERS}


def loco_param(name: str) -> float:
    """Value (SI units) of a locomotion parameter; KeyError lists the known names."""
    try:
        return _BY_NAME[name].value
    except KeyError:
        known = sorted(_BY_NAME)
        raise KeyError(f"unknown locomotion parameter {name!r}; known: {known}") from None


def loco_parameter_table() -> list[dict]:
    return [dict(name=p.name, value=p.value, unit=p.unit, source=p.source) for p in LOCO_PARAMETERS]
