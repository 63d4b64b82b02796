"""The learned-policy path in core CI: env spaces and observation order, ONNX round trip, the
OnnxPolicy behind the Locomotion interface; the training smoke test needs the `train` extra."""

import importlib.util

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.env import WalkEnv
from calfarm_kin.locomotion.observation import (
    OBS_DIM,
    OBS_LAYOUT,
    build_observation,
    obs_slices,
)
from calfarm_kin.locomotion.onnx_policy import OnnxPolicy, mlp_onnx
from calfarm_kin.locomotion.params import loco_param


def _elu(x):
    return np.where(x > 0, x, np.exp(x) - 1.0)


def _tiny_net(tmp_path, seed=0, hidden=16, scale=0.05):
    rng = np.random.default_rng(seed)
    w = [rng.normal(0, scale, (hidden, OBS_DIM)), rng.normal(0, scale, (12, hidden))]
    b = [rng.normal(0, scale, hidden), rng.normal(0, scale, 12)]
    return w, b, mlp_onnx(w, b, tmp_path / "tiny.onnx")


@pytest.fixture(scope="module")
def env():
    return WalkEnv()


def test_observation_layout_is_the_papers():
    assert OBS_DIM == 45
    assert [n for n, _ in OBS_LAYOUT] == [
        "base_ang_vel",
        "projected_gravity",
        "velocity_command",
        "joint_pos",
        "joint_vel",
        "last_action",
    ]
    assert obs_slices()["last_action"] == slice(33, 45)


def test_env_rates_spaces_and_observation_order(env):
    assert env.observation_space.shape == (45,) and env.action_space.shape == (12,)
    assert env.decimation == 4 and env.sim.model.opt.timestep == pytest.approx(0.005)
    assert env.control_dt == pytest.approx(1 / 50)
    assert env.max_steps == 1000  # 20 s episodes at 50 Hz
    obs, info = env.reset(seed=3)
    sl = obs_slices()
    assert np.allclose(obs[sl["velocity_command"]], info["command"])
    assert np.allclose(obs[sl["projected_gravity"]], [0, 0, -1], atol=1e-6)
    assert np.allclose(obs[sl["joint_pos"]], 0, atol=1e-6)  # starts at the nominal pose
    assert np.allclose(obs[sl["last_action"]], 0)
    a = np.linspace(-1, 1, 12)
    obs, r, term, trunc, _ = env.step(a)
    assert np.allclose(obs[sl["last_action"]], a)
    assert np.isfinite(r) and not term and not trunc


def test_observation_gravity_and_angular_velocity_in_body_frame(env):
    q = env.q_nominal.copy()
    rot = pin.utils.rpyToMatrix(0.3, 0.0, 0.0)  # rolled 0.3 rad
    q[3:7] = pin.Quaternion(rot).coeffs()
    v = np.zeros(env.robot.model.nv)
    v[3:6] = (0.1, 0.2, 0.3)
    obs = build_observation(
        q, v, env.legs.q_idx, env.legs.v_idx, env.q_nom_legs, (0.1, 0.0, 0.0), np.zeros(12)
    )
    sl = obs_slices()
    assert np.allclose(obs[sl["projected_gravity"]], rot.T @ [0, 0, -1], atol=1e-6)
    assert np.allclose(obs[sl["base_ang_vel"]], (0.1, 0.2, 0.3))
    with pytest.raises(CalfarmError):
        build_observation(
            q, v, env.legs.q_idx, env.legs.v_idx, env.q_nom_legs, (0, 0), np.zeros(12)
        )


def test_randomisation_ranges_are_the_papers(env):
    seen = []
    for seed in range(20):
        env.reset(seed=seed)
        seen.append(env.world_params)
    mu = [s["friction"] for s in seen]
    e = [s["restitution"] for s in seen]
    dm = [s["added_base_mass_kg"] for s in seen]
    assert 0.3 <= min(mu) and max(mu) <= 1.2 and max(mu) - min(mu) > 0.4
    assert 0.0 <= min(e) and max(e) <= 0.15
    assert -1.0 <= min(dm) and max(dm) <= 3.0 and max(dm) - min(dm) > 1.5
    m = env.sim.model
    assert m.geom_friction[env.foot_geoms[0], 0] == pytest.approx(seen[-1]["friction"])
    assert (loco_param("rand_friction_min"), loco_param("rand_friction_max")) == (0.3, 1.2)


