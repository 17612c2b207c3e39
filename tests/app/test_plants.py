"""Any plant: the suite's tasks and MJCF files by name, defaults for any task, bad input."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from dm_control import suite

import envs
from mlac import config as cfg
from mlac import defaults
from mlac.agents import make_agent
from mlac.app.cli import main
from mlac.app.experiment import run_experiment
from mlac.app.tasks import make_environment, preset_for, resolve_config, task_info
from mlac.errors import ConfigError
from mlac.spec import TaskInfo

DOUBLE_PENDULUM = """
<mujoco model="double">
  <option timestep="0.005"/>
  <worldbody>
    <body name="upper">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.05"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.03" mass="0.5"/>
      <body name="lower" pos="0 0 -0.5">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.05"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.03" mass="0.5"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder" ctrlrange="-2 2"/>
    <motor name="elbow" joint="elbow" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""


def short(config: cfg.ExperimentConfig, seconds: float = 0.5) -> cfg.ExperimentConfig:
    """``config`` with short episodes (suite tasks take ``time_limit`` too)."""
    config = copy.deepcopy(config)
    config.task_kwargs = {**config.task_kwargs, "time_limit": seconds}
    return config


@pytest.mark.slow
@pytest.mark.parametrize(("domain", "task"), suite.ALL_TASKS)
def test_every_suite_task_loads_by_name_and_the_agents_specs_match(domain, task):
    env = envs.make(f"dm_control:{domain}/{task}")
    if np.any(np.abs(env.action_spec().maximum) >= 1e10):  # lqr: unlimited actuators
        with pytest.raises(ValueError, match="the action spec must be bounded"):
            task_info(env)
        return
    info = task_info(env)
    sizes = [int(np.prod(spec.shape)) for spec in env.observation_spec().values()]
    assert info.state_dim == sum(sizes)
    spec = env.action_spec()
    np.testing.assert_array_equal(info.action_low, np.broadcast_to(spec.minimum, spec.shape))
    np.testing.assert_array_equal(info.action_high, np.broadcast_to(spec.maximum, spec.shape))
    assert not info.angle_mask.any()  # cos/sin pairs and the rest are plain inputs
    config = defaults.carry_over(cfg.preset("sac", "llr"), info, env.control_timestep(), 1000)
    config.env = f"dm_control:{domain}/{task}"
    ones = np.ones(info.state_dim)
    agent = make_agent(defaults.resolve(config, info, -ones, ones), info, np.random.default_rng(0))
    timestep = env.reset()
    agent.observe_first(timestep)
    action = agent.select_action(timestep.observation)
    assert action.shape == (info.action_dim,)
    assert np.all(action >= info.action_low) and np.all(action <= info.action_high)
    env.step(action)


def test_names_reach_three_sources_and_the_suite_pendulum_stays_reachable(tmp_path):
    ours = envs.make("pendulum/swingup")
    theirs = envs.make("dm_control:pendulum/swingup")
    assert list(ours.observation_spec()) == ["angle", "velocity"]
    assert list(theirs.observation_spec()) == ["orientation", "velocity"]
    (tmp_path / "double.xml").write_text(DOUBLE_PENDULUM)
    plant = envs.make(f"mjcf:{tmp_path / 'double.xml'}")
    assert plant.action_spec().shape == (2,)
    assert "cartpole/swingup" in envs.names() and "dm_control:cartpole/swingup" in envs.names()


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("dm_control:cartpol/swingup", "unknown dm_control suite domain 'cartpol'; available"),
        ("dm_control:cartpole/spin", "available tasks: balance, balance_sparse, swingup"),
        ("cartpole", "write DOMAIN/TASK"),
        ("mjcf:", "names no model file"),
    ],
)
def test_bad_names_get_one_clear_error(name, message):
    with pytest.raises(ValueError, match=message):
        envs.make(name)


def test_unknown_environment_keywords_get_one_clear_error():
    with pytest.raises(ValueError, match=r"unknown environment keyword.*xml.*allowed: control_t"):
        envs.make("pendulum/swingup", environment_kwargs={"xml": "a.xml"})
    with pytest.raises(ValueError, match=r"unknown environment keyword.*xml.*flat_observation"):
        envs.make("dm_control:cartpole/balance", environment_kwargs={"xml": "a.xml"})
    with pytest.raises(ValueError, match=r"unknown task keyword.*horizon.*allowed: time_limit"):
        envs.make("dm_control:cartpole/balance", task_kwargs={"horizon": 3})


