"""The Gymnasium view of the environments (``envs.gymnasium``, the optional ``peer`` extra)."""

import warnings

import dm_env
import numpy as np
import pytest
from dm_env import specs

import envs
from mlac.app.benchmark.tasks import DEFAULT

gymnasium = pytest.importorskip("gymnasium")
view = pytest.importorskip("envs.gymnasium")


def episode(env, actions, **reset):
    """The rewards, observations and the last step's (terminated, truncated) of one episode of
    the view under ``actions`` (cycled)."""
    observation, _ = env.reset(**reset)
    rewards, observations, t = [], [observation], 0
    while True:
        observation, reward, terminated, truncated, _ = env.step(actions[t % len(actions)])
        rewards.append(reward)
        observations.append(observation)
        t += 1
        if terminated or truncated:
            return np.array(rewards), np.array(observations), (terminated, truncated)


def dm_episode(env, actions):
    timestep = env.reset()
    rewards, observations, t = [], [envs.flatten_observation(timestep.observation)], 0
    while not timestep.last():
        timestep = env.step(np.asarray(actions[t % len(actions)], dtype=np.float64))
        rewards.append(timestep.reward)
        observations.append(envs.flatten_observation(timestep.observation))
        t += 1
    return np.array(rewards), np.array(observations)


@pytest.mark.parametrize(
    "name", ["pendulum/swingup", "cartpole/swingup", "dm_control:pendulum/swingup"]
)
def test_the_spaces_match_the_dm_env_specs(name):
    env, dm = view.make(name), envs.make(name)
    action = dm.action_spec()
    assert env.action_space.shape == action.shape and env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, np.float32(action.minimum))
    np.testing.assert_array_equal(env.action_space.high, np.float32(action.maximum))
    size = envs.flatten_observation(dm.reset().observation).size
    assert env.observation_space.shape == (size,) and env.observation_space.dtype == np.float32
    assert np.isneginf(env.observation_space.low).all()
    assert np.isposinf(env.observation_space.high).all()
    observation, info = env.reset()
    assert observation.dtype == np.float32 and observation in env.observation_space
    assert info == {}


def test_a_pendulum_episode_lasts_its_100_steps_and_ends_truncated():
    rewards, observations, (terminated, truncated) = episode(
        view.make("pendulum/swingup"), [np.zeros(1, np.float32)]
    )
    assert len(rewards) == 100 and len(observations) == 101
    assert truncated and not terminated
    assert rewards.dtype == np.float64 and np.isfinite(rewards).all()


@pytest.mark.parametrize("name", ["pendulum/swingup", "dm_control:pendulum/swingup"])
def test_the_returns_of_fixed_actions_are_the_dm_env_environments(name):
    actions = [np.array([a], np.float32) for a in (1.0, -0.5, 0.25, -1.0, 0.0)]
    for seed in (3, 4):
        rewards, observations, _ = episode(view.make(name, {"random": seed}), actions)
        expected, expected_observations = dm_episode(envs.make(name, {"random": seed}), actions)
        np.testing.assert_array_equal(rewards, expected)
        np.testing.assert_array_equal(observations, expected_observations.astype(np.float32))


def test_an_action_repeat_is_envs_action_repeat():
    actions = [np.array([a], np.float32) for a in (3.0, -3.0, 1.0)]
    rewards, _, (_, truncated) = episode(view.make("pendulum/swingup", action_repeat=3), actions)
    expected, _ = dm_episode(envs.ActionRepeat(envs.make("pendulum/swingup"), 3), actions)
    assert len(rewards) == 34 and truncated
    np.testing.assert_array_equal(rewards, expected)


@pytest.mark.parametrize("name", ["dm_control:pendulum/swingup", "dm_control:cartpole/swingup"])
def test_reset_seed_seeds_the_task_as_its_random_keyword_does(name):
    """``reset(seed=s)`` twice: the same initial state, that of a task built with
    ``random=s``; and the episodes after it too.  Without a seed, ``task_kwargs["random"]``
    still decides (two views of one ``random`` agree; another differs)."""
    env = view.make(name, {"random": 5})
    first = [env.reset(seed=1)[0] for _ in range(2)]
    np.testing.assert_array_equal(first[0], first[1])
    built = view.make(name, {"random": 1})
    np.testing.assert_array_equal(first[0], built.reset()[0])
    np.testing.assert_array_equal(env.reset()[0], built.reset()[0])  # the next episode too
    assert not np.array_equal(view.make(name).reset(seed=2)[0], first[0])
    unseeded = [view.make(name, {"random": r}).reset()[0] for r in (5, 5, 6)]
    np.testing.assert_array_equal(unseeded[0], unseeded[1])
    assert not np.array_equal(unseeded[0], unseeded[2])
    dm = envs.make(name, {"random": 5})
    np.testing.assert_array_equal(
        unseeded[0], np.float32(envs.flatten_observation(dm.reset().observation))
    )


def test_a_seed_a_random_state_cannot_take_is_refused():
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*32\)"):
        view.make("dm_control:pendulum/swingup").reset(seed=2**32)


class Terminating(dm_env.Environment):
    """Two steps, the second terminal (discount 0)."""

    def __init__(self, maximum=1.0):
        self.maximum, self.t = maximum, 0

    def reset(self):
        self.t = 0
        return dm_env.restart(np.zeros(2))

    def step(self, action):
        self.t += 1
        if self.t == 2:
            return dm_env.termination(1.5, np.ones(2))
        return dm_env.transition(0.5, np.full(2, 0.5))

    def observation_spec(self):
        return specs.Array((2,), np.float64)

    def action_spec(self):
        return specs.BoundedArray((1,), np.float64, -1.0, self.maximum)


def test_a_terminal_step_is_terminated_and_stepping_past_the_end_is_refused():
    env = view.DmEnvView(Terminating(), "terminating")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    rewards, observations, (terminated, truncated) = episode(env, [np.zeros(1)])
    np.testing.assert_array_equal(rewards, [0.5, 1.5])
    assert terminated and not truncated
    np.testing.assert_array_equal(observations[-1], np.ones(2, np.float32))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))


def test_an_unbounded_action_spec_is_refused_naming_the_task():
    with pytest.raises(ValueError, match=r"my-task.*infinite"):
        view.DmEnvView(Terminating(np.inf), "my-task")


def test_a_bad_name_is_envs_error():
    with pytest.raises(ValueError, match="unknown domain"):
        view.make("nope/swingup")


@pytest.mark.parametrize("name", [task.env for task in DEFAULT])
def test_gymnasiums_env_checker_passes_on_every_task_of_the_benchmark(name):
    """Its step-determinism check too: ``reset(seed=...)`` seeds the task's initial states."""
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # infinite observation bounds, [-3, 3] actions
        check_env(view.make(name), skip_render_check=True)
