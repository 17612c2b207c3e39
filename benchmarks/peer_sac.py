"""A peer: Stable-Baselines3's SAC (soft actor-critic, Haarnoja et al.), with its default
hyper-parameters, on CPU, on the tasks mlac learns, as its users run it -- a side-by-side
yardstick for mlac's learners.  It needs the optional extra: ``pip install -e ".[peer]"``.

Commands::

    python benchmarks/peer_sac.py run --task NAME --seed S --steps N [--out DIR] [--force]
    python benchmarks/peer_sac.py plan [--seeds 0 1 2] [--out DIR] [--jobs 1]
    python benchmarks/peer_sac.py summary [--out DIR]

``run``: one experiment.  ``torch.set_num_threads(1)``; ``SAC("MlpPolicy", env, seed=S,
device="cpu", verbose=0)`` with SB3's defaults on ``envs.gymnasium.make(NAME, {"random":
mlac.app.tasks.task_seed(S)})`` in SB3's ``Monitor`` (which records the learning episodes'
returns), ``model.learn(total_timesteps=N)``, then the evaluation (below).  NAME is any name of
``envs.make``: ``pendulum/swingup`` (this package's), ``dm_control:cartpole/swingup``,
``mjcf:plant.xml``.  An existing result file is skipped (a message says so) unless ``--force``.

``plan``: the side-by-side plan, ``PLAN`` -- ``pendulum/swingup`` 60000 steps (the paper's
pendulum, 100-step episodes of 0.03 s), ``cartpole/swingup`` 60000 (this package's
cart-pole, its benchmark budget of 600 episodes of 100 steps), ``dm_control:pendulum/swingup``
100000 and ``dm_control:cartpole/swingup`` 100000
-- for each seed, seed-major (every task of seed 0, then of seed 1, ...: a partial plan covers
every task).  Each experiment is ``run`` in a subprocess of its own, at most ``--jobs`` at a
time; experiments whose file exists are skipped, so a plan spans sessions: a killed plan loses
only its unfinished experiments.  One line per finished experiment: task, seed, evaluation
mean, CPU minutes.

``summary``: a markdown table on stdout, one row per task and budget: the number of
experiments, the mean and the median of their evaluation means, the mean CPU minutes per
experiment (learning and evaluation) and the learning's environment steps per CPU-second.

Evaluation protocol: after learning, 10 episodes with ``model.predict(observation,
deterministic=True)`` (the policy's mean action, squashed) on a separate environment
``envs.gymnasium.make(NAME, {"random": mlac.app.tasks.evaluation_seed(S)})``: the seed stream
every mlac learner and baseline uses for its 10 evaluation episodes, so the peer starts from
the same initial states.  SB3 passes a seed to its environment's first ``reset``, which seeds
the task (``envs.gymnasium``): the script sets that seed to ``task_seed(S)``
(``model.get_env().seed``), so the learning episodes start from the states of
``task_kwargs={"random": task_seed(S)}``, as before ``reset(seed=...)`` seeded the task.

Output: one JSON file per experiment, ``DIR/<slug>/seed-SS.json`` (default DIR
``runs/benchmark/peer-sac``; slug: the name with ':' and '/' replaced by '-', e.g.
``dm_control-pendulum-swingup``; SS the seed, two digits), written atomically (a temporary file,
then ``os.replace``), holding: ``task``, ``seed``, ``steps``, ``algorithm`` ("sb3-sac"),
``policy``, ``hyperparameters`` (as the model reports them: learning_rate, buffer_size,
learning_starts, batch_size, tau, gamma, train_freq, gradient_steps, ent_coef, and
target_entropy, target_update_interval, net_arch), ``task_seed`` and ``evaluation_seed``,
``evaluation_returns`` (10) and ``evaluation_mean``, ``learning_returns`` and
``learning_episode_lengths`` (the completed learning episodes), ``cpu_seconds`` and
``wall_seconds`` (each ``{"learning": ..., "evaluation": ...}``; CPU: ``time.process_time``),
``torch_threads``, ``versions`` (python, stable_baselines3, torch, gymnasium, mujoco,
dm_control, numpy), ``date`` (UTC, ISO 8601), ``hostname`` and ``cpu``.

``main`` sets ``MUJOCO_GL=disable`` before ``envs`` is imported: the script renders nothing,
and Mesa's EGL or OSMesa loads an LLVM that crashes the import of Triton, which torch's
optimizers import (a segmentation fault where a CUDA build of torch has Triton).  A program
that imports ``envs`` itself before torch's optimizers needs the same.

Exit status: 0; 1 when a plan's experiment failed or there is nothing to summarize; 2 for a
missing extra or a bad argument (one message on stderr, nothing written).
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

#: The side-by-side plan: task -> environment steps of learning (the benchmark's budgets:
#: this package's tasks 600 episodes of 100 steps, the suite's 100,000).
PLAN = {
    "pendulum/swingup": 60_000,
    "cartpole/swingup": 60_000,
    "dm_control:pendulum/swingup": 100_000,
    "dm_control:cartpole/swingup": 100_000,
}
DEFAULT_OUT = Path("runs/benchmark/peer-sac")
EVALUATION_EPISODES = 10
ALGORITHM = "sb3-sac"
#: The extra's modules, in import order.
EXTRA = ("stable_baselines3", "torch", "gymnasium")
INSTALL = 'pip install -e ".[peer]"'
PROG = "peer_sac.py"


class Refusal(Exception):
    """A bad argument or a missing extra: one message, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit status 2)."""

    def error(self, message: str):
        raise Refusal(f"{self.prog}: {message} (see --help)")


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def natural_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def slug(name: str) -> str:
    """The folder of a task's results: its name with ':' and '/' replaced by '-'."""
    return name.replace(":", "-").replace("/", "-")