# ------------------------------------------------------------------ defaults for any task


def test_carry_over_keeps_the_horizon_the_exploration_power_and_the_episodes_remembered():
    """The rules before the benchmark (``defaults.ISSUE_20``)."""
    preset = cfg.preset("mlac", "llr")
    task = TaskInfo(np.array([-1.0]), np.array([1.0]), np.zeros(5, np.bool_))
    carried = defaults.carry_over(preset, task, 0.01, 1000, 2, defaults.ISSUE_20)
    assert carried.agent.reward_scale == 2
    assert carried.agent.gamma == pytest.approx(0.97 ** (1 / 3))
    time_constant = -0.03 / math.log(0.97)
    assert -0.01 / math.log(carried.agent.gamma) == pytest.approx(time_constant)
    # sigma: the same share of the range (1/3), the same power per second (sqrt(3) more)
    assert carried.agent.exploration.sigma == pytest.approx(1 / 3 * math.sqrt(3))
    assert carried.agent.exploration.interval == 3
    assert carried.critic.memory_size == 20_000 and carried.process.memory_size == 1000
    assert carried.process.neighbours == 2 * (5 + 1 + 1)  # 6 inputs
    assert carried.critic.distance_weights == () and carried.agent.reward_gradient == "auto"


def test_a_sparse_reward_gets_a_horizon_of_a_third_of_the_episode_and_red_noise():
    preset = cfg.preset("mlac", "llr")
    task = TaskInfo(np.array([-1.0, -2.0]), np.array([1.0, 2.0]), np.zeros(5, np.bool_))
    long = defaults.carry_over(preset, task, 0.03, 1000, sparsity=0.9)  # 30 s episodes
    # gamma's time constant: the pendulum's share of its episode (0.985 s of 3 s) of 30 s
    tau = -0.03 / math.log(long.agent.gamma)
    assert tau == pytest.approx(defaults.HORIZON_SHARE * 30.0)
    assert defaults.HORIZON_SHARE == pytest.approx(-0.03 / math.log(0.97) / 3.0)
    short = defaults.carry_over(preset, task, 0.03, 50, sparsity=0.9)  # 1.5 s
    assert short.agent.gamma == pytest.approx(0.97)  # never shorter than the pendulum's
    explore = long.agent.exploration
    assert (explore.kind, explore.beta, explore.interval) == ("colored", 2.0, 1)
    assert explore.sigma == pytest.approx(1.5)  # the mean half-range of the inputs
    # a dense reward (or the rules before the benchmark) keeps the paper's rules
    for dense in (
        defaults.carry_over(preset, task, 0.03, 1000, sparsity=0.2),
        defaults.carry_over(preset, task, 0.03, 1000, 1.0, defaults.ISSUE_20, sparsity=0.9),
    ):
        assert dense.agent.gamma == pytest.approx(0.97)
        assert dense.agent.exploration.kind == "white" and dense.agent.exploration.interval == 3


@pytest.mark.slow
def test_reward_sparsity_tells_the_sparse_suite_tasks_from_the_dense_ones():
    from mlac.app.tasks import make_environment, reward_sparsity

    def sparsity(env: str) -> float:
        config = cfg.set_field(cfg.preset("sac", "llr"), "env", env)
        environment = make_environment(config, 0)
        return reward_sparsity(environment, task_info(environment))

    assert sparsity("dm_control:pendulum/swingup") > 0.9
    assert sparsity("dm_control:cartpole/swingup") < 0.1
    assert sparsity("cartpole/swingup") < 0.1  # a quadratic cost


def test_the_reward_scale_brings_a_task_to_the_pendulums_scale():
    assert preset_for("sac", "llr", env="cartpole/swingup").agent.reward_scale == 1.0  # 5 pi^2
    suite = preset_for("sac", "llr", env="dm_control:cartpole/balance")  # rewards in [0, 3]
    assert suite.action_repeat == 3
    assert suite.agent.reward_scale == pytest.approx(5 * math.pi**2 / 3, rel=1e-3)


