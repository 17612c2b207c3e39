"""The learning-quality benchmark: 30 seeds x 600 episodes of each Table I configuration.

Usage: python benchmarks/quality.py [--seeds 30] [--episodes 600] [--out runs/quality]
       [--only mlac-llr-best ...] [--set NAME=VALUE ...] [--workers N] [--scheduler ADDRESS]

Prints, per configuration, the study's metrics (``mlac.app.analysis.metrics``, the same
functions as ``mlac reproduce``'s report): the experiments finished, diverged and failed
(diverged, or a last-50 mean below the task's failure level), and for the first 50 learning
episodes, the last 50 learning episodes before the greedy final one, and the greedy final
episode: the mean, median and IQM over the finished seeds, each with its 95 % BCa bootstrap
interval (``scipy.stats.bootstrap``, 10,000 resamples); the first learning episode at which
the mean curve reaches the task's success level; and the gap of the final greedy mean to the
task's optimum where it is known.  The failure and success levels and the optimum are the
task's yardsticks (``mlac.app.yardsticks``; the swing-up: -1500, -1000 and J*).  It writes
them to ``<out>/summary.json``.  There are no pass/fail bars: the earlier 10-seed bars were
miscalibrated and were retired (issue 13); compare configurations, or a ``--set`` change
against the defaults, by their intervals.  ``--set`` changes a field of
every configuration that has it (e.g. ``--set agent.update_order='"code"'``).  All 12
configurations at 30 seeds take about 30 minutes on 2 cores.  The seeds run on the execution
layer of ``mlac train`` (``mlac.app.execute``): a local Dask cluster, or ``--scheduler``'s.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac.app import analysis, paper
from mlac.app import yardsticks as ys
from mlac.app.train import train
from mlac.toml import value as toml_value


def padded(returns: dict[int, np.ndarray], episodes: int) -> np.ndarray:
    """Seed -> returns (shorter where an experiment diverged) as (seeds, episodes), NaN after
    the episodes a diverged experiment completed."""
    r = np.full((len(returns), episodes), np.nan)
    for i, seed in enumerate(sorted(returns)):
        values = np.asarray(returns[seed], dtype=np.float64)[:episodes]
        r[i, : values.size] = values
    return r


def summary_line(name: str, m: dict) -> str:
    """One configuration's metrics as printed."""
    w: analysis.Windows = m["windows"]
    f: analysis.Failures = m["failures"]
    parts = [
        f"{name}: n {m['finished']} of {m['experiments']}, failures {f.count} "
        f"(diverged {len(f.diverged)}, below {m['failure_level']:.0f}: {len(f.below)})"
    ]
    for which in analysis.METRIC_WINDOWS:
        if m[f"{which}_mean"] is None:
            continue
        parts.append(
            f"  {which} ({w.describe(which)}): mean {m[f'{which}_mean']}, "
            f"median {m[f'{which}_median']}, IQM {m[f'{which}_iqm']}"
        )
    gap = m["final_gap_percent"]
    reach = m["reach_level"]
    reached = (
        "" if reach is None else f"mean curve at {reach:.0f}: {m['episode_at_level'] or 'never'}; "
    )
    parts.append(
        f"  {reached}"
        + ("gap to the optimum unknown" if gap is None else f"gap to the optimum {gap.value:.1f} %")
    )
    return "\n".join(parts)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--episodes", type=int, default=600)
    parser.add_argument("--out", default="runs/quality")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--scheduler", help="the address of a Dask scheduler to run on")
    parser.add_argument("--only", nargs="*")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    rows = {}
    start = time.perf_counter()
    configs = {
        f"{algo}-{approx}-{tuning}": cfg.set_field(
            cfg.preset(algo, approx, tuning), "episodes", args.episodes
        )
        for tuning in paper.TUNINGS
        for algo, approx in paper.COMBINATIONS
        if not args.only or f"{algo}-{approx}-{tuning}" in args.only
    }
    overrides = [(f, toml_value(v)) for f, _, v in (item.partition("=") for item in args.set)]
    configs = cfg.set_where_present(configs, overrides)
    for name, config in configs.items():
        result = train(  # a rerun replaces the earlier run's files
            config,
            range(args.seeds),
            Path(args.out) / name,
            args.workers,
            False,
            force=True,
            scheduler=args.scheduler,
        )
        sticks = ys.measure(config, sorted(result.returns))
        m = analysis.metrics(
            padded(result.returns, config.episodes),
            config.agent.greedy_final_episode,
            sticks.optimum,
            sticks.failure,
            sticks.success,
        )
        record = analysis.metrics_record(m)
        record["diverged_seeds"] = {str(s): e for s, e in sorted(result.errors.items())}
        record["wall_s"] = round(result.wall_time, 1)
        rows[name] = record
        print(summary_line(name, m), flush=True)
    print(f"total wall time {time.perf_counter() - start:.0f} s")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "summary.json").write_text(
        json.dumps({"set": args.set, "seeds": args.seeds, "rows": rows}, indent=1) + "\n"
    )


if __name__ == "__main__":
    main()
