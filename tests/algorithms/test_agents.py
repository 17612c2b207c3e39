"""SAC, MLAC and RMAC: gradients, the RMAC inverse, persistence, determinism and learning."""

import copy
import math

import dm_env
import numpy as np
import pytest

from mlac import config as cfg
from mlac.agents import MLAC, RMAC, MLACConfig, make_agent
from mlac.agents.base import Exploration
from mlac.app.experiment import load_agent, make_environment, run_experiment, task_info
from mlac.approximators.base import Approximator
from mlac.loop import EnvironmentLoop
from mlac.rules import explores, td_error
from mlac.spec import TaskInfo

PENDULUM = TaskInfo([-3.0], [3.0], [True, False], lambda x, u: -2.0 * u)


class Linear(Approximator):
    """y = W x + c: an analytic stand-in with a known Jacobian (it does not learn)."""

    def __init__(self, w, c):
        w = np.atleast_2d(np.asarray(w, float))
        self._init_common(w.shape[1], w.shape[0], 0.0, 0.0, None, None)
        self.w, self.c = w, np.asarray(c, float)

    def value(self, x):
        return self.w @ x + self.c

    def value_and_jacobian(self, x):
        return self.value(x), self.w.copy()

    def predict(self, xs):
        return xs @ self.w.T + self.c

    def update(self, x, error, target):
        pass

    def reset_traces(self):
        pass

    def reset(self):
        pass

    def state_dict(self):
        return {"w": self.w, "c": self.c}

    def load_state_dict(self, state):
        self.w, self.c = state["w"], state["c"]


def trained_agent(algo, approx, episodes=3, seed=0):
    config = cfg.preset(algo, approx, "quick")
    config.episodes = episodes
    return run_experiment(config, seed)


def observation(x):
    return {"angle": np.array([x[0]]), "velocity": np.array([x[1]])}


def mlac_actor_error(settings, critic, process, x, u):
    """MLAC's actor error g at (x, u): one learning step of an agent whose actor outputs u."""
    agent = MLAC(
        settings,
        PENDULUM,
        {"critic": critic, "actor": Linear(np.zeros((1, 2)), u), "process": process},
        np.random.default_rng(0),
    )
    agent.observe_first(dm_env.restart(observation(x)))
    action = agent.select_action(observation(x))
    agent.observe(action, dm_env.transition(-1.0, observation(x + 0.01)))
    agent.update()
    return agent.actor_error


def test_td_error_bootstraps_at_truncation_only():
    assert td_error(-1.0, 1.0, 0.97, 2.0, 3.0) == pytest.approx(-1.0 + 0.97 * 3.0 - 2.0)
    assert td_error(-1.0, 0.0, 0.97, 2.0, 3.0) == pytest.approx(-3.0)


def test_exploration_schedule_draws_every_interval_steps():
    assert [k for k in range(9) if explores(k, 0, 3)] == [0, 3, 6]
    assert [k for k in range(9) if explores(k, 5, 1)] == list(range(9))
    # RMAC in the authors' code: shifted by one step, u_0 only in the first episode
    assert [k for k in range(9) if explores(k, 0, 3, shifted=True)] == [0, 1, 4, 7]
    assert [k for k in range(9) if explores(k, 1, 3, shifted=True)] == [1, 4, 7]
    e = Exploration(1.0, 3, 1, np.random.default_rng(0))
    draws = [e.draw()[0] for _ in range(5)]
    assert len(set(draws)) == 5 and all(d != 0 for d in draws)
    assert Exploration(0.0, 3, 1, np.random.default_rng(0)).draw()[0] == 0


