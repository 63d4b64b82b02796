"""Terrain scenes: the spec forms, bad specs, and the built geometry against `height_m`."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.walk_world import WorldOptions, load_walking_robot, walking_simulator
from calfarm_kin.sim.terrain import START_CLEAR_M, parse_terrain


@pytest.mark.parametrize(
    "spec", ["hills", "slope", "slope:abc", "slope:45", "step:0", "rough:-0.02", "rough:0.2", "", 3]
)
def test_a_bad_spec_names_the_forms(spec):
    with pytest.raises(CalfarmError, match=r"slope:DEG \| step:M"):
        parse_terrain(spec)  # type: ignore[arg-type]


def test_profiles_go_up_and_down():
    up, down = parse_terrain("slope:15"), parse_terrain("slope:-15")
    assert START_CLEAR_M <= up.start_m <= START_CLEAR_M + 0.3
    assert parse_terrain("slope:15", seed=1).start_m != up.start_m  # seeds meet it elsewhere
    rise = 3.0 * math.tan(math.radians(15))
    assert up.height_m(0.0, 0.0) == 0.0 and up.start_height_m == 0.0
    assert up.height_m(up.start_m + 1.5, 0.3) == pytest.approx(rise / 2)
    assert up.height_m(up.start_m + 6.0, 0.0) == pytest.approx(rise)
    assert down.start_height_m == pytest.approx(rise)
    assert down.height_m(down.start_m + 1.5, 0.0) == pytest.approx(rise / 2)
    assert down.height_m(down.start_m + 6.0, 0.0) == 0.0
    step = parse_terrain("step:-0.06")
    assert step.start_height_m == pytest.approx(0.06)
    assert step.height_m(step.start_m + 0.01, 0.0) == 0.0
    stairs = parse_terrain("stairs:0.1")
    assert stairs.height_m(stairs.start_m + 0.45, 0.0) == pytest.approx(0.2)
    rough = parse_terrain("rough:0.02", seed=3)
    h = [rough.height_m(x, y) for x in np.linspace(2, 10, 40) for y in np.linspace(-1, 1, 9)]
    assert 0.0 <= min(h) < 0.01 and 0.03 < max(h) <= 0.04
    assert rough.height_m(0.0, 0.0) == 0.0  # the start is flat
    assert parse_terrain("rough:0.02", seed=4).height_m(5.0, 0.3) != rough.height_m(5.0, 0.3)


@pytest.mark.parametrize(
    "spec", ["slope:15", "slope:-15", "step:0.06", "stairs:-0.1", "rough:0.02"]
)
def test_the_built_ground_is_where_height_m_says(spec):
    """Rays cast down onto the compiled MuJoCo world hit the ground at `height_m` (an oracle
    independent of how the geoms were placed)."""
    robot = load_walking_robot("calfarm")
    sim = walking_simulator(robot, options=WorldOptions(terrain=spec, terrain_seed=5))
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    geom = np.zeros(1, np.int32)
    robot_root = m.body_rootid[sim.base_body]
    for x in np.linspace(-3.0, 12.0, 61) + 0.013:  # off the edges, where either height holds
        for y in (-0.4, 0.0, 0.35):
            # the ray starts above everything and ignores the robot's own bodies (group mask)
            pnt = np.array([x, y, 3.0])
            dist = mujoco.mj_ray(m, d, pnt, np.array([0.0, 0.0, -1.0]), None, 1, robot_root, geom)
            hit = 3.0 - dist
            if m.geom_bodyid[geom[0]] != 0:  # the robot at the start: skip
                continue
            assert hit == pytest.approx(sim.terrain.height_m(x, y), abs=2.5e-3), (x, y)
