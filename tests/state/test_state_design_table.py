"""The measured state's numbers are in the one design table: the "realism" group (sensors and
actuators, the nominal level) and the "estimator" group (the base estimator's noise model),
every number with its unit and its source, reachable by `param("group.name")`, range-checked."""

from __future__ import annotations

import dataclasses
import math

import pytest

import calfarm_kin as ck
from calfarm_kin.design import parameter_table
from calfarm_kin.errors import CalfarmError
from calfarm_kin.quantities import registered_tables, replace_checked
from calfarm_kin.state import DEFAULT_ESTIMATOR, EstimatorConfig, RealismConfig


def _numbers(cls: type) -> list[str]:
    """The fields of a config that hold a number (the level's name is not one)."""
    return [f.name for f in dataclasses.fields(cls) if isinstance(f.default, (int, float))]


@pytest.mark.parametrize(
    "group, cls, default",
    [
        ("realism", RealismConfig, RealismConfig()),
        ("estimator", EstimatorConfig, DEFAULT_ESTIMATOR),
    ],
)
def test_group_in_the_table_with_unit_and_source_for_every_number(group, cls, default):
    rows = [r for r in parameter_table() if r["group"] == group]
    assert registered_tables()[group] is cls
    # every number of the config is a row (none left out of the table), in field order
    assert [r["name"] for r in rows] == _numbers(cls)
    assert len(rows) >= 8
    for r in rows:
        assert r["unit"].strip() and r["source"].strip(), r
        assert len(r["source"]) > 15, r  # a source says where the number comes from
        assert isinstance(r["value"], float) and math.isfinite(r["value"]), r
        assert r["value"] == getattr(default, r["name"]), r  # the table shows the defaults
        assert ck.param(f"{group}.{r['name']}") == r["value"]


def test_some_units_are_what_the_names_say():
    rows = {(r["group"], r["name"]): r["unit"] for r in parameter_table()}
    assert rows[("realism", "latency_s")] == "s"
    assert rows[("realism", "gyro_noise_rad_s")] == "rad/s"
    assert rows[("realism", "accel_bias_m_s2")] == "m/s^2"
    assert rows[("realism", "foot_force_noise_n")] == "N"
    assert rows[("realism", "depth_noise_m")] == "m"
    assert rows[("estimator", "touchdown_s")] == "s"
    assert rows[("estimator", "foot_position_m")] == "m"


def test_the_ranges_guard_variants():
    with pytest.raises(CalfarmError, match="outside its allowed range"):
        replace_checked(RealismConfig(), latency_s=0.5)  # above the 0.1 s the table allows
    with pytest.raises(CalfarmError, match="outside its allowed range"):
        replace_checked(RealismConfig(), gyro_noise_rad_s=-1e-3)
    with pytest.raises(CalfarmError, match="outside its allowed range"):
        replace_checked(EstimatorConfig(), swing_inflation=0.5)
    with pytest.raises(CalfarmError, match="did you mean 'latency_s'"):
        replace_checked(RealismConfig(), latncy_s=0.01)
    ok = replace_checked(RealismConfig(), latency_s=0.02)
    assert ok.latency_s == 0.02