def test_reward_prefers_tracking_the_command(env):
    env.fixed_command = (0.0, 0.0, 0.0)
    env.reset(seed=0)
    _, r_still, *_ = env.step(np.zeros(12))
    env.fixed_command = (0.6, 0.0, 0.0)
    env.reset(seed=0)
    _, r_cmd, *_ = env.step(np.zeros(12))
    env.fixed_command = None
    assert r_still > r_cmd  # standing still tracks (0, 0, 0) better than (0.6, 0, 0)


def test_onnx_round_trip_matches_numpy(tmp_path, env):
    w, b, path = _tiny_net(tmp_path)
    pol = OnnxPolicy(env.robot, path)
    obs, _ = env.reset(seed=1)
    ref = w[1] @ _elu(w[0] @ obs + b[0]) + b[1]
    assert np.allclose(pol.act(obs), ref, atol=1e-5)


def test_onnx_policy_drives_the_env_and_the_walk_scenario(tmp_path, env):
    _, _, path = _tiny_net(tmp_path, scale=0.01)
    pol = OnnxPolicy(env.robot, path)
    pol.reset(env.sim)
    pol.command(0.2, 0.0, 0.0)
    for _ in range(25):
        out = pol.step(env.sim)
        assert out.q_target.shape == (env.robot.model.nq,) and out.tau_ff.shape == (
            env.robot.model.nv,
        )
        env.sim.command(out.q_target, out.tau_ff)
        env.sim.step(env.decimation)
    assert np.allclose(
        pol.last_action,
        pol.act(
            build_observation(
                env.sim.q(),
                env.sim.v(),
                env.legs.q_idx,
                env.legs.v_idx,
                env.q_nom_legs,
                pol.cmd.as_array(),
                pol.last_action,
            )
        ),
        atol=0.5,
    )
    from calfarm_kin.locomotion.run import WalkOptions, run_walk

    res = run_walk(
        options=WalkOptions(vx=0.2, duration_s=1.5, policy=str(path), measure_after_s=0.5)
    )
    assert res.details["controller"] == "OnnxPolicy"
    with pytest.raises(CalfarmError, match="vx"):
        pol.command(float("nan"), 0, 0)


def test_bad_networks_rejected(tmp_path, env):
    with pytest.raises(CalfarmError, match="45"):
        mlp_onnx([np.zeros((12, 10))], [np.zeros(12)], tmp_path / "bad.onnx")
    with pytest.raises(CalfarmError, match="not found"):
        OnnxPolicy(env.robot, tmp_path / "missing.onnx")


@pytest.mark.skipif(
    importlib.util.find_spec("torch") is None
    or importlib.util.find_spec("stable_baselines3") is None,
    reason="needs the train extra: pip install -e '.[train]'",
)
@pytest.mark.slow
def test_training_runs_end_to_end_and_exports_the_actor(tmp_path):
    import torch
    from stable_baselines3 import PPO

    from calfarm_kin.locomotion.train import export_actor, train

    info = train(
        timesteps=128, out=tmp_path / "p.onnx", n_steps=64, batch_size=32, net_arch=[32, 16]
    )
    assert info["timesteps"] >= 128
    env = WalkEnv()
    pol = OnnxPolicy(env.robot, info["onnx"])
    obs, _ = env.reset(seed=0)
    assert pol.act(obs).shape == (12,)
    # the export is the SB3 actor's mean action
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=32,
        device="cpu",
        policy_kwargs=dict(net_arch=dict(pi=[32], vf=[32]), activation_fn=torch.nn.ELU),
    )
    export_actor(model, tmp_path / "q.onnx")
    mean, _ = model.predict(obs, deterministic=True)
    assert np.allclose(
        OnnxPolicy(env.robot, tmp_path / "q.onnx").act(obs), np.clip(mean, -10, 10), atol=1e-4
    )
