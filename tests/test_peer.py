"""The peer benchmark, ``benchmarks/peer_sac.py`` (Stable-Baselines3's SAC, the optional
``peer`` extra): its refusals without the extra and for bad input, its plan and its summary
(always), and one short experiment where the extra is installed."""

import ast
import json
import math
import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "peer_sac.py"
EXTRA = ("stable_baselines3", "torch", "gymnasium")


def script(*args: str, hide: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    """The script run in a fresh interpreter with the modules ``hide`` made unimportable
    (``sys.modules[name] = None``), as where the extra is not installed."""
    code = (
        "import runpy, sys\n"
        f"for name in {list(hide)!r}:\n"
        "    sys.modules[name] = None\n"
        f"sys.argv = [{str(SCRIPT)!r}, *{list(args)!r}]\n"
        f"runpy.run_path({str(SCRIPT)!r}, run_name='__main__')\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300
    )


@pytest.fixture(scope="module")
def peer():
    """The script as a module (its imports need no extra)."""
    return runpy.run_path(str(SCRIPT), run_name="peer_sac")


def written(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


@pytest.mark.parametrize(
    "hidden",
    [
        EXTRA,
        ("torch",),
        # the others import torch first (~4 s)
        pytest.param(("stable_baselines3",), marks=pytest.mark.slow),
        pytest.param(("gymnasium",), marks=pytest.mark.slow),
    ],
)
def test_without_the_extra_it_says_what_is_missing_and_writes_nothing(tmp_path, hidden):
    out = tmp_path / "out"
    args = ("run", "--task", "pendulum/swingup", "--seed", "0", "--steps", "300")
    result = script(*args, "--out", str(out), hide=hidden)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert all(name in lines[0] for name in hidden)
    assert 'pip install -e ".[peer]"' in lines[0]
    assert result.stdout == "" and written(out) == []


def test_the_plan_without_the_extra_is_refused_too(tmp_path):
    result = script("plan", "--out", str(tmp_path / "out"), hide=EXTRA)
    assert result.returncode == 2 and "stable_baselines3" in result.stderr
    assert written(tmp_path / "out") == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--task", "nope/swingup", "--seed", "0", "--steps", "10"), "unknown domain 'nope'"),
        (("--task", "dm_control:nope/x", "--seed", "0", "--steps", "10"), "nope"),
        (("--task", "pendulum/swingup", "--seed", "0", "--steps", "0"), "--steps"),
        (("--task", "pendulum/swingup", "--seed", "-1", "--steps", "10"), "--seed"),
    ],
)
def test_bad_input_is_one_message_exit_2_and_nothing_written(tmp_path, args, message):
    result = script("run", *args, "--out", str(tmp_path / "out"), hide=EXTRA)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr
    assert written(tmp_path / "out") == []


def test_the_plan_is_seed_major_and_skips_finished_experiments(peer, tmp_path):
    tasks = list(peer["PLAN"])
    assert peer["PLAN"] == {
        "pendulum/swingup": 60_000,
        "cartpole/swingup": 60_000,
        "dm_control:pendulum/swingup": 100_000,
        "dm_control:cartpole/swingup": 100_000,
    }
    todo, done = peer["experiments"]([0, 1], tmp_path)
    assert done == 0 and [(t, s) for t, s, _ in todo] == [(t, s) for s in (0, 1) for t in tasks]
    finished = peer["result_path"](tmp_path, "dm_control:pendulum/swingup", 1)
    assert finished == tmp_path / "dm_control-pendulum-swingup" / "seed-01.json"
    finished.parent.mkdir(parents=True)
    finished.write_text("{}")
    todo, done = peer["experiments"]([0, 1], tmp_path)
    assert done == 1 and ("dm_control:pendulum/swingup", 1, 100_000) not in todo
    assert len(todo) == 2 * len(tasks) - 1


def fake_result(task: str, seed: int, steps: int, mean: float, cpu: float) -> dict:
    return {
        "task": task,
        "seed": seed,
        "steps": steps,
        "evaluation_mean": mean,
        "cpu_seconds": {"learning": cpu, "evaluation": 6.0},
    }