@pytest.mark.slow
@pytest.mark.parametrize("approx", ["rbf", "llr"])
def test_mlac_gradient_is_the_derivative_of_reward_plus_value(approx):
    result = trained_agent("mlac", approx, episodes=4)
    agent = result.agent
    assert isinstance(agent, MLAC)
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(50):
        x = np.array([rng.uniform(-3, 3), rng.uniform(-8, 8)])
        u = np.array([rng.uniform(-2.5, 2.5)])

        def objective(v, x=x):
            x_next = agent.process.value(np.concatenate((x, [v])))
            return -(v**2) + agent.gamma * agent.critic.value(x_next)[0]

        h = 1e-6
        fd = (objective(u[0] + h) - objective(u[0] - h)) / (2 * h)
        # LLR is piecewise linear: only compare where both sides share the local model.
        left, right = objective(u[0] - 2 * h), objective(u[0] + 2 * h)
        if abs((right - left) / (4 * h) - fd) > 1e-6 * max(1.0, abs(fd)):
            continue
        settings = MLACConfig(zero_gradient_near_bounds=False)
        critic, process = copy.deepcopy(agent.critic), copy.deepcopy(agent.process)
        g = mlac_actor_error(settings, critic, process, x, u)
        assert g[0] == pytest.approx(fd, rel=1e-5, abs=1e-6)
        checked += 1
    assert checked >= 10


def test_mlac_zeroes_the_model_gradient_near_the_bounds_for_rbf():
    agent = trained_agent("mlac", "rbf", episodes=2).agent
    assert agent.settings.zero_gradient_near_bounds  # the preset's choice for RBF
    x = np.array([1.0, 2.0])

    def g(u):
        critic, process = copy.deepcopy(agent.critic), copy.deepcopy(agent.process)
        return mlac_actor_error(agent.settings, critic, process, x, np.array([u]))[0]

    assert g(2.9) == pytest.approx(-2 * 2.9)  # only dr/du is left
    assert g(2.7) != pytest.approx(-2 * 2.7)
    assert not cfg.preset("mlac", "llr").agent.zero_gradient_near_bounds


def test_eq3_gradient_has_no_reward_term():
    settings = cfg.set_field(cfg.preset("mlac", "rbf"), "agent.gradient", "eq3").agent
    critic = Linear([[-1.0, -0.5]], [0.0])
    process = Linear([[1.0, 0.0, 0.2], [0.0, 1.0, 0.7]], [0.0, 0.0])
    g = mlac_actor_error(settings, critic, process, np.zeros(2), np.array([1.0]))
    assert g[0] == pytest.approx(-1.0 * 0.2 - 0.5 * 0.7)


def test_rmac_picks_the_best_corner_and_inverts_a_linear_model():
    a = np.array([[1.0, 0.03], [0.1, 0.95]])
    b = np.array([[0.01], [0.9]])
    process = Linear(np.hstack((a, b)), [0.0, 0.0])
    critic = Linear([[0.0, 1.0]], [0.0])  # V increases with the velocity
    x = np.array([0.3, -1.0])
    desired = a @ x + b[:, 0] * 1.7  # reachable with u = 1.7
    reference = Linear(np.zeros((2, 2)), desired)
    agent = RMAC(
        cfg.preset("rmac", "rbf").agent,
        PENDULUM,
        {"critic": critic, "process": process, "reference": reference},
        np.random.default_rng(0),
    )
    x_r = agent.best_reachable_state(x)
    np.testing.assert_allclose(x_r, a @ x + b[:, 0] * 3.0)  # the +3 corner has higher V
    agent._u = np.array([-0.4])  # previous action: the expansion point
    np.testing.assert_allclose(agent._policy(x), [1.7], atol=1e-12)
    reference.c = a @ x + b[:, 0] * 10.0  # unreachable: saturated
    np.testing.assert_allclose(agent._policy(x), [3.0])


