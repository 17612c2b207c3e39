"""The ``mlac`` command: train smoke runs, determinism across workers, bench, bad input."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mlac import registry
from mlac.app.cli import main


def read_returns(folder):
    with open(folder / "returns.csv") as f:
        rows = list(csv.DictReader(f))
    return {(int(r["seed"]), int(r["episode"])): float(r["return"]) for r in rows}


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["sac", "mlac", "rmac"])
@pytest.mark.parametrize("approx", ["rbf", "llr"])
def test_train_smoke_all_combinations(tmp_path, algo, approx):
    out = tmp_path / f"{algo}-{approx}"
    args = ["train", "--algo", algo, "--approx", approx, "--episodes", "3", "--seeds", "2"]
    assert main([*args, "--out", str(out), "--workers", "1", "--quiet"]) == 0
    returns = read_returns(out)
    assert sorted(returns) == [(s, e) for s in range(2) for e in range(3)]
    assert all(-20000 < v < 0 for v in returns.values())
    meta = json.loads((out / "config.json").read_text())
    assert meta["config"]["algo"] == algo and meta["seeds"] == [0, 1]
    assert (out / "curve.png").stat().st_size > 1000
    assert (out / "agent-seed0.npz").is_file() and (out / "agent-seed1.npz").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["mlac", "rmac"])
def test_train_a_mixed_approximator(tmp_path, algo):
    """``--approx rbf+llr``: RBF critic and actor (reference model), LLR process model."""
    from mlac.app.paper.study import label

    out = tmp_path / "mixed"
    args = ["train", "--algo", algo, "--approx", "rbf+llr", "--episodes", "3", "--seeds", "1"]
    assert main([*args, "--out", str(out), "--workers", "1", "--quiet"]) == 0
    config = json.loads((out / "config.json").read_text())["config"]
    policy = "actor" if algo == "mlac" else "reference"
    assert (config["critic"]["kind"], config[policy]["kind"], config["process"]["kind"]) == (
        "rbf", "rbf", "llr"
    )  # fmt: skip
    assert all(-20000 < v < 0 for v in read_returns(out).values())
    assert label(algo, "rbf+llr") == f"{algo.upper()}-RBF+LLR"


@pytest.mark.dask
def test_results_do_not_depend_on_workers(tmp_path):
    common = ["train", "--algo", "mlac", "--approx", "llr", "--episodes", "2", "--seeds", "2"]
    assert main([*common, "--out", str(tmp_path / "w1"), "--workers", "1", "--quiet"]) == 0
    assert main([*common, "--out", str(tmp_path / "w2"), "--workers", "2", "--quiet"]) == 0
    assert read_returns(tmp_path / "w1") == read_returns(tmp_path / "w2")


@pytest.mark.slow
def test_config_file_and_dotted_overrides(tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text(
        "episodes = 2\n[critic]\nlearning_rate = 0.25\n[agent.exploration]\nsigma = 0.5\n"
    )
    out = tmp_path / "run"
    argv = ["train", "--algo", "sac", "--approx", "rbf", "--config", str(toml)]
    assert main([*argv, "--set", "actor.isect=0.6", "--out", str(out), "--quiet"]) == 0
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["episodes"] == 2 and config["critic"]["learning_rate"] == 0.25
    assert config["agent"]["exploration"]["sigma"] == 0.5 and config["actor"]["isect"] == 0.6


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--set", "critic.lerning_rate=0.1"], "unknown configuration field 'critic.lerning_rate'"),
        (["--set", "critic.learning_rate='fast'"], "critic.learning_rate must be a number"),
        (["--set", "critic.neighbours=0"], "critic.neighbours must be in [1, memory_size]"),
        (["--set", "agent.gamma=1.5"], "agent.gamma must be in [0, 1)"),
        (["--set", "env=pendulum/spin"], "unknown task 'spin'"),
        (["--set", "task=spin"], "'task' is now 'env'"),
    ],
)
def test_bad_configuration_is_one_message_and_exit_2(tmp_path, capsys, argv, message):
    base = ["train", "--algo", "mlac", "--approx", "llr", "--episodes", "1"]
    assert main([*base, *argv, "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


@pytest.mark.slow
def test_unknown_algorithm_exits_2():
    result = subprocess.run(
        [sys.executable, "-m", "mlac.app.cli", "train", "--algo", "ppo", "--approx", "llr"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "invalid choice: 'ppo'" in result.stderr


def test_diverging_seed_is_reported_and_the_others_written(tmp_path, monkeypatch, capsys):
    import mlac.app.execute as execute
    from mlac.app.experiment import run_experiment

    def flaky(resolved, seed, on_episode=None, evaluation=0):  # a job's configuration is Resolved
        if seed == 1:
            resolved.config.critic.learning_rate = 1e300
        return run_experiment(resolved, seed, on_episode)

    monkeypatch.setattr(execute, "run_experiment", flaky)
    out = tmp_path / "run"
    argv = ["train", "--algo", "sac", "--approx", "rbf", "--episodes", "4", "--seeds", "2"]
    assert main([*argv, "--workers", "1", "--out", str(out), "--quiet"]) == 0  # a result
    assert "seed 1 diverged in episode" in capsys.readouterr().err
    returns = read_returns(out)
    assert [e for s, e in returns if s == 0] == [0, 1, 2, 3]
    meta = json.loads((out / "config.json").read_text())
    assert "1" in meta["errors"]
    assert (out / "agent-seed0.npz").is_file() and not (out / "agent-seed1.npz").exists()


@pytest.mark.slow
def test_bench_names(capsys):
    from mlac.app.bench import approximator_costs, step_costs

    costs = approximator_costs(quick=True)
    costs.update(step_costs(warmup_episodes=1, rounds=1))
    names = ["llr/query", "llr/update", "rbf/value_grad", "step/env"]
    names += [f"step/{a}-{b}" for a in ("sac", "mlac", "rmac") for b in ("rbf", "llr")]
    for name in names:
        assert np.isfinite(costs[name]) and costs[name] > 0, name
    assert costs["step/mlac-llr"] > costs["step/env"]
    assert costs["llr5/query/N=20000"] > 0 and costs["llr5/query/N=2000"] > 0
    # every scale entry, and brute force beside the index where "auto" indexes (N = 20,000)
    for prefix in ("llr", "llr5"):
        for n in (2000, 20000):
            for what in ("batch", "update", "query+update"):
                assert costs[f"{prefix}/{what}/N={n}"] > 0
        assert costs[f"{prefix}/query/N=20000/brute"] > 0
        assert costs[f"{prefix}/batch/N=20000/brute"] > 0
    assert "llr/query/N=2000/brute" not in costs  # not indexed: the same search
    assert "llr5/query/N=2000/brute" not in costs  # (2-D from 4000 rows, 5-D from 16,000)
    # the index at N = 20,000 in 2-D: far below brute force's cost (measured 4x)
    assert costs["llr/query/N=20000"] < costs["llr/query/N=20000/brute"]
    cartpole = step_costs(warmup_episodes=1, rounds=1, env="cartpole/swingup")
    assert set(cartpole) == {"step/cartpole/swingup/env"} | {
        f"step/cartpole/swingup/{a}-llr" for a in registry.algorithm_names()
    }  # every registered algorithm (the switching agent too)


# ----------------------------------------------------------------------------- run folders


@pytest.mark.slow
def test_the_default_run_folder_is_one_rule_of_the_resolved_configuration(
    tmp_path, monkeypatch, capsys
):
    """``runs/train/ENV/ALGO-APPROX-TUNING`` for every environment, the default one too,
    APPROX from the configuration as resolved (a ``--set critic.kind`` counts), and the
    help says so."""
    from mlac.app.cli import _configure, build_parser
    from mlac.app.train import RUN_FOLDER, run_folder

    def folder(*argv):
        args = build_parser().parse_args(["train", *argv])
        return str(run_folder(_configure(args), args.tuning))

    assert (
        folder("--algo", "mlac", "--approx", "llr") == "runs/train/pendulum-swingup/mlac-llr-quick"
    )
    assert (
        folder("--algo", "mlac", "--approx", "llr", "--set", "critic.kind=rbf")
        == "runs/train/pendulum-swingup/mlac-rbf+llr-quick"
    )
    assert (
        folder("--algo", "sac", "--approx", "llr", "--env", "dm_control:cartpole/balance")
        == "runs/train/dm_control-cartpole-balance/sac-llr-quick"
    )
    monkeypatch.chdir(tmp_path)
    argv = ["train", "--algo", "sac", "--approx", "rbf", "--set", "critic.kind=llr"]
    assert main([*argv, "--episodes", "1", "--seed", "0", "--quiet"]) == 0
    assert (tmp_path / "runs/train/pendulum-swingup/sac-llr+rbf-quick/returns.csv").is_file()
    monkeypatch.setenv("COLUMNS", "300")  # argparse's help on long lines
    capsys.readouterr()
    assert main(["train", "--help"]) == 0
    assert f"output folder (default {RUN_FOLDER}, from the resolved configuration" in (
        capsys.readouterr().out
    )


def _table_fields() -> list[str]:
    """The configuration's table-valued fields (a ``dict`` type), at every level."""
    import dataclasses
    import typing

    from mlac import config as cfg

    found = []

    def visit(obj, prefix: str) -> None:
        hints = typing.get_type_hints(type(obj))
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                visit(value, f"{prefix}{f.name}.")
            elif typing.get_origin(hints[f.name]) is dict:
                found.append(f"{prefix}{f.name}")

    for algo in ("sac", "mlac", "rmac", "switch"):
        visit(cfg.preset(algo, "llr", "quick"), "")
    return sorted(set(found))


