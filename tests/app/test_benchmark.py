"""``mlac benchmark``: the task set and learners, bad input refused before anything is
written, the evaluation protocol, the results store (resumable, refusing changed cells) and
the report's statistics."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from mlac import config as cfg
from mlac.app.benchmark import published, report, run, tasks
from mlac.app.cli import main
from mlac.app.experiment import run_experiment
from mlac.app.results import config_hash
from mlac.app.tasks import resolve_config

BALANCE = "dm_control:cartpole/balance"

UNBOUNDED = """<mujoco model="free-slider">
  <worldbody>
    <body name="slider">
      <joint name="slide" type="slide" axis="1 0 0" damping="1"/>
      <geom type="box" size=".1 .1 .1" mass="1"/>
    </body>
  </worldbody>
  <actuator><motor joint="slide" ctrllimited="false"/></actuator>
</mujoco>
"""


# ----------------------------------------------------------------------------- the task set


def test_the_default_set_is_the_issues_and_the_named_sets_partition_it():
    names = [t.env for t in tasks.DEFAULT]
    assert names[:2] == ["pendulum/swingup", "cartpole/swingup"]
    assert set(names[2:]) == {
        f"dm_control:{n}"
        for n in (
            "pendulum/swingup",
            "cartpole/balance",
            "cartpole/balance_sparse",
            "cartpole/swingup",
            "acrobot/swingup",
            "point_mass/easy",
            "reacher/easy",
            "ball_in_cup/catch",
        )
    }
    assert set(tasks.SETS["paper"]) | set(tasks.SETS["suite"]) == set(tasks.DEFAULT)
    assert tasks.parse_tasks("suite") == tasks.SETS["suite"]
    assert tasks.parse_tasks(None) == tasks.DEFAULT


def test_tasks_and_learners_by_name_and_their_errors():
    chosen = tasks.parse_tasks(f"{BALANCE}, pendulum/swingup,{BALANCE}")
    assert [t.env for t in chosen] == [BALANCE, "pendulum/swingup"]  # once each, in order
    assert chosen[1].steps is None  # the paper's 600 episodes
    assert tasks.parse_learners("sac-llr,mlac-rbf") == ("sac-llr", "mlac-rbf")
    with pytest.raises(ValueError, match=r"unknown learner 'mlac-xyz'; allowed: .*mlac-llr"):
        tasks.parse_learners("mlac-xyz")
    with pytest.raises(ValueError, match=r"unknown task 'dm_control:cartpole/fly'.*known tasks"):
        tasks.parse_tasks("dm_control:cartpole/fly")


@pytest.mark.slow
def test_budgets_are_counted_in_environment_steps():
    suite = tasks.configuration(tasks.BenchmarkTask(BALANCE), "mlac-llr")
    assert suite.action_repeat == 3 and suite.episodes == 100  # 1000 steps each, repeat held
    assert tasks.budget_of(suite) == 100_000
    short = tasks.configuration(tasks.BenchmarkTask(BALANCE), "sac-llr", steps=2999)
    assert short.episodes == 2
    paper = tasks.configuration(tasks.parse_tasks("pendulum/swingup")[0], "mlac-llr")
    assert paper.episodes == 600 and tasks.budget_of(paper) == 60_000
    table_i = resolve_config(cfg.preset("mlac", "llr", "best"))
    assert config_hash(paper) == config_hash(table_i)


def test_another_rule_set_measures_a_rules_effect_and_leaves_the_paper_alone():
    from mlac import defaults

    cartpole, paper = tasks.parse_tasks("cartpole/swingup,pendulum/swingup")
    now = run.cells([cartpole, paper], ["mlac-llr"])
    before = run.cells([cartpole, paper], ["mlac-llr"], rules=defaults.RULE_SETS["sparse-only"])
    assert now[0].config.critic.memory_size == 10 * before[0].config.critic.memory_size
    assert now[0].digest != before[0].digest
    assert now[1].digest == before[1].digest  # Table I, whatever the rules


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--tasks", "dm_control:nope/nope"], "unknown task"),
        (["--tasks", "default,pendulum/swingup"], "unknown task 'default'"),
        (["--algos", "mlac-llr,deep-sac"], "allowed: sac-rbf"),
        (["--tasks", BALANCE, "--steps", "999"], "shorter than one episode"),
        (["--tasks", BALANCE, "--steps", "0"], "--steps must be >= 1"),
    ],
)
def test_bad_input_is_one_message_exit_2_and_nothing_written(tmp_path, capsys, argv, message):
    out = tmp_path / "bench"
    assert main(["benchmark", *argv, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_an_unbounded_action_spec_is_refused(tmp_path, capsys):
    model = tmp_path / "slider.xml"
    model.write_text(UNBOUNDED)
    out = tmp_path / "bench"
    assert main(["benchmark", "--tasks", f"mjcf:{model}", "--out", str(out), "--quiet"]) == 2
    assert "bounded" in capsys.readouterr().err
    assert not out.exists()


# ----------------------------------------------------------------------------- evaluation


@pytest.mark.slow
def test_evaluation_leaves_learning_alone_and_is_a_pure_function_of_the_seed():
    config = cfg.preset("sac", "llr", "quick")
    config.episodes = 3
    plain = run_experiment(config, 4)
    first = run_experiment(config, 4, evaluation=3)
    again = run_experiment(config, 4, evaluation=3)
    np.testing.assert_array_equal(plain.returns, first.returns)
    assert plain.evaluation.size == 0 and first.evaluation.shape == (3,)
    np.testing.assert_array_equal(first.evaluation, again.evaluation)
    # greedy, learning nothing, from the pendulum's one initial state: three equal episodes
    assert np.ptp(first.evaluation) == 0
    assert math.isfinite(first.cpu_time) and first.cpu_time > 0


def test_learners_and_baselines_are_evaluated_from_the_same_fresh_initial_states():
    """On a task with random initial states: the evaluation environment of a seed starts every
    actor at the same states, episode by episode, and they are not the learning episodes'."""
    from mlac.app import experiment
    from mlac.app.baselines import FixedPolicy
    from mlac.app.tasks import make_environment, task_info
    from mlac.loop import EnvironmentLoop

    config = tasks.configuration(tasks.BenchmarkTask(BALANCE), "sac-llr", steps=1000)
    info = task_info(make_environment(config, 0))

    def first_states(actor, evaluation=True) -> list[float]:
        environment = make_environment(config, 3, evaluation=evaluation)
        starts = []
        loop = EnvironmentLoop(environment, actor)
        original = environment.reset

        def reset():
            timestep = original()
            starts.append(float(timestep.observation["position"][0]))
            return timestep

        environment.reset = reset
        for _ in range(3):
            loop.run_episode(greedy=True, learn=False)
        return starts

    _, agent = experiment.build_experiment(config, 3)
    zero = FixedPolicy("zero", info.action_low, info.action_high, 3)
    random = FixedPolicy("random", info.action_low, info.action_high, 3)
    starts = first_states(agent)
    assert starts == first_states(zero) == first_states(random)
    assert len(set(starts)) == 3  # fresh states, episode after episode
    assert starts != first_states(zero, evaluation=False)


