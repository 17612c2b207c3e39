"""The generic task over a user's MJCF model (``envs.mjcf.load_mjcf``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import envs
from envs import mjcf

PENDULUM = """
<mujoco model="pendulum">
  <option timestep="0.01"/>
  <worldbody>
    <body>
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.01"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor" joint="hinge" ctrlrange="-2 2"/>
  </actuator>
  <keyframe>
    <key name="down" qpos="3" qvel="0.5"/>
    <key name="tilted" qpos="0.2"/>
  </keyframe>
</mujoco>
"""

# The default compiler angle is degrees: range="-90 90" is ±pi/2 in the compiled model.
TWO_HINGES = """
<mujoco>
  <worldbody>
    <body>
      <joint name="shoulder" type="hinge" axis="0 1 0" range="-90 90"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="1"/>
      <body pos="0 0 0.5">
        <joint name="elbow" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="elbow" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""

CARTPOLE = """
<mujoco>
  <option timestep="0.004"/>
  <worldbody>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.2 0.05 0.05" mass="1"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 1" size="0.02" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" ctrlrange="-10 10"/>
    <motor name="twist" joint="hinge" ctrlrange="-0.5 1.5"/>
  </actuator>
</mujoco>
"""


def write(tmp_path: Path, xml: str, name: str = "model.xml") -> Path:
    path = tmp_path / name
    path.write_text(xml)
    return path


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def step_from(env, qpos, qvel, action):
    """Resets, sets the state, steps once with ``action``; returns the TimeStep."""
    env.reset()
    env.physics.data.qpos[:] = qpos
    env.physics.data.qvel[:] = qvel
    env.physics.forward()
    return env.step(np.asarray(action, dtype=np.float64))


def test_pendulum_specs_angles_reward_and_gradient(tmp_path):
    env = mjcf.load_mjcf(write(tmp_path, PENDULUM))
    obs_spec = env.observation_spec()
    assert list(obs_spec) == ["position", "velocity"]
    assert obs_spec["position"].shape == (1,) and obs_spec["velocity"].shape == (1,)
    spec = env.action_spec()
    assert spec.shape == (1,)
    np.testing.assert_array_equal(spec.minimum, [-2.0])
    np.testing.assert_array_equal(spec.maximum, [2.0])
    angles = env.task.angle_observations()
    np.testing.assert_array_equal(angles["position"], [True])
    assert angles["velocity"] is False

    info = envs.model_info(env)
    np.testing.assert_array_equal(info.angle_mask, [True, False])
    np.testing.assert_array_equal(info.action_low, [-2.0])
    np.testing.assert_array_equal(info.action_high, [2.0])
    assert info.reward_input_gradient is not None

    # The observed angle is wrapped to [-pi, pi).
    env.reset()
    env.physics.data.qpos[0] = 3 * math.pi / 2 + 0.1
    obs = env.task.get_observation(env.physics)
    assert obs["position"][0] == pytest.approx(-math.pi / 2 + 0.1)

    # The reward is of the pre-step state and the applied input (defaults Q = diag(1, 0.1),
    # P = 0.1); the pre-step angle 3 pi/2 + 0.1 counts as -pi/2 + 0.1.
    ts = step_from(env, [3 * math.pi / 2 + 0.1], [0.7], [1.5])
    expected = -((-math.pi / 2 + 0.1) ** 2 + 0.1 * 0.7**2 + 0.1 * 1.5**2)
    assert ts.reward == pytest.approx(expected, rel=1e-12)

    # An out-of-range action is saturated to ctrlrange, in the reward too.
    ts = step_from(env, [0.0], [0.0], [5.0])
    assert ts.reward == pytest.approx(-0.1 * 2.0**2, rel=1e-12)
    np.testing.assert_array_equal(env.physics.data.ctrl, [2.0])

    gradient = info.reward_input_gradient(np.zeros(2), np.array([1.5]))
    assert gradient.shape == (1,) and gradient.dtype == np.float64
    np.testing.assert_allclose(gradient, [-2 * 0.1 * 1.5])


def test_limited_and_unlimited_hinges_with_one_actuator(tmp_path):
    env = mjcf.load_mjcf(write(tmp_path, TWO_HINGES))
    assert env.observation_spec()["position"].shape == (2,)
    assert env.observation_spec()["velocity"].shape == (2,)
    assert env.action_spec().shape == (1,)
    angles = env.task.angle_observations()
    np.testing.assert_array_equal(angles["position"], [False, True])
    np.testing.assert_array_equal(envs.model_info(env).angle_mask, [False, True, False, False])
    assert not envs.model_info(env).translation_mask.any()  # hinges only

    ranges = env.task.observation_ranges()
    assert list(ranges) == ["position", "velocity"]
    low, high = ranges["position"]
    np.testing.assert_allclose(low, [-math.pi / 2, -math.pi])
    np.testing.assert_allclose(high, [math.pi / 2, math.pi])
    low, high = ranges["velocity"]
    assert np.isnan(low).all() and np.isnan(high).all() and low.shape == (2,)

    # The limited hinge is not wrapped (it cannot reach ±pi anyway), the unlimited one is.
    env.reset()
    env.physics.data.qpos[:] = [1.0, 4.0]
    np.testing.assert_allclose(env.task.get_observation(env.physics)["position"], [1.0, wrap(4)])


