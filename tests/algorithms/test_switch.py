"""RMAC -> MLAC switching (Section VI's future work): the rule, the fast agent against its
reference step across the switch, the actor's start, and a saved agent's phase."""

from __future__ import annotations

import numpy as np
import pytest

from mlac import config as cfg
from mlac.agents import make_agent, make_approximators
from mlac.agents.switch.rule import rise_p_value, switch_due, switching_episode
from mlac.agents.switch.settings import SwitchConfig
from mlac.app.experiment import make_environment, task_info
from mlac.errors import ConfigError
from mlac.loop import EnvironmentLoop
from mlac.reference.episode import reference_step, run_episode

SMALL = {"critic.memory_size": 150, "actor.memory_size": 150, "reference.memory_size": 150}


def switching(options: dict, approx: str = "llr") -> cfg.ExperimentConfig:
    config = cfg.preset("switch", approx, "best")
    for name, value in {**SMALL, **options}.items():
        if approx != "llr" and name in SMALL:
            continue
        config = cfg.set_field(config, name, value)
    return config


# ------------------------------------------------------------------ the rule


def test_a_rise_is_significant_and_a_plateau_or_a_fall_is_not():
    rng = np.random.default_rng(0)
    episodes = np.arange(30)
    rising = -3000 + 40 * episodes + rng.normal(0, 100, 30)
    flat = -1300 + rng.normal(0, 100, 30)
    assert rise_p_value(rising.tolist()) < 1e-6
    assert rise_p_value(flat.tolist()) > 0.05
    assert rise_p_value((-rising).tolist()) > 0.999
    assert rise_p_value([1.0, 2.0, 3.0]) == 0.0 and rise_p_value([1.0, 1.0, 1.0]) == 1.0
    with pytest.raises(ValueError, match="at least 3"):
        rise_p_value([1.0, 2.0])


def test_switch_due_waits_for_the_horizon_and_switches_at_the_latest_episode():
    plateau = SwitchConfig(switch_horizon=5, switch_episode=40)
    flat = [-1300.0, -1290.0, -1310.0, -1300.0, -1305.0]
    assert not switch_due(plateau, 4, flat[:4])  # fewer returns than the horizon
    assert switch_due(plateau, 5, flat)
    assert not switch_due(plateau, 5, [-3000.0, -2500.0, -2000.0, -1500.0, -1000.0])
    assert switch_due(plateau, 40, [-3000.0, -2500.0, -2000.0, -1500.0, -1000.0])
    fixed = SwitchConfig(switch_rule="episode", switch_episode=7)
    assert not switch_due(fixed, 6, flat) and switch_due(fixed, 7, [])
    assert switching_episode(plateau, flat) == 5 and switching_episode(fixed, flat) == -1
    assert switching_episode(fixed, flat * 2) == 7


@pytest.mark.parametrize(
    ("field", "value"), [("switch_horizon", 2), ("switch_alpha", 1.0), ("switch_episode", -1)]
)
def test_bad_switch_settings_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        SwitchConfig(**{field: value})


def test_the_preset_is_quick_rmac_then_mlac_of_the_tuning():
    best, quick = cfg.preset("switch", "llr", "best"), cfg.preset("switch", "llr", "quick")
    rmac = cfg.preset("rmac", "llr", "quick")
    assert best.critic == rmac.critic and best.reference == rmac.reference
    assert best.process == rmac.process
    assert best.actor == cfg.preset("mlac", "llr", "best").actor
    assert quick.actor == cfg.preset("mlac", "llr", "quick").actor
    mixed = cfg.preset("switch", "rbf+llr", "best")
    assert mixed.critic.kind == "rbf" and mixed.process.kind == "llr"


# ------------------------------------------------------------------ fast against reference

CASES = [
    pytest.param({"agent.switch_rule": "episode", "agent.switch_episode": 2}, "llr", id="fixed"),
    pytest.param(
        {"agent.switch_horizon": 3, "agent.switch_alpha": 1e-9, "agent.switch_episode": 9},
        "llr",
        id="plateau",
    ),
    pytest.param(
        {"agent.switch_rule": "episode", "agent.switch_episode": 2, "agent.actor_start": "zero"},
        "llr",
        id="zero-start",
    ),
    pytest.param(
        {
            "agent.switch_rule": "episode",
            "agent.switch_episode": 2,
            "agent.reward_gradient": "learned",
            "reward.lam": 0.0,
        },
        "llr",
        id="learned-reward",
    ),
]