# ----------------------------------------------------------------------------- a small run


def test_a_smoke_run_or_another_rule_set_gets_a_folder_of_its_own_by_default():
    from mlac.app.cli import default_benchmark_out

    # under runs/local, which git ignores: the committed run, runs/benchmark, only by --out
    assert default_benchmark_out(None, "default") == "runs/local/benchmark"
    assert default_benchmark_out(2000, "default") == "runs/local/benchmark-steps2000"
    assert default_benchmark_out(None, "no-memory") == "runs/local/benchmark-rules/no-memory"
    assert (
        default_benchmark_out(2000, "no-memory") == "runs/local/benchmark-rules/no-memory-steps2000"
    )


@pytest.mark.slow
def test_a_small_benchmark_runs_resumes_and_reports(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(report, "AGGREGATE_REPS", 200)  # the statistics are tested below
    monkeypatch.setattr(report, "PROFILE_REPS", 100)
    monkeypatch.setattr(run, "EVALUATION_EPISODES", 3)  # of 1000 steps each: the test's bulk
    out = tmp_path / "bench"
    argv = ["benchmark", "--tasks", BALANCE, "--steps", "2000", "--experiments", "2"]
    argv += ["--algos", "sac-llr", "--workers", "1", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    assert "BENCHMARK.md" in capsys.readouterr().out
    files = sorted(out.glob("dm_control-cartpole-balance/sac-llr/seed-*.npz"))
    assert [f.name for f in files] == ["seed-00.npz", "seed-01.npz"]
    with np.load(files[0]) as data:
        assert data["returns"].shape == (2,) and data["evaluation"].shape == (3,)
    baselines = json.loads((out / "dm_control-cartpole-balance" / "baselines.json").read_text())
    assert set(baselines["nothing"]) == {"0", "1"} and len(baselines["random"]["1"]) == 3
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert {r["learner"] for r in rows} == {"sac-llr", "nothing", "random"}
    text = (out / "BENCHMARK.md").read_text()
    assert "| SAC-LLR | 2 |" in text and "| doing nothing | 2 |" in text
    assert "SAC 998.7" in text  # the published level beside the results
    for figure in ("curves.png", "aggregate.png", "profiles.png"):
        assert (out / figure).stat().st_size > 1000
    # a rerun runs nothing and leaves the results as they were
    stamps = {f: f.stat().st_mtime_ns for f in files}
    assert main(argv) == 0
    assert {f: f.stat().st_mtime_ns for f in files} == stamps
    cells = run.stored_cells(out)
    assert [(c.task.env, c.learner) for c in cells] == [(BALANCE, "sac-llr")]
    # another budget is another configuration of the stored cell: refused without --force
    longer = [a if a != "2000" else "3000" for a in argv]
    assert main(longer) == 2
    assert "other configurations" in capsys.readouterr().err
    assert {f: f.stat().st_mtime_ns for f in files} == stamps  # nothing touched


def test_a_stored_cell_of_another_configuration_is_refused_unless_forced(tmp_path):
    out = tmp_path / "bench"
    cell = run.Cell(tasks.BenchmarkTask(BALANCE, 1000), "sac-llr", cfg.preset("sac", "llr"))
    other = cfg.set_field(cell.config, "agent.gamma", 0.9)
    run._claim(out, [cell], force=False)
    (out / cell.folder).mkdir(parents=True)
    (out / cell.folder / "seed-00.npz").write_bytes(b"old")
    changed = run.Cell(cell.task, cell.learner, other)
    with pytest.raises(run.BenchmarkError, match=r"other configurations for .* sac-llr"):
        run._claim(out, [changed], force=False)
    run._claim(out, [changed], force=True)
    assert not (out / cell.folder / "seed-00.npz").exists()
    entry = json.loads((out / run.MANIFEST).read_text())["tasks"]["dm_control-cartpole-balance"]
    assert entry["learners"]["sac-llr"]["hash"] == config_hash(other)


def test_a_folder_of_something_else_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    cell = run.Cell(tasks.BenchmarkTask(BALANCE, 1000), "sac-llr", cfg.preset("sac", "llr"))
    with pytest.raises(run.BenchmarkError, match="not a benchmark's"):
        run._claim(tmp_path, [cell], force=False)


# ----------------------------------------------------------------------------- statistics


def _task_results(scores: dict[str, list[float]], env: str = BALANCE) -> report.TaskResults:
    found = report.TaskResults(tasks.BenchmarkTask(env), 100_000)
    for learner, values in scores.items():
        if learner in report.BASELINE_LABELS:
            found.baselines[learner] = np.array(values)
            continue
        found.learners[learner] = [
            run.Experiment(np.zeros(3), np.full(10, v), 1.0, None) for v in values
        ]
    found.reference = (published.best_100k(env), "published")
    found.failure = (500.0, "a level")
    return found


def test_normalized_scores_put_random_at_0_and_the_best_published_level_at_1():
    best = published.best_100k(BALANCE)
    assert best == 998.7
    results = _task_results(
        {"mlac-llr": [best, 300.0], "nothing": [700.0, 700.0], "random": [300.0, 300.0]}
    )
    np.testing.assert_allclose(report.normalized(results, "mlac-llr"), [1.0, 0.0])
    np.testing.assert_allclose(report.normalized(results, "random"), [0.0, 0.0])


def test_task_rows_count_failures_and_pair_the_differences_by_seed():
    results = _task_results(
        {"sac-llr": [600.0, 400.0, 800.0], "nothing": [500.0, 390.0, 790.0], "random": [0, 0, 0]}
    )
    rows = {r["row"]: r for r in report.task_rows(results)}
    assert rows["sac-llr"]["failures"] == 1  # 400 < 500
    diff, ci = rows["sac-llr"]["vs_nothing"]
    assert diff == pytest.approx(40.0)
    assert ci.low > 0  # paired: every seed is 10 to 100 above doing nothing
    assert rows["sac-llr"]["median"] == 600.0


def test_a_diverged_experiment_scores_the_random_level_and_counts_as_a_failure():
    results = _task_results(
        {"sac-llr": [900.0, 800.0, 700.0], "nothing": [600.0] * 3, "random": [100.0] * 3}
    )
    results.learners["sac-llr"][1] = run.Experiment(np.zeros(2), np.empty(0), 1.0, "diverged")
    np.testing.assert_allclose(results.scores("sac-llr"), [900.0, 100.0, 700.0])
    row = next(r for r in report.task_rows(results) if r["row"] == "sac-llr")
    assert row["n"] == 3 and row["diverged"] == 1 and row["failures"] == 1
    assert row["mean"] == pytest.approx(1700 / 3)
    matrices, _ = report.aggregate_scores([results])
    assert np.isfinite(matrices["SAC-LLR"]).all()


def test_the_aggregate_uses_rliable_on_the_tasks_with_a_reference_level(monkeypatch):
    monkeypatch.setattr(report, "AGGREGATE_REPS", 500)
    a = _task_results({"mlac-llr": [900.0] * 3, "nothing": [700.0] * 3, "random": [300.0] * 3})
    b = _task_results(
        {"mlac-llr": [0.0] * 3, "nothing": [0.0] * 3, "random": [0.0] * 3}, "cartpole/swingup"
    )
    b.reference = None
    matrices, used = report.aggregate_scores([a, b])
    assert used == [BALANCE]
    assert matrices["MLAC-LLR"].shape == (3, 1)
    points, intervals, names = report.aggregates(matrices)
    assert names[0] == "IQM"
    assert points["random actions"][0] == pytest.approx(0.0)
    assert intervals["MLAC-LLR"].shape == (2, 4)
    expected = (900.0 - 300.0) / (published.best_100k(BALANCE) - 300.0)
    assert points["MLAC-LLR"][0] == pytest.approx(expected)  # IQM of equal runs
    # a row's interval does not depend on the other rows (one seeded generator each)
    _, alone_ci, _ = report.aggregates({"MLAC-LLR": matrices["MLAC-LLR"]})
    np.testing.assert_array_equal(alone_ci["MLAC-LLR"], intervals["MLAC-LLR"])
    _, again, _ = report.aggregates(matrices)  # seeded: the same intervals every time
    for name in matrices:
        np.testing.assert_array_equal(again[name], intervals[name])


def test_mlac_bench_times_a_benchmark_set_or_a_list_of_environments():
    from mlac.app.bench import environments

    assert environments("suite") == [t.env for t in tasks.SETS["suite"]]
    assert environments(f"{BALANCE}, pendulum/swingup") == [BALANCE, "pendulum/swingup"]
    assert environments(None) == []


def _results(env: str, learner: list[float], nothing: list[float], random: list[float]):
    experiments = [run.Experiment(np.zeros(2), np.full(10, v), 1.0, None) for v in learner]
    task = report.TaskResults(tasks.BenchmarkTask(env), 1000, {"mlac-llr": experiments})
    task.baselines = {"nothing": np.array(nothing), "random": np.array(random)}
    return task


def test_the_targets_are_judged_by_their_intervals():
    from mlac.app.benchmark import targets

    seeds = 10
    clear = _results("dm_control:cartpole/swingup", [200.0 + i for i in range(seeds)],
                     [0.0] * seeds, [60.0 + i for i in range(seeds)])  # fmt: skip
    tied = _results("dm_control:cartpole/balance", [740.0 + 2 * (-1) ** i for i in range(seeds)],
                    [740.0] * seeds, [300.0] * seeds)  # fmt: skip
    reached, text = targets.t1([clear])
    assert reached and "1 of 1 tasks" in text
    reached, text = targets.t1([clear, tied])  # a tie with doing nothing is not a beat
    assert reached is False and "not on `dm_control:cartpole/balance`" in text
    sparse = _results("dm_control:pendulum/swingup", [0.0] * 9 + [50.0], [0.0] * seeds,
                      [0.0] * seeds)  # fmt: skip
    reached, text = targets.t3([sparse])  # 5.0, but its interval reaches 0; and below 96
    assert reached is False and "not above 0" in text
    reached, _ = targets.t4([clear])  # 209.5 < deep SAC's published 835
    assert reached is False
    lines = "\n".join(targets.section([clear, tied]))
    assert "**T1** **not reached**" in lines and "**T2** **not measured**" in lines


def test_t2_is_not_measured_where_no_agent_file_can_be_replayed():
    from types import SimpleNamespace

    from mlac.app.benchmark import targets

    def task(holds):
        return SimpleNamespace(task=SimpleNamespace(env=targets.HOLD_TASK), holds=holds)

    assert targets.t2([task({targets.LEARNER: (0, 0)})])[0] is None  # a fresh clone
    assert targets.t2([task({targets.LEARNER: (7, 10)})]) == (
        True,
        f"MLAC-LLR holds the pole in 7 of 10 greedy final episodes (needed: "
        f"{targets.HOLDS_NEEDED} of 10)",
    )
