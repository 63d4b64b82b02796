"""Rollouts in MuJoCo: standing, reaching with the IK in the loop, holding a load, the CLI."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from calfarm_kin import sim
from calfarm_kin.cli import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def simulator(robot):
    return sim.Simulator(robot)


def test_stand_10s_on_four_feet(robot, simulator):
    res = sim.run_stand(robot, duration_s=10.0, lift_m=0.01, sim=simulator)
    assert res.all_feet_in_contact
    assert res.base_drift_m < 5e-3
    assert res.max_foot_slip_m < 2e-3
    assert res.sim_time_s == pytest.approx(11.0)


def test_hold_configuration_reports_a_lifted_foot(robot, simulator):
    """The reusable hold check sees a foot off the floor (so it can fail)."""
    q = robot.standing_configuration()
    good = sim.hold_configuration(robot, q, 1.0, sim=simulator)
    assert good.all_feet_in_contact and good.base_drift_m < 5e-3
    q_bad = q.copy()
    q_bad[robot.idx_q("FL_calf_joint")] = -2.4  # tuck the front-left foot up
    bad = sim.hold_configuration(robot, q_bad, 1.0, sim=simulator)
    assert not bad.all_feet_in_contact  # the trunk tips over the short leg; a foot lifts
    assert min(bad.foot_contact_fraction) < 0.5 and bad.base_tilt_rad > 0.05


def test_track_step_is_the_ik_modules_track_mode(robot, q_stand):
    from calfarm_kin.ik import solve_dls

    target = robot.pinch_point(q_stand, "left") + np.array([0.02, -0.03, -0.04])
    from calfarm_kin.ik import track_step

    q = track_step(robot, target, "left", q_stand)
    assert np.array_equal(q, solve_dls(robot, target, "left", q=q_stand, mode="track").q)
    assert np.linalg.norm(robot.pinch_point(q, "left") - target) < 1e-4


def test_reach_set_covers_floor_centreline_and_edges(robot, q_stand):
    for side in ("left", "right"):
        targets = {
            t.name.split("_", 1)[1]: t.point_m for t in sim.reach_targets(robot, q_stand, side)
        }
        assert 0.01 <= targets["floor_front"][2] <= 0.05
        assert 0.01 <= targets["floor_inboard"][2] <= 0.05
        assert abs(targets["centreline"][1]) < 1e-9
        assert targets["top"][2] > 0.18
        assert abs(targets["outward_edge"][1]) > 0.25


def test_reach_tracks_every_target_with_feet_planted(robot, simulator):
    res = sim.run_reach(robot, sim=simulator)
    assert len(res.pinch_errors_m) == 6 + 6 + 10  # left, right, both (no centreline pair)
    assert res.max_pinch_error_m < 5e-3, res.pinch_errors_m
    assert res.all_feet_in_contact
    assert res.base_drift_m < 5e-3
    assert res.max_foot_slip_m < 2e-3
    assert res.other_contacts == []  # no gripper against a leg on the way


def test_reach_error_is_measured_in_mujoco(robot, simulator):
    """A tracker that never moves the arm leaves a large error: the metric is not the IK's own."""
    res = sim.run_reach(
        robot,
        track=lambda robot, target, side, q: q,
        phases=("left",),
        targets_per_side=2,
        hold_s=0.5,
        settle_s=0.3,
        sim=simulator,
    )
    assert res.max_pinch_error_m > 0.05


def test_slider_holds_a_300g_load_for_5s(robot):
    res = sim.run_hold_load(robot, load_kg=0.3, duration_s=5.0)
    assert res.load_held and res.load_slip_m < 2e-3
    assert res.slider_sag_m < 1e-3
    assert abs(res.slider_offset_m) < 1e-3


def test_open_gripper_drops_the_load(robot):
    res = sim.run_hold_load(robot, load_kg=0.3, duration_s=0.5, grasp=False)
    assert not res.load_held


def test_a_backdrivable_slider_would_sag(robot):
    """Control case for the sag metric: a soft, frictionless slider loop lets the load pull q1."""
    import mujoco

    s = sim.hold_load_simulator(robot, 0.3)
    m = s.model
    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "FL_arm_slide")
    m.actuator_gainprm[a, 0], m.actuator_biasprm[a, 1] = 300.0, -300.0  # N/m instead of 2e4
    m.dof_frictionloss[m.jnt_dofadr[m.actuator_trnid[a, 0]]] = 0.0
    res = sim.run_hold_load(robot, slider_m=0.08, duration_s=1.0, sim=s)
    assert res.load_held and res.slider_sag_m > 1e-3


