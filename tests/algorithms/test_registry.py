"""The registry: a new algorithm and a new approximator, one folder and one line each, run
through the configuration, the reference episode, ``mlac train`` and ``mlac bench``."""

from __future__ import annotations

import csv
import importlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mlac import config as cfg
from mlac import registry
from mlac.agents import make_agent, make_approximators
from mlac.app.experiment import make_environment, task_info
from mlac.errors import ConfigError
from mlac.loop import EnvironmentLoop
from mlac.reference.episode import run_episode

PLUGINS = Path(__file__).resolve().parents[1] / "plugins"


@pytest.fixture
def toys(monkeypatch):
    """Registers the toy algorithm and approximator of ``tests/plugins`` for one test: the
    plug-in module ``toy_plugins`` holds the one registry line of each."""
    monkeypatch.syspath_prepend(str(PLUGINS))
    monkeypatch.delitem(sys.modules, "toy_plugins", raising=False)
    with registry.restored():
        importlib.import_module("toy_plugins")
        yield


def test_the_builtins_are_registered():
    assert registry.algorithm_names() == ("sac", "mlac", "rmac", "switch")
    assert registry.approximator_names() == ("rbf", "llr")
    assert cfg.ALGORITHMS == registry.algorithm_names()
    with pytest.raises(ConfigError, match="unknown algo 'ppo'; allowed: sac, mlac, rmac, switch"):
        registry.algorithm("ppo")


def test_a_registered_algorithm_and_approximator_are_configurations(toys):
    assert "sign-sac" in cfg.ALGORITHMS and "affine" in cfg.APPROXIMATORS
    config = cfg.preset("sign-sac", "affine")  # no Table I row: the defaults
    assert config.roles == ("critic", "actor") and config.critic.kind == "affine"
    assert config.agent.actor_error == "sign"
    changed = cfg.from_dict({"actor": {"kind": "llr"}, "agent": {"actor_error": "delta"}}, config)
    assert changed.actor.kind == "llr" and changed.agent.actor_error == "delta"
    assert cfg.from_dict(cfg.to_dict(changed)) == changed
    with pytest.raises(ConfigError, match="Sign-SAC has no process"):
        cfg.set_field(config, "process.learning_rate", 0.1)
    with pytest.raises(ConfigError, match=r"critic\.learning_rate must be >= 0"):
        cfg.set_field(config, "critic.learning_rate", -1.0)


@pytest.mark.slow
@pytest.mark.parametrize("approx", ["llr", "affine"])
def test_the_toy_agent_matches_its_reference_step(toys, approx):
    """The reference episode dispatches through the registry to the new algorithm's step."""
    config = cfg.set_field(cfg.preset("sign-sac", approx), "episodes", 3)
    env_fast, env_reference = make_environment(config, 4), make_environment(config, 4)
    task = task_info(env_fast)
    agent = make_agent(config, task, np.random.default_rng(4))
    functions = make_approximators(config, task, "reference")
    rng = np.random.default_rng(4)
    loop = EnvironmentLoop(env_fast, agent)
    for episode in range(3):
        fast = loop.run_episode(greedy=episode == 2).episode_return
        reference = run_episode(
            "sign-sac", config.agent, task, functions, env_reference, rng, episode < 2, episode
        )
        assert reference == pytest.approx(fast, rel=1e-9)


@pytest.mark.slow
def test_the_toys_train_through_mlac_train_and_appear_in_mlac_bench(toys, tmp_path, capsys):
    from mlac.app.cli import main

    out = tmp_path / "run"
    argv = ["train", "--algo", "sign-sac", "--approx", "affine", "--episodes", "3"]
    assert main([*argv, "--seeds", "2", "--workers", "1", "--out", str(out), "--quiet"]) == 0
    with open(out / "returns.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 3 and all(np.isfinite(float(r["return"])) for r in rows)
    capsys.readouterr()
    assert main(["bench", "--quick"]) == 0
    printed = capsys.readouterr().out
    assert "sign-sac" in printed.lower() and "affine" in printed.lower()


@pytest.mark.dask
def test_a_plugin_named_in_mlac_plugins_runs_on_dask_workers(tmp_path):
    """Worker processes register the plug-ins too (``MLAC_PLUGINS``): two seeds on a local
    cluster of two workers give the in-process results."""
    env = {**os.environ, "MLAC_PLUGINS": "toy_plugins", "PYTHONPATH": str(PLUGINS)}
    argv = [sys.executable, "-m", "mlac.app.cli", "train", "--algo", "sign-sac"]
    argv += ["--approx", "affine", "--episodes", "2", "--seeds", "2", "--quiet"]
    for workers in ("1", "2"):
        out = tmp_path / workers
        run = subprocess.run([*argv, "--workers", workers, "--out", str(out)], env=env,
                             capture_output=True, text=True, timeout=300)  # fmt: skip
        assert run.returncode == 0, run.stderr
    assert (tmp_path / "1" / "returns.csv").read_text() == (
        tmp_path / "2" / "returns.csv"
    ).read_text()