def result_path(out: Path, task: str, seed: int) -> Path:
    return Path(out) / slug(task) / f"seed-{seed:02d}.json"


def missing_extra() -> list[str]:
    """The modules of the extra that do not import."""
    missing = []
    for module in EXTRA:
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(module)
    return missing


def require_extra() -> None:
    missing = missing_extra()
    if missing:
        raise Refusal(
            f"{PROG}: the optional 'peer' extra is missing ({', '.join(missing)} cannot be "
            f"imported); install it with: {INSTALL}"
        )


def check_task(name: str) -> None:
    """Builds the dm_env environment once: a bad name is ``envs.make``'s message."""
    import envs

    try:
        envs.make(name)
    except (ValueError, TypeError, FileNotFoundError) as e:
        raise Refusal(f"{PROG}: --task {name}: {e}") from None


def versions() -> dict[str, str | None]:
    from importlib import metadata

    found: dict[str, str | None] = {"python": platform.python_version()}
    for key, distribution in (
        ("stable_baselines3", "stable-baselines3"),
        ("torch", "torch"),
        ("gymnasium", "gymnasium"),
        ("mujoco", "mujoco"),
        ("dm_control", "dm-control"),
        ("numpy", "numpy"),
    ):
        try:
            found[key] = metadata.version(distribution)
        except metadata.PackageNotFoundError:
            found[key] = None
    return found


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def hyperparameters(model) -> dict:
    """SB3's hyper-parameters as the model reports them (its defaults here)."""
    rate = model.learning_rate
    train_freq = model.train_freq
    return {
        "learning_rate": float(rate) if not callable(rate) else repr(rate),
        "buffer_size": int(model.buffer_size),
        "learning_starts": int(model.learning_starts),
        "batch_size": int(model.batch_size),
        "tau": float(model.tau),
        "gamma": float(model.gamma),
        "train_freq": {"frequency": int(train_freq.frequency), "unit": train_freq.unit.value},
        "gradient_steps": int(model.gradient_steps),
        "ent_coef": model.ent_coef if isinstance(model.ent_coef, str) else float(model.ent_coef),
        "target_entropy": float(model.target_entropy),
        "target_update_interval": int(model.target_update_interval),
        "net_arch": list(model.actor.net_arch),
    }