def test_simulate_cli_writes_the_metrics_json(tmp_path, capsys):
    out = tmp_path / "stand.json"
    assert main(["simulate", "--scenario", "stand", "--duration", "1", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    for key in ("all_feet_in_contact", "base_drift_m", "max_foot_slip_m", "realtime_factor"):
        assert key in data
    assert data["all_feet_in_contact"] is True
    assert "realtime_factor" in capsys.readouterr().out
    assert main(["simulate", "--scenario", "stand", "--duration", "-1"]) == 2


def test_simulate_reach_json_has_the_pinch_error(tmp_path):
    out = tmp_path / "reach.json"
    assert main(["simulate", "--scenario", "reach", "--duration", "0.6", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert {
        "max_pinch_error_m",
        "all_feet_in_contact",
        "base_drift_m",
        "max_foot_slip_m",
        "realtime_factor",
    } <= set(data)


def test_sim_export_writes_a_loadable_model(tmp_path, simulator, robot):
    import mujoco

    out = tmp_path / "go2.xml"
    assert main(["sim", "export", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nbody == simulator.model.nbody and m.nu == simulator.model.nu
    assert [m.body(i).name for i in range(m.nbody)] == [
        simulator.model.body(i).name for i in range(m.nbody)
    ]
    d = mujoco.MjData(m)
    d.qpos[:] = simulator.conv.q_to_qpos(robot.standing_configuration())
    mujoco.mj_kinematics(m, d)
    simulator.reset(robot.standing_configuration())
    assert np.allclose(d.xpos, simulator.data.xpos, atol=1e-9)


_RENDER_SCRIPT = r"""
import json, sys, numpy as np
import calfarm_kin as ck
from calfarm_kin import sim
robot = ck.load_robot(visual=False)
s = sim.Simulator(robot)
s.reset(robot.standing_configuration())
rgb, depth = sim.render_head_rgbd(s, width=160, height=120)
cam = s.model.camera(sim.HEAD_CAMERA).id
h = s.data.cam_xpos[cam][2]
# bottom-centre pixel looks down by atan(tan(fovy/2) * (1 - 1/H)) at the floor: z-depth h / tan
t = np.tan(np.radians(s.model.cam_fovy[cam]) / 2) * (1 - 1 / 120)
print(json.dumps({"rgb_shape": rgb.shape, "rgb_std": float(rgb.std()),
                  "depth_bottom": float(depth[-1, 80]), "expected": float(h / t)}))
"""


def test_video_and_head_rgbd_render_offscreen(tmp_path):
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    video = tmp_path / "stand.mp4"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "calfarm_kin.cli",
            "simulate",
            "--scenario",
            "stand",
            "--duration",
            "0.5",
            "--video",
            str(video),
        ],
        check=True,
        env=env,
        capture_output=True,
        timeout=300,
    )
    import imageio_ffmpeg

    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == pytest.approx(30 * 1.5, abs=2)
    out = subprocess.run(
        [sys.executable, "-c", _RENDER_SCRIPT],
        check=True,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    ).stdout
    r = json.loads(out.strip().splitlines()[-1])
    assert r["rgb_shape"] == [120, 160, 3] and r["rgb_std"] > 5
    assert r["depth_bottom"] == pytest.approx(r["expected"], rel=0.03)


class _FakeViewer:
    """Stands in for MuJoCo's passive viewer handle (no display here): closes after n syncs."""

    def __init__(self, n_open: int):
        self.syncs, self.n_open, self.closed = 0, n_open, False

    def sync(self):
        self.syncs += 1

    def is_running(self):
        return self.syncs < self.n_open

    def close(self):
        self.closed = True


def test_viewer_loop_syncs_paces_and_stops_when_closed(robot, simulator, monkeypatch):
    import time

    import mujoco.viewer

    fake = _FakeViewer(n_open=10)
    monkeypatch.setattr(mujoco.viewer, "launch_passive", lambda m, d: fake)
    t0 = time.perf_counter()
    res = sim.run_stand(robot, duration_s=5.0, settle_s=0.1, viewer=True, sim=simulator)
    wall = time.perf_counter() - t0
    assert fake.syncs == 10 and fake.closed  # stopped at the 10th tick, window released
    assert 0.2 * 0.9 - 0.05 < wall < 2.0  # paced to real time: 10 ticks of 20 ms
    assert res.sim_time_s == pytest.approx(10 / sim.CONTROL_HZ)  # what was simulated, not asked


def test_control_loop_commands_before_every_tick(robot, simulator):
    """The one loop the scenarios and the tasks share: `control` runs once per 50 Hz tick, before
    that tick's physics steps; the stance monitor starts after the settle."""
    seen = []
    simulator.place(robot.standing_configuration())
    t0 = simulator.time_s

    def control():
        seen.append(round(simulator.time_s - t0, 9))

    with sim.ControlLoop(simulator, control=control) as loop:
        loop.settle(0.1)
        assert loop.monitor is not None and len(seen) == 5
        loop.run(0.06)
    assert seen == pytest.approx([0.02 * k for k in range(8)])
    assert simulator.time_s - t0 == pytest.approx(0.16)
    np.testing.assert_allclose(
        sim.rate_limit(np.zeros(2), np.array([1.0, -0.01]), 0.1), [0.1, -0.01]
    )