def test_a_reward_scale_multiplies_what_the_agent_learns_from_not_the_returns():
    config = cfg.set_field(cfg.preset("sac", "llr"), "episodes", 3)
    config = cfg.set_field(config, "actor.learning_rate", 0.0)  # the same actions
    plain = run_experiment(config, 0)
    scaled = run_experiment(cfg.set_field(config, "agent.reward_scale", 2.0), 0)
    np.testing.assert_array_equal(scaled.returns, plain.returns)
    values = plain.agent.critic.state_dict()["outputs"]
    np.testing.assert_array_equal(scaled.agent.critic.state_dict()["outputs"], 2 * values)


def test_the_paper_tasks_keep_table_i_exactly():
    for algo in cfg.ALGORITHMS:
        for approx in cfg.APPROXIMATORS:
            preset = cfg.preset(algo, approx)
            assert preset_for(algo, approx, env="pendulum/balance").critic == preset.critic
            resolved = resolve_config(preset)
            assert resolved.critic == preset.critic and resolved.agent.gamma == 0.97


def test_resolve_derives_ranges_weights_and_centres_and_records_them(tmp_path):
    config = resolve_config(preset_for("sac", "rbf", env="cartpole/swingup"))
    assert config.ranges.low == (-3.0, -math.pi, -5.0, -10.0)
    assert config.critic.centres == (10, 10, 10, 10)
    assert config.critic.lower == config.ranges.low and config.critic.upper == config.ranges.high
    llr = resolve_config(preset_for("mlac", "llr", env="cartpole/swingup"))
    spans = np.array(llr.ranges.high) - np.array(llr.ranges.low)
    # The cart's position and velocity are translational: a tenth of 1 / span in the critic
    # and the actor (defaults.Rules.translation_weight); the process model keeps 1 / span.
    share = np.array([0.1, 1.0, 0.1, 1.0])
    np.testing.assert_allclose(llr.critic.distance_weights, share / spans)
    np.testing.assert_allclose(llr.actor.distance_weights, share / spans)
    np.testing.assert_allclose(llr.process.distance_weights, 1 / np.append(spans, 2.0))
    assert resolve_config(llr) == llr  # idempotent
    out = tmp_path / "run"
    argv = ["train", "--algo", "sac", "--approx", "llr", "--env", "cartpole/swingup"]
    code = main([*argv, "--episodes", "1", "--seed", "0", "--out", str(out), "--quiet"])
    assert code == 0
    recorded = json.loads((out / "config.json").read_text())["config"]
    assert recorded["ranges"]["low"] == [-3.0, -math.pi, -5.0, -10.0]
    assert recorded["critic"]["distance_weights"] == list(llr.critic.distance_weights)


@pytest.mark.slow
def test_a_warm_up_estimates_the_ranges_the_task_does_not_state():
    config = resolve_config(short(preset_for("sac", "llr", env="dm_control:cartpole/balance"), 2))
    low, high = np.array(config.ranges.low), np.array(config.ranges.high)
    assert np.all(high > low) and np.isfinite(low).all()
    assert low[1] < -1 and high[1] > 1  # cos: [-1, 1] widened by half its span
    again = resolve_config(short(preset_for("sac", "llr", env="dm_control:cartpole/balance"), 2))
    assert again.ranges == config.ranges  # seeded


def test_an_rbf_grid_beyond_the_feature_budget_is_refused_with_a_suggestion():
    with pytest.raises(
        ConfigError,
        match=r"process: an RBF grid of 10 x 10 x 10 x 10 x 10 = "
        r"100,000 features exceeds its feature budget of 20,000.*llr.*centres",
    ):
        resolve_config(preset_for("mlac", "rbf", env="cartpole/swingup"))
    config = cfg.set_field(
        preset_for("mlac", "rbf", env="cartpole/swingup"), "process.centres", [5, 5, 5, 5, 5]
    )
    assert resolve_config(config).process.centres == (5, 5, 5, 5, 5)


def test_mlac_learns_a_reward_model_where_the_task_gives_no_dr_du():
    config = resolve_config(short(preset_for("mlac", "llr", env="dm_control:cartpole/balance")))
    assert config.agent.reward_gradient == "learned" and config.reward is not None
    assert config.reward.memory_size == config.process.memory_size
    explicit = cfg.set_field(config, "agent.reward_gradient", "task")
    explicit.reward = None
    with pytest.raises(ConfigError, match=r"gives no reward derivative dr/du.*'learned'"):
        resolve_config(explicit)
    ours = resolve_config(cfg.preset("mlac", "llr"))
    assert ours.agent.reward_gradient == "task" and ours.reward is None


