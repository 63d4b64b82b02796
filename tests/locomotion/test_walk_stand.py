"""The walker stands on a zero command: planted at the next touchdown, off again at once."""

from __future__ import annotations

import numpy as np

from calfarm_kin.locomotion import run as walk_run
from calfarm_kin.locomotion.run import WalkOptions

SCHEDULE = (
    {"t_s": 0.0, "vx": 0.4, "vy": 0.0, "wz": 0.0},
    {"t_s": 3.0, "vx": 0.0, "vy": 0.0, "wz": 0.0},
    {"t_s": 5.0, "vx": 0.0, "vy": 0.2, "wz": 0.3},
)


def test_zero_command_plants_the_feet_within_a_cycle_and_a_command_lifts_them():
    opt = WalkOptions(commands=SCHEDULE, duration_s=6.0, realism="ideal")
    rng = np.random.default_rng(0)
    robot, sim, q_hold = walk_run._start(opt, rng)
    ctrl = walk_run._controller(robot, opt)
    ctrl.reset(sim, q_hold=q_hold)
    walk = walk_run._Walk(opt, walk_run._checked_schedule(opt), robot, sim, ctrl, rng)
    planted_at = lifted_at = None
    feet_planted = None
    for _ in range(300):
        assert walk.tick()
        t = sim.time_s - walk.t0
        if planted_at is None and ctrl.standing:
            planted_at = t
        if planted_at is not None and feet_planted is None and t >= planted_at + 0.5:
            feet_planted = sim.foot_positions()  # after the landing and the base's settling
        if planted_at is not None and t < 5.0:
            assert ctrl.standing
        if t >= 5.0 and lifted_at is None and not ctrl.standing:
            lifted_at = t
        if t == 4.9 or abs(t - 4.9) < 1e-6:
            # planted: the feet did not move and the base came to rest over them
            assert np.max(np.abs(sim.foot_positions() - feet_planted)) < 2e-3
            assert np.linalg.norm(sim.v()[:2]) < 0.01
    assert planted_at is not None and 3.0 < planted_at <= 3.5  # within one 0.5 s gait cycle
    assert lifted_at is not None and lifted_at <= 5.0 + 0.05
