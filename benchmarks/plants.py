"""The table and figures of ``runs/plants/``: learning on other plants, against baselines.

    python benchmarks/plants.py [--runs runs/plants]

For each environment folder (written by ``runs/plants/run.sh``) and each run in it: the
final greedy return (mean with its 95 % bootstrap interval, and the median), the learning
episodes until the mean over seeds of a 10-episode moving average first reaches the stated
level, the zero-action and random-action baselines measured by the same code (the
experiment's environment of each seed, ``mlac.app.baselines``), and the final return's
margin over each baseline with the 95 % bootstrap interval of the difference (two samples,
10,000 resamples).  On the cart-pole swing-up it also replays each seed's greedy episode
and counts the seeds that hold the pole within 0.2 rad of upright for the last second.
Writes ``<folder>/curves.png`` and ``TABLE.md`` in ``--runs``; five seeds decide little,
which the table says.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy import stats

from mlac.app.baselines import baseline_returns
from mlac.app.experiment import replay_final_episode
from mlac.app.plots import learning_curve
from mlac.config import from_dict

#: Environment folder -> (environment name, the level "episodes to" counts to, its meaning).
LEVELS = {
    "cartpole-swingup": ("cartpole/swingup", -1500.0, "swung up most of the way"),
    "dm_control-cartpole-balance": ("dm_control:cartpole/balance", 769.0, "doing nothing"),
    "dm_control-pendulum-swingup": ("dm_control:pendulum/swingup", 100.0, "up for 1 s"),
}
RANDOM_EPISODES = 4  # random-action episodes per seed
HOLD_ANGLE, HOLD_SECONDS = 0.2, 1.0


def read_returns(run: Path) -> np.ndarray:
    rows = defaultdict(list)
    with open(run / "returns.csv") as f:
        for row in csv.DictReader(f):
            rows[int(row["seed"])].append(float(row["return"]))
    return np.array([rows[s] for s in sorted(rows)])


def interval(a: np.ndarray, b: np.ndarray | None = None) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of mean(a) (or of mean(a) - mean(b))."""
    samples = (a,) if b is None else (a, b)

    def statistic(*xs, axis=-1):
        return xs[0].mean(axis=axis) - (xs[1].mean(axis=axis) if len(xs) > 1 else 0.0)

    result = stats.bootstrap(
        samples, statistic, n_resamples=10_000, method="percentile",
        rng=np.random.default_rng(0),
    )  # fmt: skip
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def episodes_to(returns: np.ndarray, level: float) -> str:
    learning = returns[:, :-1]  # the greedy final episode is reported on its own
    window = 10
    moving = np.convolve(learning.mean(axis=0), np.ones(window) / window, mode="valid")
    reached = np.nonzero(moving >= level)[0]
    return str(int(reached[0]) + window) if reached.size else "not reached"


def holds(run: Path) -> tuple[int, int]:
    """Seeds whose greedy episode holds the pole near upright for the last second (replayed
    from the agent files ``run.sh`` writes; they are not committed).

    Raises:
      SystemExit: When the run folder holds no agent files.
    """
    if not any(run.glob("agent-seed*.npz")):
        raise SystemExit(f"{run} holds no agent files (not committed): run runs/plants/run.sh")
    held = total = 0
    for path in sorted(run.glob("agent-seed*.npz")):
        angles: list[float] = []

        def record(_agent, _action, timestep, angles=angles):
            angles.append(abs(float(timestep.observation["angle"][0])))

        _, _, environment = replay_final_episode(path, step_hooks=[record])
        last = round(HOLD_SECONDS / environment.control_timestep())
        held += max(angles[-last:]) < HOLD_ANGLE
        total += 1
    return held, total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", default="runs/plants")
    args = parser.parse_args()
    root = Path(args.runs)
    lines = [
        "| environment | agent | seeds × episodes | final greedy return: mean [95 % CI], median "
        "| episodes to level | doing nothing | random actions | margin over doing nothing "
        "[95 % CI] | margin over random [95 % CI] | target |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for folder, (env, level, meaning) in LEVELS.items():
        runs = sorted(p for p in (root / folder).glob("*-llr*") if (p / "returns.csv").is_file())
        if not runs:
            continue
        curves, baselines = {}, None
        for run in runs:
            returns = read_returns(run)
            config = from_dict(json.loads((run / "config.json").read_text())["config"])
            seeds = json.loads((run / "config.json").read_text())["seeds"]
            if baselines is None:
                zero = baseline_returns(config, "zero", seeds).ravel()
                random = baseline_returns(config, "random", seeds, RANDOM_EPISODES).ravel()
                baselines = (zero, random)
            zero, random = baselines
            final = returns[:, -1]
            lo, hi = interval(final)
            dz, dr = interval(final, zero), interval(final, random)
            name = run.name.upper()
            curves[name] = returns
            if folder == "cartpole-swingup" and run.name.startswith("mlac-llr"):
                held, total = holds(run)
                target = f"holds in {held} of {total} (target: 4 of 5): " + (
                    "reached" if held >= 4 else "**not reached**"
                )
            else:
                beats = dz[0] > 0 and dr[0] > 0
                target = "beats both: " + ("reached" if beats else "**not reached**")
                if folder == "cartpole-swingup":
                    held, total = holds(run)
                    target = f"holds in {held} of {total}"
            lines.append(
                f"| `{env}` | {name} | {returns.shape[0]} × {returns.shape[1]} | "
                f"{final.mean():.1f} [{lo:.1f}, {hi:.1f}], {np.median(final):.1f} | "
                f"{episodes_to(returns, level)} (level {level:g}: {meaning}) | "
                f"{zero.mean():.1f} | {random.mean():.1f} | "
                f"{final.mean() - zero.mean():+.1f} [{dz[0]:+.1f}, {dz[1]:+.1f}] | "
                f"{final.mean() - random.mean():+.1f} [{dr[0]:+.1f}, {dr[1]:+.1f}] | {target} |"
            )
        zero, random = baselines
        learning_curve(
            curves,
            root / folder / "curves.png",
            title=f"{env}: mean and 95 % bootstrap band over seeds",
            yardsticks={
                f"doing nothing ({zero.mean():.1f})": float(zero.mean()),
                f"random actions ({random.mean():.1f})": float(random.mean()),
            },
        )
    table = "\n".join(lines)
    (root / "TABLE.md").write_text(table + "\n")
    print(table)


if __name__ == "__main__":
    main()
