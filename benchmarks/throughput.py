"""Throughput of the execution layer: the same jobs in this process, on a local Dask cluster
of one worker and of two, with the results checked equal bit for bit.

Usage: python benchmarks/throughput.py [--jobs 8] [--episodes 600] [--algo sac --approx rbf]
       [--tuning quick] [--workers 1 2]

Prints, per executor, the seconds to start it, the seconds for the jobs, and experiments per
minute (start included); and the Dask path's overhead against the in-process path for the
same jobs on one worker.  The kernels are compiled (and cached) by a warm-up job first, so no
executor pays for the compilation.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mlac import config as cfg
from mlac import registry
from mlac.app.execute import DaskExecutor, InProcess, Job, Progress, run_job
from mlac.app.tasks import resolve_config


def timed(make, jobs: list[Job]) -> tuple[float, float, dict[str, np.ndarray]]:
    """(seconds to start, seconds for the jobs, key -> returns)."""
    start = time.perf_counter()
    executor = make()
    started = time.perf_counter()
    returns = {}
    with executor:
        for job, output in executor.map(jobs, Progress(0, enabled=False)):
            returns[job.key] = output.returns
    return started - start, time.perf_counter() - started, returns


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--jobs", type=int, default=8)
    parser.add_argument("--episodes", type=int, default=600)
    parser.add_argument("--algo", default=registry.algorithm_names()[0])
    parser.add_argument("--approx", default=registry.approximator_names()[0])
    parser.add_argument("--tuning", default="quick")
    parser.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    args = parser.parse_args()
    config = cfg.set_field(
        cfg.preset(args.algo, args.approx, args.tuning), "episodes", args.episodes
    )
    data = cfg.to_dict(resolve_config(config))
    run_job({**data, "episodes": 2}, 0)  # compile and cache the kernels
    jobs = [Job(f"seed-{s}", data, s) for s in range(args.jobs)]
    name = f"{args.algo.upper()}-{args.approx.upper()} ({args.tuning})"
    print(f"{args.jobs} experiments of {name}, {args.episodes} episodes each")
    print(f"{'executor':<28} {'start s':>8} {'jobs s':>8} {'exp/min':>8}")
    rows = {"in-process": timed(InProcess, jobs)}
    for n in args.workers:
        rows[f"Dask LocalCluster, {n} worker{'s' if n > 1 else ''}"] = timed(
            lambda n=n: DaskExecutor(workers=n), jobs
        )
    reference = rows["in-process"][2]
    for label, (start, run, returns) in rows.items():
        same = all(np.array_equal(returns[k], reference[k]) for k in reference)
        assert same and returns.keys() == reference.keys(), f"{label}: results differ"
        print(f"{label:<28} {start:8.1f} {run:8.1f} {args.jobs / (start + run) * 60:8.2f}")
    if 1 in args.workers:
        start, run, _ = rows["Dask LocalCluster, 1 worker"]
        base = rows["in-process"][1]
        print(
            f"Dask overhead on one worker: {start:.1f} s to start the cluster, then "
            f"{(run - base) / args.jobs:+.2f} s per experiment ({(run / base - 1) * 100:+.1f} %)"
        )
    print("results identical, bit for bit, on every executor")


if __name__ == "__main__":
    main()
