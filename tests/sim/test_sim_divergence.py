"""A diverging simulation says so: SimulationError naming the time and the body (issue 16)."""

import numpy as np
import pytest

from calfarm_kin import sim
from calfarm_kin.errors import CalfarmError, SimulationError


@pytest.fixture
def simulator(robot, q_stand, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warnings to ./MUJOCO_LOG.TXT
    s = sim.Simulator(robot)
    s.place(q_stand)
    s.step(5)
    return s


def test_a_quiet_stance_steps_without_complaint(simulator):
    simulator.step(100)
    assert simulator.time_s == pytest.approx(105 * simulator.model.opt.timestep)


def test_nan_force_is_caught_although_mujoco_resets_the_state(simulator):
    t0 = simulator.time_s
    simulator.data.qfrc_applied[8] = np.nan
    with pytest.raises(
        SimulationError, match=r"t in \[(\d|\.)+, (\d|\.)+\] s.*qacc.*body 'base'"
    ) as err:
        simulator.step(3)
    assert f"{t0:.4f}" in str(err.value)


def test_a_single_step_names_the_exact_time(simulator):
    simulator.data.qfrc_applied[8] = np.inf
    t = simulator.time_s
    with pytest.raises(SimulationError, match=f"t = {t:.4f} s"):
        simulator.step()


def test_a_body_flying_off_is_named(simulator):
    simulator.data.qvel[0] = 200.0  # the base shot along x at 200 m/s
    with pytest.raises(SimulationError, match=r"body '(base|\w+)' moves at .* m/s"):
        simulator.step()


def test_a_body_far_away_is_named(simulator, robot, q_stand):
    q = q_stand.copy()
    q[0] = 5000.0
    simulator.reset(q)
    with pytest.raises(SimulationError, match=r"is .* m from the origin"):
        simulator.step()


def test_growing_energy_is_named(simulator):
    simulator._max_kinetic_j = 1e-12  # any motion at all now counts as runaway energy
    simulator.data.qvel[6] = 1.0
    with pytest.raises(SimulationError, match=r"kinetic energy .* J .*largest in body"):
        simulator.step()


def test_bad_commands_are_refused_before_they_reach_mujoco(simulator, q_stand):
    q = q_stand.copy()
    q[9] = np.nan
    with pytest.raises(CalfarmError, match="finite"):
        simulator.command(q)
    with pytest.raises(CalfarmError, match="shape"):
        simulator.command(q_stand[:-1])
    with pytest.raises(CalfarmError, match="tau_ff"):
        simulator.command(q_stand, np.full(simulator.robot.model.nv, np.nan))


def test_steps_checked_once_after_them_still_see_a_divergence_in_the_middle(simulator):
    t0, dt = simulator.time_s, simulator.model.opt.timestep
    simulator.step(check=False)
    simulator.data.qfrc_applied[8] = np.nan  # the second of five steps diverges
    simulator.step(check=False)
    simulator.data.qfrc_applied[8] = 0.0  # and the three after it run on the reset state
    for _ in range(3):
        simulator.step(check=False)
    with pytest.raises(SimulationError, match=r"t in \[(\d|\.)+, (\d|\.)+\] s.*qacc") as err:
        simulator.check_state(t0, 5)
    assert f"{t0:.4f}" in str(err.value) and f"{t0 + 4 * dt:.4f}" in str(err.value)


def test_a_second_divergence_is_seen_by_the_clock_when_the_counter_cannot_grow(simulator):
    # MuJoCo's reset clears its warning counters and counts the new warning once: after a
    # first divergence the counter stays at 1, and only the clock says it happened again
    simulator.data.qfrc_applied[8] = np.nan
    with pytest.raises(SimulationError, match="qacc"):
        simulator.step()
    simulator.data.qfrc_applied[8] = 0.0
    simulator.step(50)  # the robot dropped from the reset pose, no complaint
    simulator.data.qfrc_applied[8] = np.nan
    with pytest.raises(SimulationError, match="clock went back"):
        simulator.step(2)
