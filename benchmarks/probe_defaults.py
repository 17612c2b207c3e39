"""One benchmark experiment with fields set by hand: the probes behind a carry-over rule.

    python benchmarks/probe_defaults.py ENV LEARNER STEPS SEED [NAME=VALUE ...] [--rules issue-20]

Runs ``LEARNER`` (e.g. ``mlac-llr``) on ``ENV`` for ``STEPS`` environment steps with the
benchmark's configuration (``mlac.app.benchmark.tasks.configuration``), each ``NAME=VALUE``
set on top (a JSON value, else a string; ``R`` is the action repeat), then the benchmark's 10
evaluation episodes, and prints one JSON line: the evaluation mean, the mean of the last 10
learning episodes, the best learning episode, the final greedy return and the CPU seconds.
A probe is one seed: it points at a rule, the benchmark's before/after decides it.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from mlac import config as cfg
from mlac import defaults
from mlac.app.benchmark.tasks import BenchmarkTask, configuration
from mlac.app.experiment import run_experiment

RULES = {"default": defaults.RULES, "issue-20": defaults.ISSUE_20}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env")
    parser.add_argument("learner")
    parser.add_argument("steps", type=int)
    parser.add_argument("seed", type=int)
    parser.add_argument("sets", nargs="*", metavar="NAME=VALUE")
    parser.add_argument("--rules", choices=list(RULES), default="default")
    args = parser.parse_args()
    sets = [item.split("=", 1) for item in args.sets]

    def overrides(config: cfg.ExperimentConfig) -> cfg.ExperimentConfig:
        for name, text in sets:
            if text == "R":
                value: object = float(config.action_repeat)
            else:
                try:
                    value = json.loads(text)
                except ValueError:
                    value = text
            config = cfg.set_field(config, name, value)
        return config

    config = configuration(
        BenchmarkTask(args.env), args.learner, args.steps, overrides, RULES[args.rules]
    )
    start = time.process_time()
    result = run_experiment(config, args.seed, evaluation=10)
    returns = result.returns
    print(
        json.dumps(
            {
                "env": args.env,
                "learner": args.learner,
                "seed": args.seed,
                "rules": args.rules,
                "sets": dict(sets),
                "evaluation": float(result.evaluation.mean()) if result.evaluation.size else None,
                "last10": float(np.mean(returns[-11:-1])) if returns.size > 11 else None,
                "best": float(returns.max()),
                "final": float(returns[-1]),
                "cpu_s": time.process_time() - start,
                "error": result.error,
            }
        )
    )


if __name__ == "__main__":
    main()
