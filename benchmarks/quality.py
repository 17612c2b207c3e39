"""The learning-quality benchmark: 10 seeds x 600 episodes of each Table I configuration.

Usage: python benchmarks/quality.py [--seeds 10] [--episodes 600] [--out runs/quality]
       [--only mlac-llr-best ...] [--set NAME=VALUE ...] [--workers N]
Prints, per configuration, the mean return of episodes 1-50 and 41-50, the last 50 learning
episodes and the final greedy episode, with 95 % confidence intervals over seeds, then the
quality bars with the measured value and whether each is met.  ``--set`` changes a field
of every configuration that has it (e.g. ``--set agent.update_order='"code"'``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac.app.cli import toml_value
from mlac.app.stats import mean_ci
from mlac.app.train import train

# (configuration, metric, threshold): the quality bars, each "mean >= threshold".
CRITERIA = [
    ("mlac-llr-quick", "ep41-50", -1300.0),
    ("mlac-llr-best", "final", -880.0),
    ("sac-rbf-best", "final", -1200.0),
] + [
    (f"{algo}-{approx}-{tuning}", "final", -1500.0)
    for tuning in cfg.TUNINGS
    for algo in cfg.ALGORITHMS
    for approx in cfg.APPROXIMATORS
]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=600)
    parser.add_argument("--out", default="runs/quality")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--only", nargs="*")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    rows = {}
    start = time.perf_counter()
    configs = {
        f"{algo}-{approx}-{tuning}": cfg.set_field(
            cfg.preset(algo, approx, tuning), "episodes", args.episodes
        )
        for tuning in cfg.TUNINGS
        for algo in cfg.ALGORITHMS
        for approx in cfg.APPROXIMATORS
        if not args.only or f"{algo}-{approx}-{tuning}" in args.only
    }
    overrides = [(f, toml_value(v)) for f, _, v in (item.partition("=") for item in args.set)]
    configs = cfg.set_where_present(configs, overrides)
    for name, config in configs.items():
        result = train(
            config, range(args.seeds), Path(args.out) / name, args.workers, progress=False
        )
        r = np.stack([v for v in result.returns.values() if len(v) == args.episodes])
        summary = {}
        for label, block in [
            ("first50", r[:, :50]),
            ("ep41-50", r[:, 40:50]),
            ("last50", r[:, -51:-1]),
            ("final", r[:, -1:]),
        ]:
            m, lo, hi = mean_ci(block.mean(axis=1))
            summary[label] = [round(float(m), 1), round(float(lo), 1), round(float(hi), 1)]
        summary["wall_s"] = round(result.wall_time, 1)
        rows[name] = summary
        print(name, json.dumps(summary), flush=True)
    print(f"total wall time {time.perf_counter() - start:.0f} s")
    for name, metric, threshold in CRITERIA:
        if name in rows:
            value = rows[name][metric][0]
            verdict = "met" if value >= threshold else "NOT met"
            print(f"{name:16s} {metric:8s} {value:8.1f} >= {threshold:7.1f}  {verdict}")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "summary.json").write_text(
        json.dumps({"set": args.set, "seeds": args.seeds, "rows": rows}, indent=1) + "\n"
    )


if __name__ == "__main__":
    main()
