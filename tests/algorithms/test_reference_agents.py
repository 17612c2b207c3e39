"""The fast agents against their reference steps (``AlgorithmSpec.reference``): the same
actions, TD errors and parameters to 1e-9, for every algorithm, approximator and option."""

from __future__ import annotations

import numpy as np
import pytest

from mlac import config as cfg
from mlac import registry
from mlac.agents import make_agent, make_approximators
from mlac.agents.base import Exploration
from mlac.app.experiment import make_environment, task_info
from mlac.loop import EnvironmentLoop
from mlac.noise import ColoredNoise
from mlac.reference.common import Transition, exploration, select_action
from mlac.reference.episode import reference_step, run_episode
from mlac.rules import explores, greedy_learning, learned_reward, saturate
from mlac.spec import flatten_observation

TOLERANCE = {"rtol": 1e-9, "atol": 1e-9}
#: Small LLR memories, so that samples are replaced within the few episodes of a test.
SMALL_MEMORIES = {"critic": 150, "actor": 150, "reference": 150}

OPTIONS = {
    "sac": [
        {},
        {"agent.update_order": "code"},
        {"agent.exploration.interval": 1},
        {"agent.greedy_learning": "models"},
        {"agent.exploration.kind": "colored", "agent.exploration.interval": 1},
        {"agent.reward_shift": -30.0},
    ],
    "mlac": [
        {},
        {"agent.update_order": "code"},
        {"agent.gradient": "eq3"},
        {"agent.gradient_at": "selected"},
        {"agent.zero_gradient_near_bounds": "flip"},
        {"agent.saturation_threshold": 0.6, "agent.zero_gradient_near_bounds": True},
        {"agent.exploration.interval": 1},
        {"agent.exploration.kind": "colored", "agent.exploration.beta": 2.0},
        {"agent.reward_scale": 0.3, "agent.reward_shift": 20.0},
        {"agent.greedy_learning": "all"},
        {"agent.reward_gradient": "learned", "reward.lam": 0.0},  # a learned reward model
        {"agent.reward_gradient": "learned", "reward.lam": 0.0, "agent.greedy_learning": "all"},
    ],
    "rmac": [
        {},
        {"agent.inverse": "code"},
        {"agent.reference_error": "stale"},
        {"agent.exploration.interval": 1},
        {"agent.exploration.kind": "colored", "agent.exploration.length": 40},
        {"agent.exploration_steps": "aligned", "agent.greedy_learning": "models"},
    ],
}
#: The approximators' options, set in every role of the algorithm ("*.name").
APPROXIMATOR_OPTIONS = {
    "rbf": [{"*.wrap_angles": False}, {"critic.lam": 0.0, "*.isect": 0.6}],
    "llr": [
        {"*.nearest_fallback": False, "*.score": "residual"},
        {"*.nearest_fallback": True, "*.score": "distance", "*.rcond": 0.05},
        {"critic.cache_size": 0, "critic.lam": 0.9},
    ],
}
#: The quick loop (``-m "not slow"``) keeps each algorithm's default case with LLR.
CASES = [
    pytest.param(
        algo,
        approx,
        options,
        seed,
        id=f"{algo}-{approx}-{i}-seed{seed}",
        marks=() if (approx, options, seed) == ("llr", {}, 0) else pytest.mark.slow,
    )
    for algo, variants in OPTIONS.items()
    for approx in cfg.APPROXIMATORS
    for i, options in enumerate(variants + APPROXIMATOR_OPTIONS[approx])
    for seed in ((0, 1, 2) if not options else (3,))
] + [  # the mixed approximators (Section VI's future work): each mix, the default options
    pytest.param(algo, mix, {}, 3, id=f"{algo}-{mix}-seed3", marks=pytest.mark.slow)
    for algo in ("mlac", "rmac")
    for mix in registry.mix_names()
]


def configuration(algo: str, approx: str, options: dict) -> cfg.ExperimentConfig:
    config = cfg.preset(algo, approx, "quick")
    for name, value in options.items():
        if value == "flip":
            value = not config.agent.zero_gradient_near_bounds
        roles = config.roles if name.startswith("*.") else [None]
        for role in roles:
            config = cfg.set_field(config, name.replace("*", role) if role else name, value)
    for role, size in SMALL_MEMORIES.items():
        if role in config.roles and getattr(config, role).kind == "llr":
            config = cfg.set_field(config, f"{role}.memory_size", size)
    return config