def test_the_learned_reward_gradient_is_the_reward_models_input_jacobian():
    """On the pendulum, with a learned reward model: g = dr/du of the model + gamma dV/dx' df/du,
    all at (x_k, u_pol) with the approximators as they were before the step."""
    config = cfg.set_field(cfg.preset("mlac", "llr"), "agent.reward_gradient", "learned")
    config = resolve_config(config)
    env = make_environment(config, 0)
    agent = make_agent(config, task_info(env), np.random.default_rng(0))
    timestep = env.reset()
    agent.observe_first(timestep)
    for k in range(60):
        action = agent.select_action(timestep.observation)
        timestep = env.step(action)
        agent.observe(action, timestep)
        before = copy.deepcopy(agent)
        agent.update()
        if k < 30:
            continue
        x = before._x_tm1
        u_pol = before._saturate(before.actor.value(x))
        z = np.concatenate((x, u_pol))
        prediction, df = before.process.value_and_jacobian(z)
        _, dv = before.critic.value_and_jacobian(prediction)
        _, dr = before.reward_model.value_and_jacobian(z)
        expected = dr[0, 2:] + 0.97 * dv[0] @ df[:, 2:]
        np.testing.assert_allclose(agent.actor_error, expected, rtol=1e-9, atol=1e-12)
    assert agent.reward_model.state_dict()["outputs"].std() > 0  # it remembered rewards


# ------------------------------------------------------------------ learning anywhere

COMBINATIONS = [(a, b) for a in cfg.ALGORITHMS for b in cfg.APPROXIMATORS]


@pytest.mark.slow
@pytest.mark.parametrize("env", ["dm_control:cartpole/balance", "dm_control:acrobot/swingup"])
@pytest.mark.parametrize(("algo", "approx"), COMBINATIONS)
def test_each_agent_learns_a_few_finite_episodes_on_suite_tasks(env, algo, approx):
    config = cfg.set_field(short(preset_for(algo, approx, env=env), 0.3), "episodes", 3)
    if approx == "rbf":  # 5 or 6 inputs: 10 centres each is beyond the feature budget
        with pytest.raises(ConfigError, match="feature budget"):
            resolve_config(config)
        return
    result = run_experiment(config, 0)
    assert result.error is None and result.returns.shape == (3,)
    assert np.isfinite(result.returns).all()


@pytest.mark.slow
@pytest.mark.parametrize(("algo", "approx"), COMBINATIONS)
def test_each_agent_learns_a_few_finite_episodes_on_the_cart_pole(algo, approx):
    config = cfg.set_field(preset_for(algo, approx, env="cartpole/swingup"), "episodes", 3)
    if approx == "rbf" and algo != "sac":  # the process model's 5 inputs: beyond the budget
        for role in config.roles:
            if role != "process":
                config = cfg.set_field(config, f"{role}.centres", [4, 4, 4, 4])
        config = cfg.set_field(config, "process.centres", [4, 4, 4, 4, 3])
    result = run_experiment(config, 0)
    assert result.error is None and np.isfinite(result.returns).all()


def test_several_inputs_mlac_gradient_and_rmac_corners(tmp_path):
    (tmp_path / "double.xml").write_text(DOUBLE_PENDULUM)
    env = f"mjcf:{tmp_path / 'double.xml'}"
    mlac_config = cfg.set_field(preset_for("mlac", "llr", env=env), "episodes", 2)
    result = run_experiment(short(mlac_config, 1.0), 0)
    assert result.agent.actor_error.shape == (2,) and np.isfinite(result.returns).all()
    rmac = run_experiment(
        short(cfg.set_field(preset_for("rmac", "llr", env=env), "episodes", 2)), 0
    )
    corners = {tuple(c) for c in rmac.agent.corners.tolist()}
    assert corners == {(-2.0, -1.0), (-2.0, 1.0), (2.0, -1.0), (2.0, 1.0)}
    assert np.isfinite(rmac.returns).all()


# ------------------------------------------------------------------ the command line

