"""The marker pipeline on the simulated head camera, against MuJoCo's ground truth."""

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from calfarm_kin.perception import detect_markers, segment_red
from calfarm_kin.skills import TaskConfig, TaskScene, fixed_placements, marker_world_positions


@pytest.fixture(scope="module")
def lift_scene(robot):
    scene = TaskScene(robot, "lift", TaskConfig())
    yield scene
    scene.close()


def test_one_pass_sensor_equals_mujoco_renderer(lift_scene, q_stand):
    """Colour and depth read from one render equal mujoco.Renderer's two separate passes."""
    sc = lift_scene
    sc.reset(q_stand, fixed_placements(sc.robot, "lift", 1, near=True)[0])
    hidden, sc.sensor.hidden_geoms = sc.sensor.hidden_geoms, np.zeros(0, int)
    try:
        frame = sc.sensor.capture(sc.sim.data)  # every geom, as mujoco.Renderer draws them
    finally:
        sc.sensor.hidden_geoms = hidden
    m, d = sc.sim.model, sc.sim.data
    with mujoco.Renderer(m, sc.sensor.height, sc.sensor.width) as r:
        r.enable_depth_rendering()
        r.update_scene(d, camera=sc.sensor.camera)
        depth = r.render()
        r.disable_depth_rendering()
        r.update_scene(d, camera=sc.sensor.camera)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        rgb = r.render()
    np.testing.assert_allclose(frame.depth_m, depth, atol=1e-6)
    assert np.array_equal(frame.rgb, rgb)
    # the camera model of the frame projects the true markers where the mask is
    truth = marker_world_positions(m, d, sc.obj)
    uv, _ = frame.camera.project(truth)
    for u, v in np.round(uv).astype(int):
        assert frame.rgb[v, u][0] > 150 and frame.rgb[v, u][1] < 80


def test_grasp_point_error_statistics(lift_scene, q_stand):
    """Over 10 placements (20 markers) the estimated p_g is within a few mm of the simulator's
    marker centre; the error grows with depth noise (the paper's noise model on every pixel), far
    less than two pixels' noise would give."""
    sc = lift_scene
    places = fixed_placements(sc.robot, "lift", 10, seed=7, near=True)

    def errors(sigma, seed):
        sc.sensor.depth_noise_m, sc.sensor.rng = sigma, np.random.default_rng(seed)
        out = []
        for p in places:
            sc.reset(q_stand, p)
            frame = sc.sensor.capture(sc.sim.data)
            truth = marker_world_positions(sc.sim.model, sc.sim.data, sc.obj)
            dets = detect_markers(frame.rgb, frame.depth_m, frame.camera)
            assert len(dets) == 2 and not any(d.partial for d in dets)
            for t in truth:
                out.append(min(np.linalg.norm(d.p_world - t) for d in dets))
        return np.array(out)

    e0 = errors(0.0, 0)
    assert np.median(e0) < 0.004, e0
    assert e0.max() < 0.008, e0
    e10 = errors(0.010, 1)
    assert np.median(e10) > np.median(e0)
    # the centre's depth is read from every pixel of the marker's cap (tens of pixels), not
    # from two edge pixels (whose midpoint would be off by about sigma / sqrt(2) = 7 mm)
    assert np.median(e10) < 0.3 * 0.010
    sc.sensor.depth_noise_m = 0.0


def test_head_camera_looks_down_at_the_reach_area(lift_scene, q_stand):
    sc = lift_scene
    sc.reset(q_stand, fixed_placements(sc.robot, "lift", 1, near=True)[0])
    cam = sc.sensor.capture(sc.sim.data).camera
    view_dir = -cam.rot[:, 2]
    assert math.degrees(math.acos(-view_dir[2])) < 1.0  # straight down


def _same_markers(frame, reference) -> int:
    """Assert `frame` segments, ranges and detects the red markers exactly as `reference`
    does; the number of markers found."""
    mask = segment_red(reference.rgb)
    assert np.array_equal(segment_red(frame.rgb), mask)
    np.testing.assert_array_equal(frame.depth_m[mask], reference.depth_m[mask])
    a = detect_markers(frame.rgb, frame.depth_m, frame.camera)
    b = detect_markers(reference.rgb, reference.depth_m, reference.camera)
    assert [d.to_dict() for d in a] == [d.to_dict() for d in b]
    return len(a)


def test_sensor_without_skybox_sees_the_same_markers(lift_scene, q_stand):
    """The sensor skips the skybox pass (half a frame under Mesa): the sky is never red, so the
    marker mask and the depth under it are those of the frame with the sky drawn (and within the
    skills' tilt range the frames are the same to the bit)."""
    sc = lift_scene
    near = fixed_placements(sc.robot, "lift", 1, near=True)[0]
    far = fixed_placements(sc.robot, "lift", 1, seed=3)[0]  # far: the horizon may be in view
    hidden, sc.sensor.hidden_geoms = sc.sensor.hidden_geoms, np.zeros(0, int)  # floor drawn
    skied = found = 0
    # the skills tilt within [far, near], the horizon out of view; level, the sky fills half
    views = [(near, sc.camera_pitch_rad)] + [(far, p) for p in (sc.head.lo, sc.head.hi, 0.0)]
    for place, pitch in views:
        sc.reset(q_stand, place)
        sc.head.reset(pitch)
        mujoco.mj_forward(sc.sim.model, sc.sim.data)
        plain = sc.sensor.capture(sc.sim.data)
        sc.sensor.skybox = True
        try:
            sky = sc.sensor.capture(sc.sim.data)
        finally:
            sc.sensor.skybox = False
        same = np.array_equal(plain.rgb, sky.rgb)
        assert same or pitch == 0.0
        skied += not same
        found += _same_markers(plain, sky)
    assert found and skied  # the sky was in view in some frame: the comparison meant something
    sc.head.reset(sc.camera_pitch_rad)
    sc.sensor.hidden_geoms = hidden


def _frames_with_and_without(sensor, data, hidden):
    """The same instant rendered with `hidden` geoms left out and with every geom."""
    saved = sensor.hidden_geoms
    try:
        sensor.hidden_geoms = np.asarray(hidden, int)
        a = sensor.capture(data)
        sensor.hidden_geoms = np.zeros(0, int)
        b = sensor.capture(data)
    finally:
        sensor.hidden_geoms = saved
    return a, b


@pytest.mark.parametrize("task", ["lift", "handover"])
def test_task_frames_without_the_floor_see_the_same_markers(robot, q_stand, task):
    """TaskScene's sensor leaves the floor out (never red, never in front of a marker): the red
    mask, the depth under it and the detections equal those of the full frame, near and far, at
    every head tilt the skills use."""
    sc = TaskScene(robot, task, TaskConfig())
    try:
        floor = mujoco.mj_name2id(sc.sim.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        assert list(sc.sensor.hidden_geoms) == [floor]
        found = 0
        places = fixed_placements(robot, task, 2, near=True) + fixed_placements(robot, task, 3)
        for place in places:
            sc.reset(q_stand, place)
            for pitch in (sc.head.lo, 0.5 * (sc.head.lo + sc.head.hi), sc.head.hi):
                sc.head.reset(pitch)
                mujoco.mj_forward(sc.sim.model, sc.sim.data)
                lean, full = _frames_with_and_without(sc.sensor, sc.sim.data, [floor])
                found += _same_markers(lean, full)
                assert not np.array_equal(lean.rgb, full.rgb)  # the floor was in view
        assert found >= 4
    finally:
        sc.close()
