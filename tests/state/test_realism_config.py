"""`RealismConfig` and its three levels: what each level is, `scaled`, and bad level names.

The oracle is the module's own description of the levels (ideal: no noise, bias or latency;
harsh: every noise and bias of nominal doubled and 20 ms of latency), checked field by field,
so a field added to the config without joining the scaling shows up here.
"""

from __future__ import annotations

import dataclasses

import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.state import REALISM_LEVELS, RealismConfig, realism_config

# the fields that are noise or bias (or drift) of a sensor, by their name
NOISY = [
    f.name
    for f in dataclasses.fields(RealismConfig)
    if any(k in f.name for k in ("noise", "bias", "drift"))
]
# the sensors' resolutions: hardware, the same at every level
RESOLUTIONS = ("leg_encoder_rad", "servo_encoder_rad", "slider_step_m", "gripper_step_m")


def test_the_three_levels_exist_and_name_themselves():
    assert REALISM_LEVELS == ("ideal", "nominal", "harsh")
    for level in REALISM_LEVELS:
        cfg = realism_config(level)
        assert isinstance(cfg, RealismConfig) and cfg.level == level
        assert cfg.ideal == (level == "ideal")
    assert realism_config("nominal") == RealismConfig()  # nominal is the table
    own = RealismConfig(latency_s=0.03)
    assert realism_config(own) is own  # a config passes through as is


def test_the_noise_fields_are_the_ones_the_sensors_use():
    # not vacuous: the gyro, accelerometer, tilt, yaw, leg velocity, foot force and depth
    assert {
        "gyro_noise_rad_s",
        "gyro_bias_rad_s",
        "accel_noise_m_s2",
        "accel_bias_m_s2",
        "tilt_noise_rad",
        "tilt_bias_rad",
        "yaw_drift_rad_s",
        "leg_velocity_noise_rad_s",
        "foot_force_noise_n",
        "depth_noise_m",
    } <= set(NOISY)
    nominal = realism_config("nominal")
    assert all(getattr(nominal, n) > 0 for n in NOISY), NOISY


def test_ideal_has_no_noise_bias_or_latency():
    ideal = realism_config("ideal")
    assert ideal.latency_s == 0.0
    for name in NOISY:
        assert getattr(ideal, name) == 0.0, name


def test_harsh_doubles_every_noise_of_nominal_and_waits_20_ms():
    nominal, harsh = realism_config("nominal"), realism_config("harsh")
    assert nominal.latency_s == pytest.approx(0.010)
    assert harsh.latency_s == pytest.approx(0.020)
    assert harsh.latency_s > nominal.latency_s
    for name in NOISY:
        assert getattr(harsh, name) == pytest.approx(2.0 * getattr(nominal, name)), name
        assert getattr(harsh, name) > getattr(nominal, name), name
    for name in RESOLUTIONS:
        assert (
            getattr(harsh, name) == getattr(nominal, name) == getattr(realism_config("ideal"), name)
        )
    # the settings that are not noise stay
    assert harsh.contact_threshold_n == nominal.contact_threshold_n
    assert harsh.speed_fade == nominal.speed_fade


def test_scaled_scales_only_the_noise_and_sets_level_and_latency():
    nominal = RealismConfig()
    assert nominal.scaled(1.0, "nominal", nominal.latency_s) == nominal
    s = nominal.scaled(3.0, "harsh", 0.05)
    assert s.level == "harsh" and s.latency_s == 0.05
    changed = {
        f.name
        for f in dataclasses.fields(RealismConfig)
        if getattr(s, f.name) != getattr(nominal, f.name)
    }
    assert changed == set(NOISY) | {"level", "latency_s"}
    for name in NOISY:
        assert getattr(s, name) == pytest.approx(3.0 * getattr(nominal, name)), name
    assert nominal.gyro_noise_rad_s == RealismConfig().gyro_noise_rad_s  # frozen: untouched
    with pytest.raises(dataclasses.FrozenInstanceError):
        nominal.latency_s = 0.0  # type: ignore[misc]
    with pytest.raises(CalfarmError, match="realism must be one of"):
        nominal.scaled(2.0, "brutal", 0.02)


@pytest.mark.parametrize("bad", ["bogus", "Nominal", "", "nominl"])
def test_a_bad_level_names_the_allowed_ones(bad):
    for make in (realism_config, lambda level: RealismConfig(level=level)):
        with pytest.raises(CalfarmError) as err:
            make(bad)
        msg = str(err.value)
        assert all(repr(level) in msg for level in REALISM_LEVELS), msg
        assert repr(bad) in msg, msg
    if bad == "nominl":
        with pytest.raises(CalfarmError, match="did you mean 'nominal'"):
            realism_config(bad)
    assert issubclass(CalfarmError, ValueError)  # callers catching ValueError see it too