BAD_MODELS = {
    "unparsable.xml": ("<mujoco><worldbody>", "unparsable.xml"),
    "no-actuator.xml": (
        '<mujoco><worldbody><body><joint type="hinge"/><geom size=".1" mass="1"/></body>'
        "</worldbody></mujoco>",
        "the model has no actuators",
    ),
    "no-ctrlrange.xml": (
        '<mujoco><worldbody><body><joint name="j" type="hinge"/><geom size=".1" mass="1"/>'
        '</body></worldbody><actuator><motor name="m" joint="j"/></actuator></mujoco>',
        "actuator 'm' has no control range",
    ),
    "ball.xml": (
        '<mujoco><worldbody><body><joint name="j" type="ball"/><geom size=".1" mass="1"/>'
        '</body></worldbody><actuator><motor joint="j" gear="1 0 0" ctrlrange="-1 1"/>'
        "</actuator></mujoco>",
        "only hinge and slide joints",
    ),
}


def _train(tmp_path, *argv: str) -> list[str]:
    base = ["train", "--algo", "mlac", "--approx", "llr", "--episodes", "2", "--seed", "0"]
    return [*base, "--out", str(tmp_path / "run"), "--quiet", *argv]


@pytest.mark.parametrize("name", sorted(BAD_MODELS))
def test_a_bad_model_file_is_one_message_exit_2_and_nothing_written(tmp_path, capsys, name):
    text, message = BAD_MODELS[name]
    (tmp_path / name).write_text(text)
    assert main(_train(tmp_path, "--model", str(tmp_path / name))) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--model", "missing.xml"], "missing.xml' does not exist"),
        (["--env", "dm_control:cartpole/spin"], "available tasks: balance, balance_sparse"),
        (
            ["--set", "environment_kwargs.xml='a.xml'"],
            "unknown environment keyword argument(s) xml",
        ),
        (
            ["--env", "dm_control:lqr/lqr_2_1", "--set", "task_kwargs.time_limit=10.0"],
            "the action spec must be bounded",
        ),
        (["--env", "dm_control:lqr/lqr_2_1"], "time_limit is infinite"),
        (
            ["--env", "dm_control:fish/swim", "--set", "environment_kwargs.control_timestep=0.01"],
            "multiple values for keyword argument 'control_timestep'",
        ),
        (["--set", "task_kwargs.time_limit='x'"], "a task or environment keyword is bad"),
        (["--workers", "0"], "argument --workers: must be an integer >= 1, got '0'"),
        (["--workers", "-1"], "argument --workers: must be an integer >= 1, got '-1'"),
        (
            ["--env", "dm_control:cartpole/balance", "--set", "agent.reward_gradient='task'"],
            "gives no reward derivative dr/du",
        ),
    ],
)
def test_bad_environment_input_is_one_message_exit_2(tmp_path, capsys, argv, message):
    assert main(_train(tmp_path, *argv)) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


@pytest.mark.render
def test_train_on_an_unseen_mjcf_plant_refuses_to_mix_runs_and_renders(tmp_path, capsys):
    (tmp_path / "double.xml").write_text(DOUBLE_PENDULUM)
    argv = _train(
        tmp_path, "--model", str(tmp_path / "double.xml"), "--set", "task_kwargs.time_limit=1.0"
    )
    assert main(argv) == 0
    run = tmp_path / "run"
    recorded = json.loads((run / "config.json").read_text())["config"]
    assert recorded["env"] == f"mjcf:{tmp_path / 'double.xml'}"
    assert recorded["agent"]["reward_gradient"] == "task"  # the generic task gives dr/du
    assert main(argv) == 0  # the same run again: resumed, nothing left to run
    other = [*argv, "--set", "critic.learning_rate=0.5"]
    assert main(other) == 2  # another configuration's results: refused
    assert "--force" in capsys.readouterr().err
    assert main([*other, "--force"]) == 0
    video = tmp_path / "new" / "folder" / "plant.gif"  # a folder that does not exist yet
    assert main(["render", "--agent", str(run), "--out", str(video), "--size", "64x48"]) == 0
    assert video.stat().st_size > 1000


@pytest.mark.render
def test_a_saved_suite_agent_renders(tmp_path):
    argv = ["train", "--algo", "sac", "--approx", "llr", "--env", "dm_control:cartpole/balance"]
    argv += ["--episodes", "1", "--seed", "0", "--set", "task_kwargs.time_limit=0.2"]
    assert main([*argv, "--out", str(tmp_path / "run"), "--quiet"]) == 0
    video = tmp_path / "suite.gif"
    assert (
        main(["render", "--agent", str(tmp_path / "run"), "--out", str(video), "--size", "64x48"])
        == 0
    )
    assert video.stat().st_size > 1000


