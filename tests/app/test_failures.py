"""Failures are results: a diverged experiment is written, counted and reported; any other
error stops the study at once with its message, keeping what was written."""

from __future__ import annotations

import numpy as np
import pytest

import mlac.app.execute as execute
import mlac.app.reproduce as reproduce
from mlac.app.experiment import run_experiment
from mlac.app.results import read_experiment
from mlac.errors import ConfigError
from mlac.loop import EnvironmentLoop


def failing_in(monkeypatch, seed: int, episode: int, error: Exception) -> None:
    """Makes ``reproduce``'s experiments of ``seed`` raise ``error`` after ``episode``."""

    def experiment(config, s, on_episode=None, evaluation=0):
        def hook(result):
            if on_episode:
                on_episode(result)
            if s == seed and result.episode == episode:
                raise error

        return run_experiment(config, s, hook)

    monkeypatch.setattr(execute, "run_experiment", experiment)


def test_run_experiment_keeps_a_divergence_as_its_result(monkeypatch):
    from mlac import config as cfg
    from mlac.errors import DivergenceError

    config = cfg.set_field(cfg.preset("sac", "rbf"), "episodes", 4)
    real = EnvironmentLoop.run_episode

    def run_episode(self, greedy=False, learn=True):
        if self.episodes_done == 2:
            raise DivergenceError("the critic diverged: V(x_k) = inf")
        return real(self, greedy, learn)

    monkeypatch.setattr(EnvironmentLoop, "run_episode", run_episode)
    result = run_experiment(config, 0)
    assert result.returns.shape == (2,) and result.final_state is None
    assert "diverged in episode 3: DivergenceError: the critic diverged" in result.error


@pytest.mark.parametrize("error", [ValueError("a programming error"), KeyError("x")])
def test_run_experiment_does_not_swallow_other_errors(monkeypatch, error):
    from mlac import config as cfg

    def run_episode(self, greedy=False, learn=True):
        raise error

    monkeypatch.setattr(EnvironmentLoop, "run_episode", run_episode)
    with pytest.raises(type(error)):
        run_experiment(cfg.set_field(cfg.preset("sac", "rbf"), "episodes", 2), 0)


@pytest.mark.slow
def test_a_diverged_seed_is_counted_and_its_configuration_still_reported(tmp_path, monkeypatch):
    from mlac.errors import DivergenceError

    failing_in(monkeypatch, seed=1, episode=1, error=DivergenceError("the TD error became nan"))
    out = tmp_path / "study"
    result = reproduce.run_study(out, ["quick"], 2, 3, workers=1, progress=False)
    assert len(result.returns) == 6  # every configuration, the diverged seeds' too
    for name, returns in result.returns.items():
        assert returns.shape == (2, 3)
        assert np.isfinite(returns[0]).all()
        assert np.isfinite(returns[1, :2]).all() and np.isnan(returns[1, 2])
        assert list(result.errors[name]) == [1]
        assert "diverged in episode 3" in result.errors[name][1]
    digest = reproduce.config_hash(reproduce.study_configs(["quick"], 3)["quick_sac_rbf"])
    values, _, error = read_experiment(out / "quick_sac_rbf" / "seed-01.npz", 3, digest)
    assert values.size == 2 and "the TD error became nan" in error
    # a resumed study keeps the diverged experiments as results: nothing is run again
    monkeypatch.undo()
    again = reproduce.run_study(out, ["quick"], 2, 3, workers=1, progress=False)
    assert again.ran == 0 and again.errors == result.errors
    from mlac.app.report import write_report

    report = write_report(out, again.returns, errors=again.errors).read_text()
    assert "the TD error became nan" in report


def test_a_configuration_error_stops_the_study_at_once(tmp_path, monkeypatch):
    failing_in(monkeypatch, seed=0, episode=0, error=ConfigError("agent.x must be 'y'"))
    out = tmp_path / "study"
    with pytest.raises(ConfigError, match=r"agent\.x must be 'y'"):
        reproduce.run_study(out, ["quick"], 2, 2, workers=1, progress=False)
    assert not list(out.glob("*/seed-*.npz"))  # the first job failed: nothing else ran


@pytest.mark.dask
def test_an_error_in_a_worker_process_stops_the_study(tmp_path, monkeypatch):
    """Through Dask: a cluster of threads here, so that the failure patched in reaches its
    workers (the error travels as from worker processes)."""
    from distributed import LocalCluster

    failing_in(monkeypatch, seed=1, episode=0, error=ConfigError("bad value"))
    out = tmp_path / "study"
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        with pytest.raises(ConfigError, match="bad value"):
            reproduce.run_study(
                out, ["quick"], 2, 2, progress=False, scheduler=cluster.scheduler_address
            )


def test_a_non_finite_approximator_input_is_a_divergence(monkeypatch):
    """Approximators refuse non-finite values with ``NonFiniteError``: a divergence inside an
    experiment (e.g. an MLAC prediction that blew up), a ``ValueError`` for a direct caller."""
    from mlac import config as cfg
    from mlac.approximators import RBF
    from mlac.errors import NonFiniteError

    critic = RBF((3, 3), (-1, -1), (1, 1), learning_rate=0.1)
    with pytest.raises(ValueError, match="must be finite"):
        critic.value(np.array([np.nan, 0.0]))

    def run_episode(self, greedy=False, learn=True):
        critic.value(np.array([np.inf, 0.0]))

    monkeypatch.setattr(EnvironmentLoop, "run_episode", run_episode)
    result = run_experiment(cfg.set_field(cfg.preset("mlac", "rbf"), "episodes", 2), 0)
    assert f"diverged in episode 1: {NonFiniteError.__name__}" in result.error


def test_train_keeps_the_finished_seeds_when_one_fails(tmp_path, monkeypatch):
    import mlac.app.train as train_module
    from mlac import config as cfg

    def experiment(config, seed, on_episode=None, evaluation=0):
        if seed == 1:
            raise KeyError("a programming error")
        return run_experiment(config, seed, on_episode)

    monkeypatch.setattr(execute, "run_experiment", experiment)
    config = cfg.set_field(cfg.preset("sac", "rbf"), "episodes", 2)
    with pytest.raises(KeyError):
        train_module.train(config, [0, 1], tmp_path, workers=1, progress=False)
    rows = (tmp_path / "returns.csv").read_text().splitlines()
    assert rows[0] == "seed,episode,return" and [r.split(",")[0] for r in rows[1:]] == ["0", "0"]