def test_dotted_set_values_merge_into_every_table_valued_field_in_any_order():
    """``--set T.a=1 --set T.b=2`` sets both keys of the table T (the second once dropped
    the first), in either order; a later value of one key wins; a table given whole joins
    the keys set before; a table within merges alike."""
    from mlac import config as cfg

    tables = _table_fields()
    assert tables == ["environment_kwargs", "task_kwargs"]
    for table in tables:
        for order in ([("a", 1), ("b", "x")], [("b", "x"), ("a", 1)]):
            config = cfg.preset("mlac", "llr", "quick")
            for key, value in order:
                config = cfg.set_field(config, f"{table}.{key}", value)
            assert getattr(config, table) == {"a": 1, "b": "x"}
        config = cfg.set_field(config, f"{table}.a", 3)
        config = cfg.set_field(config, table, {"c": {"d": 1}})
        config = cfg.set_field(config, f"{table}.c.e", 2)
        assert getattr(config, table) == {"a": 3, "b": "x", "c": {"d": 1, "e": 2}}


@pytest.mark.slow
def test_repeated_set_on_task_kwargs_reaches_the_task(tmp_path):
    """The issue's case: the plant's initial state and its time limit, set one by one, both
    reach the resolved configuration and the task (the pole starts where it was put)."""
    from mlac.app.cli import _configure, build_parser
    from mlac.app.tasks import make_environment

    plant = Path(__file__).resolve().parents[2] / "models" / "pendulum.xml"
    sets = ["task_kwargs.initial_state=[0.5, 0.0]", "task_kwargs.time_limit=2"]
    for order in (sets, sets[::-1]):
        argv = ["train", "--algo", "mlac", "--approx", "llr", "--model", str(plant)]
        for item in order:
            argv += ["--set", item]
        config = _configure(build_parser().parse_args(argv))
        assert config.task_kwargs == {"initial_state": [0.5, 0.0], "time_limit": 2}
        environment = make_environment(config, 0)
        assert environment.reset().observation is not None
        assert environment.physics.data.qpos[0] == pytest.approx(0.5)