@pytest.mark.parametrize("inverse", ["taylor", "code"])
def test_rmac_inverse_variants_agree_on_a_linear_model_and_differ_without_input_slope(inverse):
    a = np.array([[1.0, 0.03], [0.1, 0.95]])
    b = np.array([[0.01], [0.9]])
    process = Linear(np.hstack((a, b)), [0.0, 0.0])
    x_k, x = np.array([0.2, -0.5]), np.array([0.3, -1.0])
    reference = Linear(np.zeros((2, 2)), a @ x + b[:, 0] * 1.7)
    config = cfg.set_field(cfg.preset("rmac", "llr"), "agent.inverse", inverse)
    agent = RMAC(
        config.agent,
        PENDULUM,
        {"critic": Linear([[0.0, 1.0]], [0.0]), "process": process, "reference": reference},
        np.random.default_rng(0),
    )
    agent._x_tm1, agent._u = x_k, np.array([-0.4])  # the previous pair (x_k-1, u_k-1)
    np.testing.assert_allclose(agent._policy(x), [1.7], atol=1e-12)
    process.w[:, 2] = 0.0  # a model without input slope
    expected = 0.0 if inverse == "code" else -0.4  # absolute: u = 0; increment: keeps u_k-1
    np.testing.assert_allclose(agent._policy(x), [expected])


def test_rmac_uses_every_corner_of_a_two_input_box():
    task = TaskInfo([-1.0, -2.0], [1.0, 2.0], [False, False])
    config = cfg.preset("rmac", "rbf")
    process = Linear(np.hstack((np.eye(2), np.diag([1.0, -1.0]))), [0.0, 0.0])
    critic = Linear([[1.0, 1.0]], [0.0])
    agent = RMAC(
        config.agent,
        task,
        {"critic": critic, "process": process, "reference": Linear(np.eye(2), [0.0, 0.0])},
        np.random.default_rng(0),
    )
    assert agent.corners.shape == (4, 2)
    np.testing.assert_allclose(agent.best_reachable_state(np.zeros(2)), [1.0, 2.0])  # u=(1,-2)


@pytest.mark.parametrize(("algo", "approx"), [("sac", "llr"), ("mlac", "rbf"), ("rmac", "llr")])
def test_save_load_gives_the_same_greedy_actions(tmp_path, algo, approx):
    result = trained_agent(algo, approx, episodes=3)
    agent = result.agent
    agent.load_state_dict(result.final_state)  # the file holds the agent before its final episode
    path = result.save_agent(tmp_path / "agent.npz")
    loaded, config = load_agent(path)
    assert not loaded.exploring and config == result.config
    env = make_environment(config, 0)
    agent.exploring = False
    for ts_agent in (agent, loaded):
        ts_agent.observe_first(env.reset())
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = {"angle": np.array([rng.uniform(-math.pi, math.pi)]), "velocity": rng.normal(size=1)}
        agent._u = loaded._u = rng.uniform(-3, 3, 1)
        np.testing.assert_array_equal(agent.select_action(x), loaded.select_action(x))


def test_load_rejects_missing_and_corrupt_files(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_agent(tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="not a readable mlac agent file"):
        load_agent(bad)


def test_same_seed_same_returns_and_seeds_differ():
    a = trained_agent("sac", "rbf", episodes=3, seed=5).returns
    b = trained_agent("sac", "rbf", episodes=3, seed=5).returns
    c = trained_agent("sac", "rbf", episodes=3, seed=6).returns
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("algo", "approx", "episodes"),
    [
        ("sac", "rbf", 90),  # SAC-RBF first gets worse, then learns (ep. 50: about -1900)
        ("sac", "llr", 30),
        ("mlac", "rbf", 60),  # MLAC-RBF learns more slowly (ep. 51-60: about -3200)
        ("mlac", "llr", 30),
        ("rmac", "rbf", 30),
        ("rmac", "llr", 30),
    ],
)
def test_each_agent_improves_within_a_short_run(algo, approx, episodes):
    curves = np.stack([trained_agent(algo, approx, episodes, seed=s).returns for s in range(3)])
    assert curves[:, -10:].mean() > curves[:, :5].mean() + 300, curves.mean(0)


def test_greedy_final_episode_does_not_explore():
    config = cfg.preset("sac", "rbf")
    config.episodes = 2
    env = make_environment(config, 0)
    agent = make_agent(config, task_info(env), np.random.default_rng(0))
    agent.exploring = False
    agent.observe_first(env.reset())
    agent.select_action(env.reset().observation)
    assert not agent._du.any()