def evaluate(model, env, episodes: int = EVALUATION_EPISODES) -> list[float]:
    """The returns of ``episodes`` episodes of the deterministic policy."""
    returns = []
    for _ in range(episodes):
        observation, _ = env.reset()
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return returns


def write_atomically(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f, indent=2)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def experiment(task: str, seed: int, steps: int) -> dict:
    """Learns and evaluates (the module's docstring): the result file's content."""
    import torch

    torch.set_num_threads(1)
    from stable_baselines3 import SAC
    from stable_baselines3.common.monitor import Monitor

    from envs import gymnasium as view
    from mlac.app.tasks import evaluation_seed, task_seed

    env = Monitor(view.make(task, {"random": task_seed(seed)}))
    evaluation_env = view.make(task, {"random": evaluation_seed(seed)})
    model = SAC("MlpPolicy", env, seed=seed, device="cpu", verbose=0)
    # SB3 gives its seed to the first reset, which seeds the task (envs.gymnasium): give it
    # the task's seed, so the learning starts where mlac's learners start
    model.get_env().seed(task_seed(seed))
    cpu, wall = time.process_time(), time.perf_counter()
    model.learn(total_timesteps=steps)
    learning_cpu, learning_wall = time.process_time() - cpu, time.perf_counter() - wall
    cpu, wall = time.process_time(), time.perf_counter()
    returns = evaluate(model, evaluation_env)
    evaluation_cpu, evaluation_wall = time.process_time() - cpu, time.perf_counter() - wall
    return {
        "task": task,
        "seed": seed,
        "steps": steps,
        "algorithm": ALGORITHM,
        "policy": "MlpPolicy",
        "hyperparameters": hyperparameters(model),
        "task_seed": task_seed(seed),
        "evaluation_seed": evaluation_seed(seed),
        "evaluation_returns": returns,
        "evaluation_mean": statistics.fmean(returns),
        "learning_returns": [float(r) for r in env.get_episode_rewards()],
        "learning_episode_lengths": [int(n) for n in env.get_episode_lengths()],
        "cpu_seconds": {"learning": learning_cpu, "evaluation": evaluation_cpu},
        "wall_seconds": {"learning": learning_wall, "evaluation": evaluation_wall},
        "torch_threads": torch.get_num_threads(),
        "versions": versions(),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "hostname": platform.node(),
        "cpu": cpu_model(),
    }


def cpu_minutes(result: dict) -> float:
    return sum(result["cpu_seconds"].values()) / 60


def finished_line(result: dict) -> str:
    return (
        f"{result['task']} seed {result['seed']}: evaluation mean "
        f"{result['evaluation_mean']:.1f}, {cpu_minutes(result):.1f} CPU min"
    )


def command_run(args) -> int:
    check_task(args.task)
    require_extra()
    path = result_path(args.out, args.task, args.seed)
    if path.exists() and not args.force:
        print(f"{path} exists, skipped (--force to run it again)")
        return 0
    result = experiment(args.task, args.seed, args.steps)
    write_atomically(path, result)
    print(f"{finished_line(result)} -> {path}")
    return 0


def experiments(seeds: list[int], out: Path) -> tuple[list[tuple[str, int, int]], int]:
    """The plan's experiments without a result file, seed-major: (task, seed, steps); and
    how many have one."""
    todo, done = [], 0
    for seed in seeds:
        for task, steps in PLAN.items():
            if result_path(out, task, seed).exists():
                done += 1
            else:
                todo.append((task, seed, steps))
    return todo, done


def run_subprocess(task: str, seed: int, steps: int, out: Path) -> subprocess.CompletedProcess:
    command = [sys.executable, str(Path(__file__).resolve()), "run", "--task", task]
    command += ["--seed", str(seed), "--steps", str(steps), "--out", str(out)]
    return subprocess.run(command, capture_output=True, text=True)


