"""The ``mlac`` command: train smoke runs, determinism across workers, bench, bad input."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from mlac.app.cli import main


def read_returns(folder):
    with open(folder / "returns.csv") as f:
        rows = list(csv.DictReader(f))
    return {(int(r["seed"]), int(r["episode"])): float(r["return"]) for r in rows}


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


def test_results_do_not_depend_on_workers(tmp_path):
    common = ["train", "--algo", "mlac", "--approx", "llr", "--episodes", "2", "--seeds", "2"]
    assert main([*common, "--out", str(tmp_path / "w1"), "--workers", "1", "--quiet"]) == 0
    assert main([*common, "--out", str(tmp_path / "w2"), "--workers", "2", "--quiet"]) == 0
    assert read_returns(tmp_path / "w1") == read_returns(tmp_path / "w2")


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

    def flaky(config, seed, on_episode=None):
        if seed == 1:
            config.critic.learning_rate = 1e300
        return run_experiment(config, seed, on_episode)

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


def test_bench_names(capsys):
    from mlac.app.bench import approximator_costs, step_costs

    costs = approximator_costs(quick=True)
    costs.update(step_costs(warmup_episodes=1, rounds=1))
    names = ["llr/query", "llr/update", "rbf/value_grad", "step/env"]
    names += [f"step/{a}-{b}" for a in ("sac", "mlac", "rmac") for b in ("rbf", "llr")]
    for name in names:
        assert np.isfinite(costs[name]) and costs[name] > 0, name
    assert costs["step/mlac-llr"] > costs["step/env"]
    assert costs["llr5/query/N=20000"] > costs["llr5/query/N=2000"] > 0
    cartpole = step_costs(warmup_episodes=1, rounds=1, env="cartpole/swingup")
    assert set(cartpole) == {
        "step/cartpole/swingup/env",
        "step/cartpole/swingup/mlac-llr",
        "step/cartpole/swingup/sac-llr",
    }
