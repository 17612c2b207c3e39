"""A sweep's points against one configuration of a committed study (30 experiments).

Usage: python benchmarks/sweep_vs_study.py [--sweep runs/sweeps/mlac-llr-best]
       [--study runs/paper] [--name best_mlac_llr] [--top 5]

For each criterion (the greedy final return, the last 50 and the first 50 learning episodes),
prints the points with the highest means, each with its 95 % BCa interval, its difference from
the study's configuration paired by seed -- the sweep's seeds 0..n-1 against the same seeds of
the study (a subset is never compared with the sample that contains it) -- and the gap of its
mean to the task's optimum, and counts the points whose difference interval lies above 0.
These intervals are per comparison, uncorrected for choosing the best of many points.
"""

from __future__ import annotations

import argparse

import numpy as np

from mlac.app import analysis as an
from mlac.app import yardsticks as ys
from mlac.app.sweep import read_sweep


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sweep", default="runs/sweeps/mlac-llr-best")
    parser.add_argument("--study", default="runs/paper")
    parser.add_argument("--name", default="best_mlac_llr")
    parser.add_argument("--top", type=int, default=5)
    args = parser.parse_args()
    result = read_sweep(args.sweep)
    with np.load(f"{args.study}/returns.npz") as data:
        study = data[args.name]
    optimum = ys.optimum_of(result.points[0][1])  # the task's J* (the sweep's task)
    labels = {p.name: p.label for p, _ in result.points}
    n = next(iter(result.returns.values())).shape[0]
    print(
        f"{len(result.returns)} points x {n} experiments against {args.name} "
        f"({study.shape[0]} experiments); optimum {optimum:.1f}"
    )
    for window in ("final", "last50", "first50"):
        reference = an.window(study, window)
        ref = an.estimate(reference)
        print(f"\n{window}: {args.name} {ref}, gap {an.gap_percent(ref.value, optimum):.1f} %")
        rows = []
        for name, returns in result.returns.items():
            samples = an.window(returns, window)
            same_seeds = reference[: samples.size]  # the study's experiments of seeds 0..n-1
            rows.append((an.estimate(samples), an.paired_difference(samples, same_seeds), name))
        rows.sort(key=lambda r: -r[0].value)
        above = [r for r in rows if r[1].has_interval and r[1].low > 0]
        for e, d, name in rows[: args.top]:
            gap = an.gap_percent(e.value, optimum)
            print(f"  {labels[name]:<66} {e!s:>22}  Δ {d!s:>18}  gap {gap:.1f} %")
        print(f"  points whose Δ interval lies above 0: {len(above)} of {len(rows)}")


if __name__ == "__main__":
    main()