def assert_same_parameters(fast: dict, reference: dict) -> None:
    for role, approximator in fast.items():
        expected = reference[role].state_dict()
        for key, value in approximator.state_dict().items():
            np.testing.assert_allclose(value, expected[key], **TOLERANCE, err_msg=f"{role}/{key}")


def lockstep_episode(agent, reference: dict, env, config, exploring: bool) -> int:
    """One episode of the fast agent with, beside every fast step, the reference step from the
    same state: the reference approximators take the fast ones' parameters before each step
    (so that rounding-level differences cannot compound over the episode)."""
    task, settings, algo = agent.task, config.agent, config.algo
    low, high = task.action_low, task.action_high
    code_rule = registry.algorithm(algo).greedy_learning
    learning = "all" if exploring else greedy_learning(code_rule, settings.greedy_learning)
    step_of = reference_step(algo, settings, task, reference)
    agent.exploring = exploring
    timestep = env.reset()
    agent.observe_first(timestep)
    for approximator in reference.values():
        approximator.reset_traces()  # z_0 = 0 (Algorithm 1, line 1)
    x_tm1 = flatten_observation(timestep.observation)
    u_start = saturate(np.zeros(task.action_dim), low, high)  # u_{-1}
    policy = step_of.next_policy(x_tm1, x_tm1, u_start)
    k = 0
    while not timestep.last():
        action = agent.select_action(timestep.observation)
        du = agent._du.copy()  # the fast agent's exploration draw (its schedule: tested below)
        u_pol, u = select_action(policy, du, low, high)
        np.testing.assert_allclose(action, u, **TOLERANCE, err_msg=f"action at step {k}")
        np.testing.assert_allclose(agent._u_pol, u_pol, **TOLERANCE, err_msg=f"u_pol at {k}")
        u_pol, u = agent._u_pol.copy(), action.copy()  # the step starts from the fast agent's
        for role, approximator in agent.approximators.items():
            reference[role].load_state_dict(approximator.state_dict())
        timestep = env.step(action)
        agent.observe(action, timestep)
        agent.update()
        x_t = flatten_observation(timestep.observation)
        r_t = learned_reward(timestep.reward, settings.reward_scale, settings.reward_shift)
        discount_t = timestep.discount
        if learning == "none":  # nothing learns: the parameters stay, the next action as is
            assert_same_parameters(agent.approximators, reference)
            policy = step_of.next_policy(x_t, x_tm1, u)
            if algo == "rmac":
                np.testing.assert_allclose(agent._reference_tm1, step_of.reference_tm1, **TOLERANCE)
            x_tm1 = x_t
            k += 1
            continue
        transition = Transition(x_tm1, u_pol, u, du, r_t, discount_t, x_t, k == 0)
        step = step_of.learn(transition, learning == "all")
        if algo == "mlac" and learning == "all":
            np.testing.assert_allclose(agent.actor_error, step.actor_error, **TOLERANCE)
        if algo == "rmac":
            np.testing.assert_allclose(agent._reference_tm1, step.reference_t, **TOLERANCE)
            step_of.reference_tm1 = agent._reference_tm1.copy()  # R(x_k+1), the fast agent's
        np.testing.assert_allclose(agent.td_error, step.td_error, **TOLERANCE)
        assert_same_parameters(agent.approximators, reference)
        policy, x_tm1 = step.policy_t, x_t
        k += 1
    return k


@pytest.mark.parametrize(("algo", "approx", "options", "seed"), CASES)
def test_fast_agent_matches_the_reference_step(algo, approx, options, seed):
    config = configuration(algo, approx, options)
    env = make_environment(config, seed)
    task = task_info(env)
    agent = make_agent(config, task, np.random.default_rng(seed))
    for _ in range(2):  # learn a while with the fast agent alone, then start from its state
        _run_fast_episode(agent, env)
    reference = make_approximators(config, task, "reference")
    for role, approximator in agent.approximators.items():
        reference[role].load_state_dict(approximator.state_dict())
    # two exploring episodes for the default cases (the traces across episodes), one for the
    # variants of an option (seed 3), then the greedy episode
    exploring = 2 if seed < 3 else 1
    steps = sum(lockstep_episode(agent, reference, env, config, True) for _ in range(exploring))
    steps += lockstep_episode(agent, reference, env, config, exploring=False)
    assert steps == 100 * (exploring + 1)