@pytest.mark.slow
def test_a_config_file_names_the_run_folder_beside_the_untuned_run(tmp_path, monkeypatch):
    """``mlac train --config best.toml`` (a tuning's result) runs into
    ``...-quick-best``, not into (and not refused by) the untuned run's folder."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "best.toml").write_text("[critic]\nlearning_rate = 0.3\n")
    argv = ["train", "--algo", "sac", "--approx", "rbf", "--episodes", "2", "--seed", "0"]
    argv += ["--workers", "1", "--quiet"]
    assert main(argv) == 0
    assert main([*argv, "--config", "best.toml"]) == 0
    runs = tmp_path / "runs/train/pendulum-swingup"
    assert sorted(p.name for p in runs.iterdir()) == ["sac-rbf-quick", "sac-rbf-quick-best"]
    meta = json.loads((runs / "sac-rbf-quick-best" / "config.json").read_text())
    assert meta["config"]["critic"]["learning_rate"] == 0.3


# ----------------------------------------------------------------------------- resuming


def _interrupt_seed(monkeypatch, interrupted_seed, ran):
    """Experiments record their seed in ``ran``; the one of ``interrupted_seed`` is
    interrupted as SIGTERM interrupts (``main`` turns it into KeyboardInterrupt)."""
    import mlac.app.execute as execute
    from mlac.app.experiment import run_experiment

    def run(config, seed, on_episode=None, evaluation=0):
        ran.append(seed)
        if seed == interrupted_seed:
            raise KeyboardInterrupt
        return run_experiment(config, seed, on_episode)

    monkeypatch.setattr(execute, "run_experiment", run)


@pytest.mark.slow
def test_an_interrupted_train_says_it_is_unfinished_and_a_rerun_runs_only_the_rest(
    tmp_path, monkeypatch, capsys
):
    out = tmp_path / "run"
    argv = ["train", "--algo", "sac", "--approx", "rbf", "--episodes", "3", "--seeds", "3"]
    argv += ["--workers", "1", "--out", str(out), "--quiet"]
    ran = []
    _interrupt_seed(monkeypatch, 1, ran)
    assert main(argv) == 130
    err = capsys.readouterr().err
    lines = err.strip().splitlines()  # one line: what was kept, the command that resumes
    assert lines == [
        f"mlac: interrupted by Ctrl-C; {out} is unfinished and kept (1 of 3 seed(s) done; "
        f'config.json says "finished": false); the same command resumes: mlac ' + " ".join(argv)
    ]
    meta = json.loads((out / "config.json").read_text())
    assert meta["finished"] is False and meta["seeds"] == [0] and meta["missing_seeds"] == [1, 2]
    assert sorted(read_returns(out)) == [(0, e) for e in range(3)]
    first = (out / "seeds" / "seed-00.npz").stat().st_mtime_ns
    ran.clear()
    _interrupt_seed(monkeypatch, None, ran)
    assert main(argv) == 0  # the same command: no --force needed, seed 0 is not run again
    assert sorted(ran) == [1, 2]
    assert "resuming" in capsys.readouterr().err
    assert (out / "seeds" / "seed-00.npz").stat().st_mtime_ns == first
    meta = json.loads((out / "config.json").read_text())
    assert meta["finished"] is True and meta["seeds"] == [0, 1, 2] and meta["missing_seeds"] == []
    # the wall time of both calls: at least the seeds' own
    assert meta["wall_time_s"] >= sum(meta["seed_wall_time_s"].values())
    assert all((out / f"agent-seed{s}.npz").is_file() for s in range(3))
    ran.clear()
    assert main(argv) == 0 and ran == []  # finished: nothing to run
    more = [*argv[:7], "--seed", "5", *argv[9:]]  # another seed adds to the folder's results
    assert main(more) == 0 and ran == [5]
    meta = json.loads((out / "config.json").read_text())
    assert meta["finished"] is True and meta["seeds"] == [0, 1, 2, 5]
    assert sorted({seed for seed, _ in read_returns(out)}) == [0, 1, 2, 5]
    ran.clear()
    fresh = tmp_path / "fresh"
    assert main([*argv[:-3], "--out", str(fresh), "--quiet"]) == 0
    resumed = {k: v for k, v in read_returns(out).items() if k[0] < 3}
    assert read_returns(fresh) == resumed  # resumed, bit for bit the same
    other = [*argv, "--set", "critic.learning_rate=0.5"]
    assert main(other) == 2  # another configuration is refused...
    assert "another configuration); use --force" in capsys.readouterr().err
    ran.clear()
    assert main([*other, "--force"]) == 0 and sorted(ran) == [0, 1, 2]  # ...or replaced
    assert json.loads((out / "config.json").read_text())["seeds"] == [0, 1, 2]


@pytest.mark.slow
def test_sigterm_leaves_train_unfinished_and_marked_so(tmp_path):
    import signal
    import time

    out = tmp_path / "run"
    command = [sys.executable, "-m", "mlac.app.cli", "train", "--algo", "sac", "--approx"]
    command += ["rbf", "--episodes", "150", "--seeds", "3", "--workers", "1", "--out", str(out)]
    client = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "seeds" / "seed-00.npz").exists():
        time.sleep(0.05)
    client.send_signal(signal.SIGTERM)
    _, err = client.communicate(timeout=60)
    assert client.returncode == 143, err  # 128 + SIGTERM
    meta = json.loads((out / "config.json").read_text())
    assert meta["finished"] is False and 0 in meta["seeds"] and 2 in meta["missing_seeds"]
    assert "mlac: interrupted by SIGTERM; " in err and "is unfinished and kept" in err
    assert "the same command resumes: mlac train --algo sac" in err and "Traceback" not in err


# ----------------------------------------------------------------------------- compiling


def test_the_compile_message_only_while_numba_compiles():
    import io

    import numba

    from mlac.app.execute import Progress, compile_notice

    told = []
    fresh = numba.njit(lambda x: x + 1)
    with compile_notice(lambda: told.append(1)):
        fresh(1)
        fresh(2)  # compiled already: no second notice
    assert told == [1]
    with compile_notice(lambda: told.append(2)):
        fresh(3)
    assert told == [1]  # nothing compiled, nothing said
    stream = io.StringIO()
    bar = Progress(4, stream)
    assert "compil" not in stream.getvalue()
    bar.compiling()
    assert Progress.COMPILING in stream.getvalue()
    bar.update("a", 1, -3.0)
    bar.compiling()  # after the first episode: not said again
    bar.close()
    assert stream.getvalue().count(Progress.COMPILING) == 1


@pytest.mark.slow
def test_a_run_with_cached_kernels_says_nothing_of_compiling(tmp_path, capsys):
    argv = ["train", "--algo", "sac", "--approx", "llr", "--episodes", "2", "--seed", "0"]
    assert main([*argv, "--out", str(tmp_path / "warm"), "--workers", "1"]) == 0  # compiles
    capsys.readouterr()  # (if the kernels were not in numba's cache)
    assert main([*argv, "--out", str(tmp_path / "run"), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "starting" in err and "compil" not in err


# ----------------------------------------------------------------------------- the registry


@pytest.fixture
def toy_algorithm():
    """A toy algorithm registered beside the paper's (SAC's settings and agent)."""
    from dataclasses import replace

    from mlac import registry

    with registry.restored():
        yield registry.register_algorithm(
            replace(registry.algorithm("sac"), name="toy", label="TOY", cost=0.5)
        )


def test_a_registered_algorithm_is_a_choice_of_the_cli_and_a_pair_of_the_bench(toy_algorithm):
    from mlac import registry
    from mlac.app.bench import registered_combinations
    from mlac.app.cli import build_parser

    args = build_parser().parse_args(["train", "--algo", "toy", "--approx", "rbf"])
    assert args.algo == "toy"
    args = build_parser().parse_args(["sensitivity", "--algo", "toy", "--approx", "llr"])
    assert args.algo == "toy"
    pairs = registered_combinations()
    assert ("toy", "rbf") in pairs and ("toy", "llr") in pairs
    assert len(pairs) == len(registry.algorithm_names()) * len(registry.approximator_names())


@pytest.mark.slow
def test_the_bench_times_a_registered_algorithm_with_its_cost_hint(toy_algorithm, capsys):
    from mlac.app import bench

    costs = bench.step_costs(warmup_episodes=1, rounds=1)
    assert costs["step/toy-rbf"] > 0 and costs["step/toy-llr"] > 0
    line = bench._hint("step/toy-rbf", costs)
    assert "x step/sac-rbf, cost hint 0.5" in line


def test_the_curve_of_a_run_in_minutes_of_simulated_time(tmp_path):
    """``--x-axis minutes``: the paper's unit (a 3 s pendulum episode is 0.05 min)."""
    from mlac import config as cfg
    from mlac.app.curve import x_axis

    out = tmp_path / "m"
    argv = ["train", "--algo", "sac", "--approx", "llr", "--episodes", "2", "--seeds", "1"]
    assert main([*argv, "--x-axis", "minutes", "--out", str(out), "--quiet"]) == 0
    assert (out / "curve.png").stat().st_size > 0
    assert x_axis(cfg.preset("sac", "llr"), "minutes") == (
        pytest.approx(0.05),
        "simulated time (minutes)",
    )
    assert main([*argv, "--x-axis", "hours", "--out", str(out)]) == 2


