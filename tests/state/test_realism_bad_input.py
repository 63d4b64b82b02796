"""Bad realism input anywhere it enters: a level that does not exist (the simulator, the walk,
a task, `set_realism`) and a config whose numbers are impossible each raise a CalfarmError that
names what was wrong and what is allowed, before anything runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import calfarm_kin.locomotion.run as walk_run
from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.run import WalkOptions, run_walk
from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.skills import TaskConfig
from calfarm_kin.state import EstimatorConfig, RealismConfig

LEVELS = "'ideal', 'nominal', 'harsh'"


def test_simulator_refuses_a_bad_level(robot, q_stand):
    with pytest.raises(CalfarmError, match=f"realism must be one of \\[{LEVELS}\\], got 'bogus'"):
        Simulator(robot, realism="bogus")
    sim = Simulator(robot, realism="harsh")
    with pytest.raises(CalfarmError, match="realism must be one of"):
        sim.set_realism("bogus", np.random.default_rng(0))
    assert sim.realism.level == "harsh"  # the refused level changed nothing
    sim.place(q_stand)
    sim.step(5)
    assert sim.state.reading is not None and sim.actuation is not None


def test_walk_refuses_a_bad_level_before_building_its_world(monkeypatch):
    def no_world(*args, **kwargs):
        raise AssertionError("the walk built its world for a bad level")

    monkeypatch.setattr(walk_run, "walking_simulator", no_world)
    with pytest.raises(CalfarmError, match=f"realism must be one of \\[{LEVELS}\\], got 'bogus'"):
        run_walk(options=WalkOptions(realism="bogus"))
    with pytest.raises(CalfarmError, match="did you mean 'harsh'"):
        run_walk(options=WalkOptions(realism="harsch"))


def test_task_config_refuses_a_bad_level():
    with pytest.raises(CalfarmError, match=f"realism must be one of \\[{LEVELS}\\], got 'bogus'"):
        TaskConfig(realism="bogus")
    with pytest.raises(CalfarmError, match="did you mean 'ideal'"):
        TaskConfig(realism="idael")


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("latency_s", -0.01, "outside its allowed range"),
        ("latency_s", 0.5, "outside its allowed range"),
        ("latency_s", math.nan, "finite"),
        ("latency_s", "10 ms", "needs a number"),
        ("gyro_noise_rad_s", -1e-3, "outside its allowed range"),
        ("foot_force_noise_n", math.inf, "finite"),
        ("speed_fade", 1.5, "outside its allowed range"),
    ],
)
def test_realism_config_refuses_impossible_numbers(field, value, match):
    with pytest.raises(CalfarmError, match=match) as err:
        RealismConfig(**{field: value})
    assert f"RealismConfig.{field}" in str(err.value)


def test_estimator_config_refuses_impossible_numbers():
    with pytest.raises(CalfarmError, match="EstimatorConfig.swing_inflation"):
        EstimatorConfig(swing_inflation=0.5)  # it must inflate a swing foot's noise
    with pytest.raises(CalfarmError, match="EstimatorConfig.foot_position_m"):
        EstimatorConfig(foot_position_m=-0.003)
    assert EstimatorConfig(touchdown_s=0.0).touchdown_s == 0.0  # the range's edge is allowed
