"""Are the committed study's results reproduced bit for bit by the code as it is now?

For every configuration of ``runs/paper/study.json``: its configuration file still loads to
the same configuration hash (so the code reads the study's configurations as it did), and
rerunning a few of its seeds (all 600 episodes) gives returns identical, bit for bit, to
``runs/paper/returns.npz``.  Usage::

    python benchmarks/study_identity.py [--seeds 0 29] [--workers 2] [--study runs/paper]

Prints one line per configuration and exits 1 on any difference.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac.app.experiment import run_experiment
from mlac.app.results import config_hash


def rerun(job: tuple[dict, int]) -> np.ndarray:
    data, seed = job
    return run_experiment(cfg.from_dict(data), seed).returns


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--study", type=Path, default=Path("runs/paper"))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 29])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    manifest = json.loads((args.study / "study.json").read_text())["configs"]
    stored = np.load(args.study / "returns.npz")
    jobs, names = [], []
    ok = True
    for name, entry in manifest.items():
        config = cfg.from_dict(entry["config"])
        same_hash = config_hash(config) == entry["hash"]
        ok &= same_hash
        print(f"{name}: configuration hash {'unchanged' if same_hash else 'CHANGED'}")
        for seed in args.seeds:
            jobs.append((entry["config"], seed))
            names.append((name, seed))
    with ProcessPoolExecutor(args.workers) as pool:
        for (name, seed), returns in zip(names, pool.map(rerun, jobs), strict=True):
            expected = stored[name][seed]
            same = returns.shape == expected.shape and np.array_equal(returns, expected)
            ok &= same
            print(f"{name} seed {seed}: {'bit-identical' if same else 'DIFFERENT'} "
                  f"({len(returns)} episodes, final {returns[-1]:.4f})")  # fmt: skip
    print("all bit-identical" if ok else "DIFFERENCES FOUND")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