def test_slide_and_hinge_with_two_actuators(tmp_path):
    env = mjcf.load_mjcf(write(tmp_path, CARTPOLE))
    spec = env.action_spec()
    np.testing.assert_array_equal(spec.minimum, [-10.0, -0.5])
    np.testing.assert_array_equal(spec.maximum, [10.0, 1.5])
    info = envs.model_info(env)
    np.testing.assert_array_equal(info.action_low, [-10.0, -0.5])
    np.testing.assert_array_equal(info.action_high, [10.0, 1.5])
    np.testing.assert_array_equal(info.angle_mask, [False, True, False, False])
    # the slide's position and velocity are translational (defaults.Rules.translation_weight)
    np.testing.assert_array_equal(info.translation_mask, [True, False, True, False])
    low, high = env.task.observation_ranges()["position"]
    assert np.isnan(low[0]) and np.isnan(high[0])  # an unlimited slide
    assert (low[1], high[1]) == (-math.pi, math.pi)

    gradient = env.task.reward_input_gradient(np.zeros(4), np.array([3.0, -0.5]))
    assert gradient.shape == (2,)
    np.testing.assert_allclose(gradient, [-0.6, 0.1])

    # Each input saturates to its own range.
    ts = step_from(env, [0.0, 0.0], [0.0, 0.0], [20.0, -3.0])
    assert ts.reward == pytest.approx(-0.1 * (10.0**2 + 0.5**2), rel=1e-12)


def test_target_and_weights_shape_the_reward(tmp_path):
    q = (2.0, 3.0, 0.5, 0.25)
    p = (0.2, 4.0)
    target = (1.0, math.pi - 0.1, -1.0, 0.5)
    env = mjcf.load_mjcf(write(tmp_path, CARTPOLE), target=target, state_weights=q, input_weights=p)
    qpos, qvel, u = [1.5, -math.pi + 0.1], [0.0, 2.0], [1.0, -0.5]
    ts = step_from(env, qpos, qvel, u)
    # The angle difference (-pi + 0.1) - (pi - 0.1) wraps to 0.2.
    d = np.array([0.5, 0.2, 1.0, 1.5])
    expected = -(float(np.dot(q, d * d)) + p[0] * 1.0 + p[1] * 0.25)
    assert ts.reward == pytest.approx(expected, rel=1e-12)
    np.testing.assert_allclose(env.task.reward_input_gradient(np.zeros(4), u), [-0.4, 4.0])


def test_initial_states(tmp_path):
    path = write(tmp_path, PENDULUM)
    obs = mjcf.load_mjcf(path).reset().observation  # qpos0 at rest
    np.testing.assert_array_equal(obs["position"], [0.0])
    np.testing.assert_array_equal(obs["velocity"], [0.0])

    obs = mjcf.load_mjcf(path, keyframe="down").reset().observation
    np.testing.assert_allclose(obs["position"], [3.0])
    np.testing.assert_allclose(obs["velocity"], [0.5])
    obs = mjcf.load_mjcf(path, keyframe="tilted").reset().observation
    np.testing.assert_allclose(obs["position"], [0.2])
    np.testing.assert_allclose(obs["velocity"], [0.0])

    env = mjcf.load_mjcf(path, initial_state=(4.0, -1.0))
    for _ in range(2):  # every episode starts there
        obs = env.reset().observation
        np.testing.assert_allclose(obs["position"], [wrap(4.0)])
        np.testing.assert_allclose(obs["velocity"], [-1.0])
        env.step(np.array([1.0]))


def test_initial_noise_is_seeded(tmp_path):
    path = write(tmp_path, CARTPOLE)

    def first(seed):
        obs = mjcf.load_mjcf(path, initial_noise=0.1, random=seed).reset().observation
        return np.concatenate([obs["position"], obs["velocity"]])

    a, b, c = first(1), first(1), first(2)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.all(a != 0.0)  # noise on every element
    assert np.all(np.abs(a) < 1.0)


def test_timesteps_and_episode_length(tmp_path):
    path = write(tmp_path, CARTPOLE)  # model timestep 4 ms
    env = mjcf.load_mjcf(path)  # 0.05 s control steps: ceil(12.5) = 13 sub-steps
    assert env.physics.model.opt.timestep == pytest.approx(0.05 / 13)
    assert env.step_limit == 100
    assert envs.model_info(env).action_low.shape == (2,)

    env = mjcf.load_mjcf(
        path, time_limit=1.0, environment_kwargs={"control_timestep": 0.1, "n_sub_steps": 4}
    )
    assert env.physics.model.opt.timestep == pytest.approx(0.025)
    assert env.control_timestep() == pytest.approx(0.1)
    ts, steps = env.reset(), 0
    while not ts.last():
        ts = env.step(np.zeros(2))
        steps += 1
    assert steps == 10
    assert env.physics.data.time == pytest.approx(1.0)

    env = mjcf.load_mjcf(path, environment_kwargs={"control_timestep": 0.02})
    assert env.physics.model.opt.timestep == pytest.approx(0.004)  # 5 sub-steps, exactly