# ----------------------------------------------------------------------------- errors


def test_errors_are_translated_once_one_line_each(tmp_path, capsys, monkeypatch):
    base = ["train", "--algo", "sac", "--approx", "rbf", "--out", str(tmp_path / "x")]
    assert main([*base, "--seeds", "0"]) == 2  # argparse's: a usage line and the message
    assert "argument --seeds: must be an integer >= 1, got '0'" in capsys.readouterr().err
    assert main([*base, "--set", "episodes"]) == 2
    assert "argument --set: expects NAME=VALUE, got 'episodes'" in capsys.readouterr().err
    assert main([*base, "--config", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mlac: error: cannot read configuration")
    (tmp_path / "bad.toml").write_text("episodes = [1,\n")
    assert main([*base, "--config", str(tmp_path / "bad.toml")]) == 2
    err = capsys.readouterr().err
    assert "bad.toml is not valid TOML" in err and err.count("\n") == 1
    monkeypatch.setenv("MLAC_TRACEBACK", "1")
    with pytest.raises(ValueError, match="is not valid TOML"):
        main([*base, "--config", str(tmp_path / "bad.toml")])
    assert main(["--help"]) == 0


def test_the_toml_module_reads_parses_and_writes_without_numba(tmp_path):
    code = (
        "import sys\n"
        "from mlac import toml\n"
        "assert toml.value('0.3') == 0.3 and toml.value('[10, 5]') == [10, 5]\n"
        "assert toml.value('current') == 'current' and toml.value('1\\nw = 2') == '1\\nw = 2'\n"
        "text = toml.dumps({'episodes': 4, 'critic.lam': 0.5, 'agent.exploration.sigma': 1.0})\n"
        "assert toml.flat(toml.loads(text)) == {'episodes': 4, 'critic.lam': 0.5,\n"
        "                                       'agent.exploration.sigma': 1.0}\n"
        "assert toml.nested({'a.b': 1, 'a.c': 2}) == {'a': {'b': 1, 'c': 2}}\n"
        "print(sorted(m for m in sys.modules if m.startswith(('numba', 'mlac.agents'))))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == "[]", result.stderr
    from mlac import toml
    from mlac.errors import ConfigError

    with pytest.raises(ConfigError, match=r"cannot read grid file .*nothing\.toml"):
        toml.read(tmp_path / "nothing.toml", "grid file")
    (tmp_path / "bad.toml").write_text("a = \n")
    with pytest.raises(ConfigError, match=r"bad\.toml is not valid TOML: .*line 1"):
        toml.read(tmp_path / "bad.toml")
    with pytest.raises(ConfigError, match="a is a value, not a table"):
        toml.nested({"a": 1, "a.b": 2})


def test_the_demo_controller_lives_with_its_task(capsys):
    import inspect

    import mlac.app.cli as cli

    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    assert "pendulum/swingup: 100 steps of 0.030 s, return -1028.0" in out
    assert "(doing nothing scores -4934.8)" in out
    assert "1.91e-4" not in inspect.getsource(cli) and "9.81" not in inspect.getsource(cli)


@pytest.mark.slow
@pytest.mark.parametrize("command", ["sweep", "reproduce", "benchmark"])
def test_an_interrupted_command_says_what_it_kept_and_how_to_resume(
    tmp_path, monkeypatch, capsys, command
):
    """Every runner ends an interruption with one line: what is kept and the command that
    resumes (train's and tune's have their own tests); here the second experiment is
    interrupted, as SIGTERM or Ctrl-C interrupts."""
    import shlex

    calls = []
    import mlac.app.execute as execute
    from mlac.app.experiment import run_experiment

    def run(config, seed, on_episode=None, evaluation=0):
        calls.append(seed)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return run_experiment(config, seed, on_episode, evaluation)

    monkeypatch.setattr(execute, "run_experiment", run)
    out = tmp_path / "out"
    grid = tmp_path / "grid.toml"
    grid.write_text('algo = "sac"\napprox = "rbf"\n[grid]\n"critic.learning_rate" = [0.1, 0.2]\n')
    argv = {
        "sweep": ["sweep", "--grid", str(grid), "--experiments", "2", "--episodes", "2"],
        "reproduce": ["reproduce", "--tuning", "quick", "--experiments", "2", "--episodes", "2",
                      "--reference", ""],
        "benchmark": ["benchmark", "--tasks", "pendulum/swingup", "--algos", "sac-rbf",
                      "--experiments", "2", "--steps", "200"],
    }[command]  # fmt: skip
    argv += ["--workers", "1", "--quiet", "--out", str(out)]
    assert main(argv) == 130
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [
        f"mlac: interrupted by Ctrl-C; every experiment finished (1 by this call) is kept in "
        f"{out}; the same command resumes: " + shlex.join(["mlac", *argv])
    ]