def test_the_curve_band_never_rises_above_the_best_possible_return():
    from mlac.app.stats import bootstrap_band

    returns = np.array([[-1.0, 0.0], [-0.5, 0.0], [-400.0, -1.0]])
    mean, low, high = bootstrap_band(returns)
    assert np.all(high <= 0) and np.all(low <= mean) and np.all(mean <= high)
    np.testing.assert_allclose(mean, returns.mean(axis=0))


def test_the_yardstick_is_measured_for_the_task_at_hand():
    from mlac.app.baselines import baseline_returns

    balance = cfg.set_field(cfg.preset("sac", "llr"), "env", "pendulum/balance")
    nothing = baseline_returns(balance, "zero", [0, 1, 2])
    assert nothing.shape == (3, 1) and -3600 < nothing.mean() < -3000  # not -4934.8
    swingup = baseline_returns(cfg.preset("sac", "llr"), "zero", [0])
    assert swingup[0, 0] == pytest.approx(-4934.8, abs=0.1)
    random = baseline_returns(cfg.preset("sac", "llr"), "random", [0, 1])
    assert random[0, 0] != random[1, 0]


def test_the_progress_bar_counts_a_retried_job_once():
    import io

    from mlac.app.execute import Progress

    stream = io.StringIO()
    bar = Progress(10, stream=stream)
    assert "starting" in stream.getvalue()  # "compiling" only when a job compiles (test_cli)
    bar.update("a", 1, -1.0)
    bar.update("b", 2, -2.0)
    bar.update("a", 1, -1.0)  # job a run again after its worker was lost
    assert bar.done == 3
    bar.update("a", 2, -3.0)
    assert bar.done == 4
    bar.close()
    assert "latest return -3.0" in stream.getvalue()


def test_an_action_repeat_holds_the_action_and_sums_the_rewards():
    inner = envs.make("dm_control:cartpole/balance", {"random": 3})
    repeated = envs.ActionRepeat(envs.make("dm_control:cartpole/balance", {"random": 3}), 3)
    assert repeated.control_timestep() == pytest.approx(0.03)
    assert repeated._step_limit == 334  # ceil(1000 / 3)
    inner.reset(), repeated.reset()
    total_inner = total_repeated = 0.0
    action = np.array([0.3])
    for _ in range(5):
        step = repeated.step(action)
        total_repeated += step.reward
        for _ in range(3):
            total_inner += inner.step(action).reward
        np.testing.assert_array_equal(
            step.observation["position"], inner.physics.bounded_position()
        )
    assert total_repeated == pytest.approx(total_inner, rel=1e-12)
    info = envs.model_info(repeated)
    assert info.control_timestep == pytest.approx(0.03) and info.step_limit == 334
    ours = envs.model_info(envs.ActionRepeat(envs.make("pendulum/swingup"), 2))
    assert ours.reward_input_gradient is None  # the task's dr/du is of one step's reward


def test_the_carried_over_action_repeat_brings_the_step_nearest_the_papers():
    assert defaults.action_repeat(0.01) == 3 and defaults.action_repeat(0.05) == 1
    config = preset_for("mlac", "llr", env="dm_control:cartpole/balance")  # a dense reward
    assert config.action_repeat == 3 and config.agent.gamma == pytest.approx(0.97)
    # 334 agent steps per episode, and 3 inputs more than the pendulum's 2 (sqrt(10) per
    # input, at most 10x: defaults.Rules.memory_factor)
    assert config.critic.memory_size == round(2000 * 334 / 100 * 10)
    assert config.process.memory_size == round(100 * 334 / 100 * 10)
    result = run_experiment(cfg.set_field(short(config, 0.3), "episodes", 2), 0)
    assert len(result.returns) == 2 and np.isfinite(result.returns).all()


def test_reproduce_moves_the_study_to_another_environment():
    from mlac.app.reproduce import study_configs

    with pytest.raises(ConfigError, match="feature budget"):
        study_configs(["quick"], 2, [("env", "cartpole/swingup")])
    configs = study_configs(
        ["quick"], 2, [("env", "cartpole/swingup"), ("process.centres", [5, 5, 5, 5, 4])]
    )
    assert {c.env for c in configs.values()} == {"cartpole/swingup"}
    assert configs["quick_mlac_rbf"].process.centres == (5, 5, 5, 5, 4)
    assert configs["quick_mlac_llr"].critic.distance_weights != (1.0, 0.1)


