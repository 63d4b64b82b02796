"""`RealismConfig`: the sensors and actuators of the robot as a real one has them.

Three levels (`realism_config(name)`): `ideal` is the simulator's truth as the controllers'
state (no noise, no latency, no estimator: the figures published before measured state);
`nominal` is the table below (the Go2's IMU, encoders, foot-force sensors and motors, the arm's
servos, the head camera's depth noise, the DDS command latency), read through the base
estimator; `harsh` doubles every noise and bias of `nominal` and waits 20 ms for a command.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from calfarm_kin.errors import CalfarmError
from calfarm_kin.quantities import check_quantities, close_names, quantity, register_table

__all__ = ["RealismConfig", "REALISM_LEVELS", "realism_config"]

REALISM_LEVELS = ("ideal", "nominal", "harsh")


@register_table("realism")
@dataclass(frozen=True)
class RealismConfig:
    """Noise, bias, resolution and latency of the robot's sensors and actuators (`nominal`)."""

    level: str = "nominal"
    gyro_noise_rad_s: float = quantity(
        2.7e-3,
        "rad/s",
        "Bosch BMI088 datasheet: 0.014 deg/s/sqrt(Hz), over the 125 Hz band of a 250 Hz sample",
        lo=0.0,
    )
    gyro_bias_rad_s: float = quantity(
        1.7e-3,
        "rad/s",
        "assumption: 0.1 deg/s residual of the Go2 IMU's gyro after its start-up calibration",
        lo=0.0,
    )
    accel_noise_m_s2: float = quantity(
        0.019,
        "m/s^2",
        "Bosch BMI088 datasheet: 175 ug/sqrt(Hz), over the 125 Hz band of a 250 Hz sample",
        lo=0.0,
    )
    accel_bias_m_s2: float = quantity(
        0.05,
        "m/s^2",
        "assumption: 5 mg residual accelerometer offset after calibration (BMI088: 20 mg raw)",
        lo=0.0,
    )
    tilt_noise_rad: float = quantity(
        1.7e-3,
        "rad",
        "assumption: 0.1 deg white noise on the roll and pitch of the IMU's own attitude output",
        lo=0.0,
    )
    tilt_bias_rad: float = quantity(
        3.5e-3,
        "rad",
        "assumption: 0.2 deg mounting / levelling error of the IMU's roll and pitch",
        lo=0.0,
    )
    yaw_drift_rad_s: float = quantity(
        1.5e-4,
        "rad/s",
        "assumption: 0.5 deg/min heading drift of a 6-axis MEMS AHRS (no magnetometer)",
        lo=0.0,
    )
    leg_encoder_rad: float = quantity(
        3.0e-5,
        "rad",
        "assumption: a 15-bit rotor encoder through the Go2 joint motor's 6.33:1 gearbox",
        lo=0.0,
    )
    leg_velocity_noise_rad_s: float = quantity(
        0.05,
        "rad/s",
        "assumption: the filtered finite difference of the motor driver's velocity output",
        lo=0.0,
    )
    servo_encoder_rad: float = quantity(
        1.53e-3,
        "rad",
        "ROBOTIS XL430 / XL330 e-Manual: 4096 pulses per revolution",
        lo=0.0,
    )
    servo_velocity_rad_s: float = quantity(
        0.024,
        "rad/s",
        "ROBOTIS XL430 e-Manual: Present Velocity unit 0.229 rpm",
        lo=0.0,
    )
    slider_step_m: float = quantity(
        1.0e-5,
        "m",
        "NEMA 8 stepper: 200 full steps per revolution on the 2 mm lead (position by counting)",
        lo=0.0,
    )
    gripper_step_m: float = quantity(
        1.0e-5,
        "m",
        "assumption: the XL330's 4096 pulses per revolution on the gripper's rack pinion",
        lo=0.0,
    )
    foot_force_noise_n: float = quantity(
        5.0,
        "N",
        "assumption: the Go2 foot pressure sensors read uncalibrated to a few newtons",
        lo=0.0,
    )
    contact_threshold_n: float = quantity(
        20.0,
        "N",
        "design: a foot bears weight above this (a quarter of the 15 kg robot is ~37 N)",
        lo=0.0,
    )
    latency_s: float = quantity(
        0.010,
        "s",
        "assumption within the Go2 low-level loop's 5-20 ms: DDS over Ethernet plus the "
        "driver's cycle (rounded to whole physics steps)",
        lo=0.0,
        hi=0.1,
    )
    depth_noise_m: float = quantity(
        0.010,
        "m",
        "Intel RealSense D435 datasheet: depth RMS error <= 2 % of range, at the ~0.5 m the "
        "manipulation sees",
        lo=0.0,
    )
    speed_fade: float = quantity(
        0.1,
        "1",
        "design: a motor's torque along its motion fades to zero over the last 10 % below its "
        "rated speed (the no-load speed of the motor's line)",
        lo=0.0,
        hi=1.0,
    )

    def __post_init__(self) -> None:
        if self.level not in REALISM_LEVELS:
            raise CalfarmError(
                f"realism must be one of {list(REALISM_LEVELS)}, got {self.level!r}"
                f"{close_names(str(self.level), REALISM_LEVELS)}"
            )
        check_quantities(self)  # no negative noise or latency: the table's ranges

    @property
    def ideal(self) -> bool:
        """The simulator's truth is the state: no sensors, estimator or actuator model."""
        return self.level == "ideal"

    def scaled(self, factor: float, level: str, latency_s: float) -> RealismConfig:
        """Every noise and bias times `factor`, the given latency: the other levels."""
        noisy = {
            f.name: getattr(self, f.name) * factor
            for f in dataclasses.fields(self)
            if f.name.endswith(("_noise_rad_s", "_noise_m_s2", "_noise_rad", "_noise_n"))
            or f.name.endswith(("_bias_rad_s", "_bias_m_s2", "_bias_rad", "_drift_rad_s"))
            or f.name == "depth_noise_m"
        }
        return dataclasses.replace(self, level=level, latency_s=latency_s, **noisy)


def realism_config(level: str | RealismConfig) -> RealismConfig:
    """The config of a realism level: 'ideal', 'nominal' (the table) or 'harsh'."""
    if isinstance(level, RealismConfig):
        return level
    if level not in REALISM_LEVELS:
        raise CalfarmError(
            f"realism must be one of {list(REALISM_LEVELS)}, got {level!r}"
            f"{close_names(str(level), REALISM_LEVELS)}"
        )
    nominal = RealismConfig()
    if level == "nominal":
        return nominal
    if level == "harsh":
        return nominal.scaled(2.0, "harsh", 0.020)
    return nominal.scaled(0.0, "ideal", 0.0)