def test_relative_include_resolves_against_the_model_folder(tmp_path):
    folder = tmp_path / "plant"
    folder.mkdir()
    body = PENDULUM[PENDULUM.index("<worldbody>") : PENDULUM.index("</worldbody>") + 12]
    write(folder, f"<mujoco>{body}</mujoco>", "body.xml")
    main = PENDULUM.replace(body, '<include file="body.xml"/>')
    env = mjcf.load_mjcf(write(folder, main, "main.xml"), keyframe="down")
    np.testing.assert_allclose(env.reset().observation["position"], [3.0])


def replace(xml: str, old: str, new: str) -> str:
    assert old in xml
    return xml.replace(old, new)


@pytest.mark.parametrize(
    ("xml", "match"),
    [
        (
            '<mujoco><worldbody><geom size="0.1"/></worldbody></mujoco>',
            "the model has no joints: it needs at least one hinge or slide joint",
        ),
        (
            replace(
                PENDULUM,
                '<actuator>\n    <motor name="motor" joint="hinge" ctrlrange="-2 2"/>\n'
                "  </actuator>",
                "",
            ),
            "the model has no actuators",
        ),
        (
            replace(PENDULUM, ' ctrlrange="-2 2"', ""),
            r"actuator 'motor' has no control range.*ctrlrange",
        ),
        (
            replace(PENDULUM, 'ctrlrange="-2 2"', 'ctrllimited="false" ctrlrange="-2 2"'),
            r"actuator 'motor' has a ctrlrange but ctrllimited=\"false\"",
        ),
        (
            replace(PENDULUM, "<option", '<compiler autolimits="false"/>\n  <option'),
            "(?s)cannot load model file.*actuator has `ctrlrange` but not `ctrllimited`",
        ),
        (
            replace(PENDULUM, 'type="hinge"', 'type="ball"'),
            r"joint 'hinge' is a ball joint: only hinge and slide joints are supported",
        ),
        (
            replace(PENDULUM, 'type="hinge" axis="0 1 0"', 'type="free"'),
            r"joint 'hinge' is a free joint: only hinge and slide joints are supported",
        ),
    ],
    ids=[
        "no-joints",
        "no-actuators",
        "no-ctrlrange",
        "ctrllimited-false",
        "autolimits-false",
        "ball",
        "free",
    ],
)
def test_unsupported_models_are_refused(tmp_path, xml, match):
    with pytest.raises(ValueError, match=match):
        mjcf.load_mjcf(write(tmp_path, xml))


def test_bad_files_are_refused(tmp_path):
    missing = tmp_path / "missing.xml"
    with pytest.raises(ValueError, match=r"model file .*missing\.xml.* does not exist"):
        mjcf.load_mjcf(missing)
    with pytest.raises(ValueError, match="is not a file"):
        mjcf.load_mjcf(tmp_path)
    broken = write(tmp_path, "<mujoco><worldbody>", "broken.xml")
    with pytest.raises(ValueError, match=r"broken\.xml.*XML parse error"):
        mjcf.load_mjcf(broken)
    wrong = write(tmp_path, replace(PENDULUM, 'joint="hinge"', 'joint="nope"'), "wrong.xml")
    with pytest.raises(ValueError, match=r"wrong\.xml.*unknown transmission target 'nope'"):
        mjcf.load_mjcf(wrong)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"keyframe": "up"}, r"unknown keyframe 'up'; the model's keyframes: 'down', 'tilted'"),
        ({"keyframe": "down", "initial_state": (0, 0)}, "initial_state or keyframe, not both"),
        ({"state_weights": (1.0,)}, "state_weights must be 2 finite numbers"),
        ({"state_weights": (1.0, -0.1)}, "state_weights must be >= 0"),
        ({"input_weights": (0.1, 0.1)}, "input_weights must be 1 finite numbers"),
        ({"input_weights": 0.1}, "input_weights must be a sequence of 1 finite numbers"),
        ({"input_weights": (-1.0,)}, "input_weights must be >= 0"),
        ({"target": (0.0, 0.0, 0.0)}, "target must be 2 finite numbers"),
        ({"target": (0.0, math.nan)}, "target must be 2 finite numbers"),
        ({"initial_state": (0.0,)}, "initial_state must be 2 finite numbers"),
        ({"initial_noise": -0.1}, "initial_noise must be a finite number >= 0"),
    ],
)
def test_bad_arguments_are_refused(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        mjcf.load_mjcf(write(tmp_path, PENDULUM), **kwargs)