def command_plan(args) -> int:
    require_extra()
    todo, done = experiments(args.seeds, args.out)
    print(
        f"{len(todo) + done} experiments ({len(PLAN)} tasks x {len(args.seeds)} seeds): "
        f"{done} done, {len(todo)} to run, {args.jobs} at a time, into {args.out}",
        flush=True,
    )
    failed = 0
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(run_subprocess, *job, args.out): job for job in todo}
        for future in as_completed(futures):
            task, seed, _ = futures[future]
            completed = future.result()
            path = result_path(args.out, task, seed)
            if completed.returncode == 0 and path.exists():
                print(finished_line(json.loads(path.read_text())), flush=True)
            else:
                failed += 1
                tail = (completed.stderr or completed.stdout).strip().splitlines()[-1:]
                reason = tail[0] if tail else "no output"
                print(f"{task} seed {seed}: FAILED (exit {completed.returncode}): {reason}")
    return 1 if failed else 0


def load_results(out: Path) -> list[dict]:
    results = []
    for path in sorted(Path(out).glob("*/seed-*.json")):
        try:
            results.append(json.loads(path.read_text()))
        except (OSError, ValueError) as e:
            print(f"{path}: unreadable, left out ({e})", file=sys.stderr)
    return results


def summary_table(results: list[dict]) -> str:
    """The markdown table of ``summary``: one row per (task, steps)."""
    groups: dict[tuple[str, int], list[dict]] = {}
    for result in results:
        groups.setdefault((result["task"], int(result["steps"])), []).append(result)
    order = {task: i for i, task in enumerate(PLAN)}
    lines = [
        "| task | steps | n | evaluation mean: mean | median | CPU min / experiment "
        "| env steps / CPU s |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for (task, steps), group in sorted(
        groups.items(), key=lambda item: (order.get(item[0][0], len(order)), item[0])
    ):
        means = [r["evaluation_mean"] for r in group]
        learning_cpu = statistics.fmean(r["cpu_seconds"]["learning"] for r in group)
        rate = steps / learning_cpu if learning_cpu > 0 else math.nan
        lines.append(
            f"| {task} | {steps} | {len(group)} | {statistics.fmean(means):.1f} "
            f"| {statistics.median(means):.1f} "
            f"| {statistics.fmean(cpu_minutes(r) for r in group):.1f} | {rate:.1f} |"
        )
    return "\n".join(lines)


def command_summary(args) -> int:
    results = load_results(args.out)
    if not results:
        print(f"{PROG}: no results in {args.out}", file=sys.stderr)
        return 1
    print(f"SB3 SAC (default hyper-parameters, CPU, 1 thread), results in {args.out}\n")
    print(summary_table(results))
    print(
        "\nCPU min: learning and evaluation; env steps / CPU s: the learning's steps over "
        "its CPU seconds."
    )
    return 0


def parser() -> Parser:
    main = Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    commands = main.add_subparsers(dest="command", required=True, parser_class=Parser)
    run = commands.add_parser("run", help="one experiment")
    run.add_argument("--task", required=True, help="an envs.make name, e.g. pendulum/swingup")
    run.add_argument("--seed", type=natural_int, required=True)
    run.add_argument("--steps", type=positive_int, required=True, help="environment steps")
    run.add_argument("--out", type=Path, default=DEFAULT_OUT)
    run.add_argument("--force", action="store_true", help="run again over an existing file")
    plan = commands.add_parser("plan", help="the side-by-side plan, one subprocess each")
    plan.add_argument("--seeds", type=natural_int, nargs="+", default=[0, 1, 2])
    plan.add_argument("--out", type=Path, default=DEFAULT_OUT)
    plan.add_argument("--jobs", type=positive_int, default=1)
    summary = commands.add_parser("summary", help="a markdown table of the results")
    summary.add_argument("--out", type=Path, default=DEFAULT_OUT)
    return main


def main(argv: list[str] | None = None) -> int:
    os.environ["MUJOCO_GL"] = "disable"  # before envs imports dm_control (the docstring)
    try:
        args = parser().parse_args(argv)
        command = {"run": command_run, "plan": command_plan, "summary": command_summary}
        return command[args.command](args)
    except Refusal as e:
        print(e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