def test_unbounded_action_spec_is_refused():
    with pytest.raises(ValueError, match="must be bounded"):
        TaskInfo([-np.inf], [np.inf], [False])


def test_divergence_stops_with_a_clear_message():
    config = cfg.set_field(cfg.preset("sac", "rbf"), "critic.learning_rate", 1e300)
    config.episodes = 5
    result = run_experiment(config, 0)
    assert result.error is not None and "seed 0 diverged in episode" in result.error
    assert len(result.returns) < 5


@pytest.mark.parametrize("at", ["current", "selected"])
def test_mlac_gradient_is_taken_at_the_chosen_policy_action(at, monkeypatch):
    config = cfg.set_field(cfg.preset("mlac", "llr"), "agent.gradient_at", at)
    env = make_environment(config, 0)
    agent = make_agent(config, task_info(env), np.random.default_rng(0))
    seen = []
    original = MLAC._chain_rule

    def spy(self, x, u_pol, jacobian, dv):
        current = np.clip(self.actor.value(x), -3.0, 3.0)
        seen.append((np.array_equal(u_pol, current), np.array_equal(u_pol, self._u_pol)))
        return original(self, x, u_pol, jacobian, dv)

    monkeypatch.setattr(MLAC, "_chain_rule", spy)
    EnvironmentLoop(env, agent).run_episode()
    at_current, at_selected = np.array(seen).T
    if at == "current":  # the actor's output after its last update
        assert at_current.all() and not at_selected.all()
    else:  # the action selected for x_k, from the actor before its previous update
        assert at_selected.all() and not at_current.all()


def _copying_episode(env, agent, learn: bool) -> float:
    """An episode whose loop hands the agent copies of every observation and action."""
    timestep = env.reset()
    agent.observe_first(copy.deepcopy(timestep))
    total = 0.0
    while not timestep.last():
        action = agent.select_action(copy.deepcopy(timestep.observation))
        timestep = env.step(action)
        agent.observe(action.copy(), copy.deepcopy(timestep))
        if learn:
            agent.update()
        total += timestep.reward
    return total


@pytest.mark.slow
@pytest.mark.parametrize(("algo", "approx"), [("sac", "rbf"), ("mlac", "llr"), ("rmac", "rbf")])
def test_a_loop_that_copies_observations_gets_the_same_returns(algo, approx):
    config = cfg.preset(algo, approx, "quick")
    returns = []
    for copying in (False, True):
        env = make_environment(config, 0)
        agent = make_agent(config, task_info(env), np.random.default_rng(0))
        loop = EnvironmentLoop(env, agent)
        if copying:
            returns.append([_copying_episode(env, agent, learn=True) for _ in range(4)])
        else:
            returns.append([loop.run_episode().episode_return for _ in range(4)])
    assert returns[0] == returns[1]


def test_a_loop_without_updates_acts_as_the_learning_loop_would():
    """Leaving ``update`` out moves the agent on all the same: its greedy actions are those of a
    learning episode of the same, non-learning agent (RMAC's inverse reads the last pair)."""
    config = cfg.set_field(cfg.preset("rmac", "llr"), "agent.inverse", "code")
    env = make_environment(config, 0)
    agent = make_agent(config, task_info(env), np.random.default_rng(0))
    loop = EnvironmentLoop(env, agent)
    for _ in range(3):
        loop.run_episode()
    recorded = []
    loop.step_hooks.append(lambda _agent, action, _ts: recorded.append(action.copy()))
    loop.run_episode(greedy=True, learn=False)
    without = recorded[:]
    recorded.clear()
    frozen = copy.deepcopy(agent)
    frozen.critic.learning_rate = frozen.process.learning_rate = 0.0
    for approximator in frozen.approximators.values():
        approximator.update = lambda *args, **kwargs: None
        approximator.update_towards = lambda *args, **kwargs: None
    EnvironmentLoop(env, frozen, step_hooks=loop.step_hooks).run_episode(greedy=True)
    np.testing.assert_array_equal(np.array(without), np.array(recorded))
