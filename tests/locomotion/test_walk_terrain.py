"""The blind walker on terrain scenes: up a slope, up and down a step, without falling."""

from __future__ import annotations

import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.run import WalkOptions, run_walk
from calfarm_kin.sim.terrain import parse_terrain


@pytest.mark.parametrize("terrain", ["slope:15", "step:0.06", "step:-0.06"])
def test_the_walker_crosses_the_feature_blind(terrain):
    spec = parse_terrain(terrain)
    duration = (spec.feature_end_x_m + 0.6) / 0.5 + 1.5  # the ramp up to speed, the settle
    res = run_walk(
        options=WalkOptions(vx=0.5, duration_s=duration, terrain=terrain, realism="ideal")
    )
    assert not res.fell, res.fall_reason
    # it walked past the feature (the rear feet too), at walking height above the ground
    assert res.details["distance_m"] > spec.feature_end_x_m + 0.3
    assert res.min_base_height_m > 0.25  # measured above the ground under the base
    assert res.terrain == terrain


def test_a_bad_terrain_is_refused_before_the_run():
    with pytest.raises(CalfarmError, match="allowed: flat"):
        run_walk(options=WalkOptions(terrain="moon:1"))
