"""Issue 4's quality benchmark: 10 seeds x 600 episodes of each Table I configuration.

Usage: python benchmarks/quality.py [--seeds 10] [--episodes 600] [--out runs/quality]
       [--only sac-rbf-best ...]
Prints, per configuration, the mean return of episodes 1-50 and 41-50, the last 50 learning
episodes and the final greedy episode, with 95 % confidence intervals over seeds.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac.stats import mean_ci
from mlac.train import train


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=600)
    parser.add_argument("--out", default="runs/quality")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--only", nargs="*")
    args = parser.parse_args()
    rows = {}
    start = time.perf_counter()
    for tuning in cfg.TUNINGS:
        for algo in cfg.ALGORITHMS:
            for approx in cfg.APPROXIMATORS:
                name = f"{algo}-{approx}-{tuning}"
                if args.only and name not in args.only:
                    continue
                config = cfg.set_field(cfg.preset(algo, approx, tuning), "episodes", args.episodes)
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
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "summary.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
