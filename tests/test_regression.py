"""Regression: short seeded runs against stored returns (refresh only on purpose).

Refresh after an intended change of behaviour with:  python tests/test_regression.py --refresh
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from mlac import config as cfg
from mlac.app.experiment import run_experiment

STORED = Path(__file__).with_name("data") / "regression.json"
CASES = [(algo, approx) for algo in cfg.ALGORITHMS for approx in cfg.APPROXIMATORS]
EPISODES = 4


def returns(algo: str, approx: str) -> list[float]:
    config = cfg.set_field(cfg.preset(algo, approx, "quick"), "episodes", EPISODES)
    return run_experiment(config, seed=7).returns.tolist()


@pytest.mark.parametrize(("algo", "approx"), CASES)
def test_returns_match_the_stored_curve(algo, approx):
    stored = json.loads(STORED.read_text())[f"{algo}-{approx}"]
    np.testing.assert_allclose(returns(algo, approx), stored, rtol=1e-9)


if __name__ == "__main__" and "--refresh" in sys.argv:
    STORED.write_text(json.dumps({f"{a}-{b}": returns(a, b) for a, b in CASES}, indent=1) + "\n")
    print(f"wrote {STORED}")
