"""The optimum yardstick: the cached best return of the swing-up, replayed and recomputed."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import envs
from mlac.app import optimum

ROOT = Path(__file__).resolve().parents[2]
ZERO_RETURN = 100 * -5 * math.pi**2  # doing nothing: hanging down for 100 steps, -4934.8
BEST_STUDY_FINAL = -839.0  # about the best mean final greedy return in runs/paper/metrics.csv


@pytest.fixture(scope="module")
def cached() -> optimum.Optimum:
    result = optimum.load_optimum("pendulum/swingup")
    assert result is not None, "mlac/app/optimum.json holds no pendulum/swingup entry"
    return result


def test_cached_inputs_replay_to_the_cached_return(cached):
    env = envs.make("pendulum/swingup")
    env.reset()
    total = sum(env.step(np.array([u])).reward for u in cached.inputs)
    assert abs(total - cached.episode_return) <= 1e-9
    assert optimum.optimum_return() == cached.episode_return
    # the fast model agrees with MuJoCo on the return
    assert abs(cached.model_return - cached.episode_return) < 1e-6


def test_cached_optimum_is_sane(cached):
    assert cached.env == "pendulum/swingup"
    assert len(cached.inputs) == 100
    assert all(-3.0 <= u <= 3.0 for u in cached.inputs)
    assert cached.episode_return > ZERO_RETURN
    assert cached.episode_return > BEST_STUDY_FINAL
    assert cached.episode_return >= cached.dp_return
    assert cached.refinement_gain >= 0
    assert cached.max_velocity < cached.omega_bound  # the trajectory stays inside the grid


def test_optimum_beats_the_committed_study(cached):
    metrics = ROOT / "runs" / "paper" / "metrics.csv"
    if not metrics.is_file():
        pytest.skip("runs/paper/metrics.csv is absent")
    with metrics.open() as f:
        best = max(float(row["final_mean_ci_high"]) for row in csv.DictReader(f))
    assert cached.episode_return > best


def test_coarse_grid_reaches_the_cached_optimum(cached):
    # A coarse DP (60 x 61 states, 21 inputs; its rollout alone is ~1.5 worse) lands in the
    # same basin, and the refinement reaches the cached return within 1e-5 (in practice
    # 1e-11), never above it by more than the optimiser's tolerance.
    coarse = optimum.compute_optimum(n_theta=60, n_omega=61, n_inputs=21, n_policy_inputs=121)
    assert coarse.dp_return <= coarse.episode_return
    assert coarse.episode_return <= cached.episode_return + 1e-9
    assert abs(coarse.episode_return - cached.episode_return) < 1e-5
    assert abs(optimum.replay_return(coarse.inputs) - coarse.episode_return) <= 1e-9


def test_model_gradient_matches_finite_differences():
    env = optimum._make("pendulum/swingup")
    plant = optimum._plant(env)
    us = np.random.default_rng(0).uniform(-2.5, 2.5, 100)
    total, grad, _ = optimum._model_return(plant, us)
    assert abs(total - optimum.replay_return(us)) < 1e-9
    eps = 1e-6
    for k in (0, 17, 60, 99):
        e = np.zeros(100)
        e[k] = eps
        fd = (optimum._model_return(plant, us + e)[0] - optimum._model_return(plant, us - e)[0]) / (
            2 * eps
        )
        assert abs(fd - grad[k]) < 1e-5 * max(1.0, abs(grad[k]))


def test_cache_round_trip(tmp_path, cached):
    path = optimum.write_cache(cached, tmp_path / "optimum.json")
    assert optimum.load_optimum("pendulum/swingup", path) == cached
    assert optimum.load_optimum("pendulum/swingup", tmp_path / "missing.json") is None


@pytest.mark.parametrize("name", ["pendulum/balance", "cartpole/swingup", "nonsense"])
def test_unsupported_env_is_refused(name):
    with pytest.raises(ValueError, match="supported: pendulum/swingup"):
        optimum.compute_optimum(name)
    with pytest.raises(ValueError, match="supported: pendulum/swingup"):
        optimum.load_optimum(name)


def test_the_cli_prints_the_cached_optimum(capsys):
    from mlac.app.cli import main

    assert main(["optimum"]) == 0
    cached = optimum.load_optimum()
    assert f"optimal return {cached.episode_return:.4f}" in capsys.readouterr().out
    assert main(["optimum", "--env", "pendulum/balance"]) == 2