@pytest.mark.parametrize(("options", "approx"), CASES)
def test_the_fast_agent_switches_where_the_reference_step_does_with_the_same_returns(
    options, approx
):
    """Fresh approximators and the same exploration generator: the fast agent and the
    reference step (carried over the episodes) give the same returns, switch in the same
    episode and end with the same parameters."""
    config = switching(options, approx)
    seed = 5
    env_fast, env_reference = make_environment(config, seed), make_environment(config, seed)
    task = task_info(env_fast)
    agent = make_agent(config, task, np.random.default_rng(seed))
    functions = make_approximators(config, task, "reference")
    step = reference_step("switch", config.agent, task, functions)
    rng = np.random.default_rng(seed)
    loop = EnvironmentLoop(env_fast, agent)
    episodes = 5
    for episode in range(episodes):
        greedy = episode == episodes - 1
        fast = loop.run_episode(greedy=greedy).episode_return
        reference = run_episode(
            "switch", config.agent, task, functions, env_reference, rng, not greedy, episode, step
        )
        assert reference == pytest.approx(fast, rel=1e-9), episode
        assert agent.switched_at == step.switched_at
    assert 0 < agent.switched_at < episodes - 1  # both phases ran
    learning = agent.returns  # a study keeps only the returns: the rule tells the switch
    assert switching_episode(config.agent, learning) == agent.switched_at
    # A learned reward model's gradient amplifies last-bit differences in the closed loop
    # (measured: 1e-6 relative in the critic's stored states after five episodes).
    tolerance = 1e-5 if "agent.reward_gradient" in options else 1e-9
    for role, approximator in agent.approximators.items():
        expected = functions[role].state_dict()
        for key, value in approximator.state_dict().items():
            np.testing.assert_allclose(
                value, expected[key], rtol=tolerance, atol=tolerance, err_msg=f"{role}/{key}"
            )


# ------------------------------------------------------------------ the actor's start


def rmac_phase(actor_start: str):
    config = switching({"agent.actor_start": actor_start, "agent.switch_episode": 100})
    env = make_environment(config, 0)
    agent = make_agent(config, task_info(env), np.random.default_rng(0))
    before = agent.actor.state_dict()
    loop = EnvironmentLoop(env, agent)
    for _ in range(3):
        loop.run_episode()
    states, actions = [], []
    timestep = env.reset()
    agent.exploring = False
    agent.observe_first(timestep)
    while not timestep.last():
        states.append(agent.rmac._x_tm1.copy())
        action = agent.select_action(timestep.observation)
        actions.append(agent.rmac._u_pol.copy())
        timestep = env.step(action)
        agent.observe(action, timestep)
        agent.update()
    gap = np.mean(
        [abs(agent.actor.value(x)[0] - u[0]) for x, u in zip(states, actions, strict=True)]
    )
    return agent, before, gap


def test_regression_teaches_the_actor_rmacs_actions_and_zero_leaves_it_untouched():
    regressed, _, gap = rmac_phase("regression")
    untouched, before, gap_zero = rmac_phase("zero")
    assert not regressed.switched and not untouched.switched
    for key, value in untouched.actor.state_dict().items():
        np.testing.assert_array_equal(value, before[key])
    assert gap < 0.5 * gap_zero  # the actor acts much as RMAC does, where it visited


def test_greedy_and_evaluation_episodes_never_switch():
    """A switch is due at episode 2, which is greedy: the agent stays RMAC in it (it acts with
    the policy learning ended with) and switches at the next learning episode."""
    config = switching({"agent.switch_rule": "episode", "agent.switch_episode": 2})
    env = make_environment(config, 2)
    agent = make_agent(config, task_info(env), np.random.default_rng(2))
    loop = EnvironmentLoop(env, agent)
    loop.run_episode()
    loop.run_episode()
    loop.run_episode(greedy=True)
    assert not agent.switched
    loop.run_episode(greedy=True, learn=False)  # an evaluation episode
    assert not agent.switched
    loop.run_episode()
    assert agent.switched and agent.switched_at == 4


def test_a_saved_switching_agent_keeps_its_phase_and_returns():
    config = switching({"agent.switch_rule": "episode", "agent.switch_episode": 2})
    env = make_environment(config, 1)
    task = task_info(env)
    agent = make_agent(config, task, np.random.default_rng(1))
    loop = EnvironmentLoop(env, agent)
    for _ in range(3):
        loop.run_episode()
    copy = make_agent(config, task, np.random.default_rng(1))
    copy.load_state_dict(agent.state_dict())
    assert copy.switched and copy.switched_at == 2 and copy.returns == agent.returns
    assert len(agent.returns) == 3