def _run_fast_episode(agent, env) -> None:
    timestep = env.reset()
    agent.observe_first(timestep)
    while not timestep.last():
        action = agent.select_action(timestep.observation)
        timestep = env.step(action)
        agent.observe(action, timestep)
        agent.update()


@pytest.mark.parametrize("interval", [1, 3])
def test_the_reference_exploration_draws_what_the_agents_draw(interval):
    fast = Exploration(0.7, interval, 2, np.random.default_rng(5))
    rng = np.random.default_rng(5)
    for k in range(5000):
        explored = explores(k % 100, k // 100, interval)
        expected = exploration(explored, 0.7, rng, 2)
        np.testing.assert_array_equal(fast.draw() if explored else fast.zero, expected)


@pytest.mark.parametrize("length", [100, 30])
def test_the_reference_colored_exploration_draws_what_the_agents_draw(length):
    """Episodes of 100 steps at interval 3 (34 draws each), a fresh sequence per episode:
    the reference episode's noise (a new ``ColoredNoise`` per episode) is the fast agent's."""
    fast = Exploration(0.7, 3, 2, np.random.default_rng(5), "colored", 1.0, length)
    rng = np.random.default_rng(5)
    for episode in range(20):
        fast.restart()
        colored = ColoredNoise(1.0, 2, length, rng)
        for k in range(100):
            explored = explores(k, episode, 3)
            expected = exploration(explored, 0.7, rng, 2, colored)
            np.testing.assert_array_equal(fast.draw() if explored else fast.zero, expected)


def test_colored_noise_is_correlated_with_unit_variance_and_white_at_beta_0():
    """Pink and red noise: unit variance, and neighbouring draws correlated (lag-1
    autocorrelation near 1 for red, well above 0 for pink, about 0 for white)."""

    def lag_one(beta: float) -> tuple[float, float]:
        noise = ColoredNoise(beta, 1, 1000, np.random.default_rng(0))
        x = np.array([noise.draw()[0] for _ in range(20_000)])
        return float(x.std()), float(np.corrcoef(x[:-1], x[1:])[0, 1])

    (std0, r0), (std1, r1), (_, r2) = lag_one(0.0), lag_one(1.0), lag_one(2.0)
    assert abs(r0) < 0.03 and r1 > 0.3 and r2 > 0.9
    assert 0.9 < std0 < 1.1 and 0.8 < std1 < 1.2


def explored_steps(algo: str, options: dict, episodes: int = 3, greedy_last: bool = True):
    """The steps of each episode at which the fast agent's action carries exploration."""
    config = configuration(algo, "llr", options)
    env = make_environment(config, 0)
    agent = make_agent(config, task_info(env), np.random.default_rng(0))
    steps = []
    for episode in range(episodes):
        agent.exploring = not (greedy_last and episode == episodes - 1)
        timestep = env.reset()
        agent.observe_first(timestep)
        k, explored = 0, []
        while not timestep.last():
            action = agent.select_action(timestep.observation)
            if agent._explored:
                explored.append(k)
            timestep = env.step(action)
            agent.observe(action, timestep)
            agent.update()
            k += 1
        steps.append(explored)
    return steps


@pytest.mark.parametrize("algo", ["sac", "mlac"])
def test_sac_and_mlac_explore_steps_0_3_to_99_in_every_learning_episode(algo):
    steps = explored_steps(algo, {})
    assert steps[0] == steps[1] == list(range(0, 100, 3))
    assert steps[2] == []  # the greedy final episode


def test_rmac_explores_steps_1_4_to_97_and_u0_only_in_its_first_episode():
    """The authors' RMAC schedule (docs/libacrl.md section 7), the default."""
    steps = explored_steps("rmac", {})
    assert steps[0] == [0, *range(1, 98, 3)]
    assert steps[1] == list(range(1, 98, 3))
    assert steps[2] == []
    assert explored_steps("rmac", {"agent.exploration.interval": 1})[1] == list(range(1, 100))
    aligned = explored_steps("rmac", {"agent.exploration_steps": "aligned"})
    assert aligned[0] == aligned[1] == list(range(0, 100, 3))


def parameters_after_a_greedy_episode(algo: str, approx: str, options: dict) -> dict:
    """The roles whose learned parameters change in a greedy episode after two learning
    episodes."""
    config = configuration(algo, approx, options)
    env = make_environment(config, 1)
    agent = make_agent(config, task_info(env), np.random.default_rng(1))
    loop = EnvironmentLoop(env, agent)
    loop.run_episode()
    loop.run_episode()
    before = {k: v.copy() for k, v in agent.state_dict().items()}
    loop.run_episode(greedy=True)
    after = agent.state_dict()
    learned = [k for k in before if not k.endswith("/traces")]  # RBF traces move with any call
    return {k.split("/")[0] for k in learned if not np.array_equal(before[k], after[k])}


@pytest.mark.parametrize(
    ("algo", "approx", "learns"),
    [
        ("sac", "llr", {"critic", "actor"}),  # the LLR actor stores (x_k, u_k), error 0
        ("sac", "rbf", {"critic"}),  # an RBF actor's step with error 0 changes nothing
        ("mlac", "llr", {"critic", "process"}),
        ("mlac", "rbf", {"critic", "process"}),
        ("rmac", "llr", set()),
        ("rmac", "rbf", set()),
        ("switch", "llr", set()),  # before the switch, RMAC's rule
    ],
)
def test_the_greedy_episode_learns_what_the_authors_code_learns(algo, approx, learns):
    assert parameters_after_a_greedy_episode(algo, approx, {}) == learns


@pytest.mark.slow
@pytest.mark.parametrize("algo", cfg.ALGORITHMS)
def test_the_greedy_learning_options(algo):
    models = {"sac": {"critic"}, "mlac": {"critic", "process"}, "rmac": {"critic", "process"}}
    models["switch"] = models["rmac"]  # before its switch: RMAC's models (and no reward model)
    assert (
        parameters_after_a_greedy_episode(algo, "llr", {"agent.greedy_learning": "none"}) == set()
    )
    changed = parameters_after_a_greedy_episode(algo, "llr", {"agent.greedy_learning": "models"})
    assert changed == models[algo]
    everything = parameters_after_a_greedy_episode(algo, "llr", {"agent.greedy_learning": "all"})
    assert everything == set(cfg.ROLES[algo])


@pytest.mark.slow
@pytest.mark.parametrize("approx", cfg.APPROXIMATORS)
@pytest.mark.parametrize("algo", cfg.ALGORITHMS)
def test_reference_episodes_from_scratch_give_the_fast_agents_returns(algo, approx):
    """Fresh approximators, the same exploration generator: the reference episodes of
    ``mlac.reference.episode`` and the fast agent's episodes give the same returns."""
    from_scratch(algo, approx, {})


@pytest.mark.slow
@pytest.mark.parametrize("algo", cfg.ALGORITHMS)
def test_colored_exploration_from_scratch_gives_the_fast_agents_returns(algo):
    """As above with pink noise on every step: the reference episode draws its own sequences
    from the generator (``mlac.noise.ColoredNoise``) and lands on the same returns."""
    pink = {"agent.exploration.kind": "colored", "agent.exploration.interval": 1}
    from_scratch(algo, "llr", pink)


def from_scratch(algo: str, approx: str, options: dict) -> None:
    config = configuration(algo, approx, options)
    seed = 11
    env_fast, env_reference = make_environment(config, seed), make_environment(config, seed)
    task = task_info(env_fast)
    agent = make_agent(config, task, np.random.default_rng(seed))
    functions = make_approximators(config, task, "reference")
    rng = np.random.default_rng(seed)
    loop = EnvironmentLoop(env_fast, agent)
    for episode in range(3):
        greedy = episode == 2
        fast = loop.run_episode(greedy=greedy).episode_return
        reference = run_episode(
            algo, config.agent, task, functions, env_reference, rng, not greedy, episode
        )
        if algo in ("rmac", "switch") and approx == "rbf":  # switch: RMAC first
            # RMAC-RBF's closed loop amplifies last-bit differences of the RBF Jacobian through
            # the Taylor inverse (measured: 3e-7 after one episode, 3 % after two); its step is
            # held at 1e-9 from the same state by the test above.
            assert reference == pytest.approx(fast, rel=1e-5)
            break
        assert reference == pytest.approx(fast, rel=1e-9), episode