@pytest.mark.parametrize("algo", ["mlac", "sac"])
def test_the_committed_tuned_cart_pole_configurations_load(algo):
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "runs" / "plants" / f"cartpole-swingup-{algo}.toml"
    config = resolve_config(cfg.load_toml(path, preset_for(algo, "llr", env="cartpole/swingup")))
    assert config.critic.memory_size == 10_000
    assert config.critic.distance_weights == (0.05, 1.0, 0.05, 0.2)


@pytest.mark.slow
def test_a_repeat_the_user_sets_is_kept_and_the_rest_carried_over_to_its_step():
    from mlac.app.tasks import configure

    def overrides(config, repeat=None):
        config = cfg.set_field(config, "env", "dm_control:cartpole/swingup")
        return config if repeat is None else cfg.set_field(config, "action_repeat", repeat)

    before = defaults.ISSUE_20  # the horizon in seconds: gamma follows the step alone
    carried = configure("mlac", "llr", "quick", overrides, before)
    assert carried.action_repeat == 3 and carried.agent.gamma == pytest.approx(0.97)
    assert carried.agent.reward_scale == pytest.approx(5 * math.pi**2 / 3, rel=1e-3)
    every_step = configure("mlac", "llr", "quick", lambda c: overrides(c, 1), before)
    assert every_step.action_repeat == 1 and every_step.agent.gamma == pytest.approx(
        0.97 ** (1 / 3)
    )
    assert every_step.critic.memory_size == 20_000


def test_a_task_starting_at_its_target_gets_a_bounded_reward_scale(tmp_path):
    (tmp_path / "double.xml").write_text(DOUBLE_PENDULUM)
    env = f"mjcf:{tmp_path / 'double.xml'}"
    noisy = preset_for("sac", "llr", env=env, task_kwargs={"initial_noise": 0.01})
    assert noisy.agent.reward_scale < 1e4  # not 5 pi^2 / (a tiny zero-action reward)


def test_the_memory_grows_with_the_inputs_and_translations_weigh_a_tenth():
    """The rules of issue 21 (``defaults.Rules``): an LLR memory sqrt(10) times larger per
    input beyond the pendulum's (at most 10x), translational inputs at a tenth of 1 / span
    in the critic and actor only; the rules before them leave both as they were."""
    rules = defaults.Rules()
    assert rules.memory_factor(0) == 1.0 and rules.memory_factor(-1) == 1.0
    assert rules.memory_factor(1) == pytest.approx(math.sqrt(10))
    assert rules.memory_factor(2) == pytest.approx(10) and rules.memory_factor(5) == 10
    preset = cfg.preset("mlac", "llr")
    task = TaskInfo([-1.0], [1.0], [False] * 4, None, [True, False, True, False])
    carried = defaults.carry_over(preset, task, 0.05, 100)
    assert carried.critic.memory_size == 10 * preset.critic.memory_size
    assert carried.process.memory_size == 10 * preset.process.memory_size  # 5 inputs, not 3
    low, high = -np.arange(1.0, 5.0), np.arange(1.0, 5.0)
    resolved = defaults.resolve(carried, task, low, high)
    share = np.array([0.1, 1.0, 0.1, 1.0])
    np.testing.assert_allclose(resolved.critic.distance_weights, share / (high - low))
    np.testing.assert_allclose(resolved.actor.distance_weights, share / (high - low))
    np.testing.assert_allclose(resolved.process.distance_weights, 1 / np.append(high - low, 2.0))
    before = defaults.resolve(
        defaults.carry_over(preset, task, 0.05, 100, 1.0, defaults.SPARSE_ONLY), task, low, high
    )
    assert before.critic.memory_size == preset.critic.memory_size
    np.testing.assert_allclose(before.critic.distance_weights, 1 / (high - low))


def test_the_tasks_state_which_inputs_are_translational():
    import envs

    cartpole = envs.model_info(envs.make("cartpole/swingup"))
    assert cartpole.translation_mask.tolist() == [True, False, True, False]
    assert not envs.model_info(envs.make("pendulum/swingup")).translation_mask.any()
    suite = envs.model_info(envs.make("dm_control:cartpole/balance"))
    assert suite.translation_mask.shape == suite.angle_mask.shape
    assert not suite.translation_mask.any()  # the suite states none
    with pytest.raises(ValueError, match="translation_mask"):
        TaskInfo([-1.0], [1.0], [False, True], None, [True])