def test_the_summary_is_a_markdown_row_per_task(tmp_path):
    for seed, mean in enumerate([-900.0, -1000.0, -1500.0]):
        path = tmp_path / "pendulum-swingup" / f"seed-{seed:02d}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(fake_result("pendulum/swingup", seed, 60_000, mean, 594.0)))
    path = tmp_path / "dm_control-cartpole-swingup" / "seed-00.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(fake_result("dm_control:cartpole/swingup", 0, 100_000, 800, 1e3)))
    result = script("summary", "--out", str(tmp_path), hide=EXTRA)
    assert result.returncode == 0, result.stderr
    rows = [line for line in result.stdout.splitlines() if line.startswith("| ")]
    assert rows[1] == "| pendulum/swingup | 60000 | 3 | -1133.3 | -1000.0 | 10.0 | 101.0 |"
    assert rows[2].startswith("| dm_control:cartpole/swingup | 100000 | 1 | 800.0 | 800.0 |")
    empty = script("summary", "--out", str(tmp_path / "nothing"), hide=EXTRA)
    assert empty.returncode == 1 and "no results" in empty.stderr


def test_mlac_and_envs_import_no_part_of_the_extra():
    code = (
        "import sys\nimport envs, mlac, mlac.app.tasks\n"
        f"print([m for m in sys.modules if m.split('.')[0] in {EXTRA!r}])"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert ast.literal_eval(result.stdout) == []


@pytest.mark.slow
def test_a_short_experiment_writes_its_result_and_a_second_run_skips_it(tmp_path):
    """200 steps: SB3 learns from step 100 (learning_starts), so it trains a little; ~12 s."""
    for name in EXTRA:
        pytest.importorskip(name)
    out = tmp_path / "out"
    args = ("run", "--task", "pendulum/swingup", "--seed", "0", "--steps", "200", "--out")
    first = script(*args, str(out))
    assert first.returncode == 0, first.stderr
    path = out / "pendulum-swingup" / "seed-00.json"
    assert written(out) == [path]
    result = json.loads(path.read_text())
    assert (result["task"], result["seed"], result["steps"]) == ("pendulum/swingup", 0, 200)
    assert result["algorithm"] == "sb3-sac" and result["torch_threads"] == 1
    hyper = result["hyperparameters"]
    assert (hyper["learning_starts"], hyper["batch_size"], hyper["buffer_size"]) == (
        100,
        256,
        1_000_000,
    )
    assert hyper["ent_coef"] == "auto" and hyper["train_freq"] == {"frequency": 1, "unit": "step"}
    for key in ("learning_rate", "tau", "gamma", "gradient_steps"):
        assert math.isfinite(hyper[key])
    returns = result["evaluation_returns"]
    assert len(returns) == 10 and all(math.isfinite(r) for r in returns)
    assert result["evaluation_mean"] == pytest.approx(sum(returns) / 10)
    assert len(result["learning_returns"]) == 2  # 200 steps of 100-step episodes
    assert result["learning_episode_lengths"] == [100, 100]
    assert all(math.isfinite(r) for r in result["learning_returns"])
    for key in ("cpu_seconds", "wall_seconds"):
        assert set(result[key]) == {"learning", "evaluation"}
        assert all(math.isfinite(s) and s > 0 for s in result[key].values())
    from mlac.app.tasks import evaluation_seed, task_seed

    assert (result["task_seed"], result["evaluation_seed"]) == (task_seed(0), evaluation_seed(0))
    assert set(result["versions"]) >= {
        "stable_baselines3",
        "torch",
        "gymnasium",
        "mujoco",
        "dm_control",
    }
    assert all(result["versions"][name] for name in ("stable_baselines3", "torch", "mujoco"))
    for key in ("date", "hostname", "cpu"):
        assert isinstance(result[key], str)
    assert result["date"].endswith("+00:00")
    assert "evaluation mean" in first.stdout
    before = path.stat().st_mtime_ns
    second = script(*args, str(out))
    assert second.returncode == 0 and "exists, skipped" in second.stdout
    assert path.stat().st_mtime_ns == before and written(out) == [path]
    assert os.listdir(path.parent) == [path.name]  # no temporary file left
