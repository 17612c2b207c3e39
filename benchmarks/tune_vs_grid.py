"""The efficiency of ``mlac tune`` against the committed grid: best-so-far against
experiments spent, the tuning's trials beside the sweep's points, in one figure.

    python benchmarks/tune_vs_grid.py [--tuning runs/tuning/pendulum-mlac-llr-best]
        [--grid runs/sweeps/mlac-llr-best] [--criterion final] [--out FIGURE.png]

Both curves are search values: the best mean of the criterion found so far on the seeds
searched on (the tuning's K = 5 per trial, in trial order; the grid's 10 per point, in point
order), the x axis the experiments spent on them.  A search value is biased upwards (the
best of many); the tuning's confirmation on 30 fresh seeds -- the value to quote -- is drawn
as a point with its 95 % interval at the total budget (search + confirmation), beside the
starting configuration's on the same seeds, and Table I's study value as a line.  The grid
has no confirmation on fresh seeds.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def grid_curve(folder: Path, criterion: str) -> tuple[np.ndarray, np.ndarray]:
    """(experiments spent, best-so-far mean) over a sweep's points in order."""
    from mlac.app import analysis

    spent, best, used, top = [], [], 0, -np.inf
    for point in sorted(folder.glob("point-*")):
        rows = []
        for path in sorted(point.glob("seed-*.npz")):
            with np.load(path) as data:
                rows.append(np.asarray(data["returns"], np.float64))
        if not rows:
            continue
        value = float(np.nanmean(analysis.window(np.vstack(rows), criterion)))
        used += len(rows)
        top = max(top, value)
        spent.append(used)
        best.append(top)
    return np.array(spent), np.array(best)


def tuning_curve(folder: Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """(experiments spent, best-so-far value) over a tuning's finished trials in order, and
    its manifest."""
    import optuna
    from optuna.trial import TrialState

    manifest = json.loads((folder / "tune.json").read_text())
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = manifest["storage"]
    if storage.startswith("sqlite:///") and not Path(storage[len("sqlite:///") :]).is_file():
        storage = f"sqlite:///{folder / 'tuning.db'}"  # the default storage, in another checkout
    study = optuna.load_study(study_name=manifest["study"], storage=storage)
    spent, best, used, top = [], [], 0, -np.inf
    for t in study.trials:
        if t.state == TrialState.COMPLETE:
            used += manifest["experiments"]
            top = max(top, t.value)
        elif t.state == TrialState.PRUNED:
            used += manifest["experiments"]  # counted whole: an upper bound on the spend
        else:
            continue
        spent.append(used)
        best.append(top)
    return np.array(spent), np.array(best), manifest


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tuning", default="runs/tuning/pendulum-mlac-llr-best")
    parser.add_argument("--grid", default="runs/sweeps/mlac-llr-best")
    parser.add_argument("--criterion", default="final")
    parser.add_argument(
        "--study-value",
        type=float,
        default=-839.0,
        help="Table I's value of the criterion in the committed study (-839)",
    )
    parser.add_argument("--out", help="the figure (default TUNING/against-grid.png)")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mlac.app import stats

    tuning, grid = Path(args.tuning), Path(args.grid)
    gx, gy = grid_curve(grid, args.criterion)
    tx, ty, manifest = tuning_curve(tuning)
    figure, axes = plt.subplots(figsize=(7, 4.2))
    axes.step(gx, gy, where="post", label=f"grid ({grid.name}, 10 seeds per point)")
    axes.step(tx, ty, where="post", label=f"mlac tune ({manifest['sampler']}, "
              f"{manifest['experiments']} seeds per trial)")  # fmt: skip
    axes.axhline(args.study_value, color="0.5", ls=":", label=f"Table I ({args.study_value:g})")
    confirmation = manifest.get("confirmation")
    if confirmation:
        total = (tx[-1] if tx.size else 0) + 2 * len(confirmation["seeds"])
        key = "best_final" if args.criterion == "final" else "best"
        start = "start_final" if args.criterion == "final" else "start"
        for name, marker, label in ((key, "o", "confirmed: best trial"),
                                    (start, "s", "confirmed: start")):  # fmt: skip
            value, ci = stats.bootstrap_interval(np.array(confirmation[name]))
            axes.errorbar([total], [value], yerr=[[value - ci.low], [ci.high - value]],
                          fmt=marker, capsize=4,
                          label=f"{label}, {len(confirmation['seeds'])} fresh seeds "
                          f"({value:.0f} [{ci.low:.0f}, {ci.high:.0f}])")  # fmt: skip
    axes.set_xlabel("experiments spent")
    axes.set_ylabel(f"best {args.criterion} so far (search value)")
    axes.set_title("Tuning against the grid: MLAC-LLR on the pendulum swing-up")
    axes.legend(fontsize=8, loc="lower right")
    axes.grid(alpha=0.3)
    out = Path(args.out) if args.out else tuning / "against-grid.png"
    figure.savefig(out, dpi=120, bbox_inches="tight")
    print(
        f"grid: {gx[-1] if gx.size else 0} experiments, best {gy[-1]:.1f}; tuning: "
        f"{tx[-1] if tx.size else 0} experiments, best {ty[-1]:.1f}; figure: {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
