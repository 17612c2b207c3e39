"""The paper's Table I as named records, and the presets built from them.

Table I gives, per algorithm, approximator and tuning ("quick": quick initial learning;
"best": the best final performance), the learning rate and size of the actor (or the
reference model) and the critic, and for an RBF process model its grid.  Parameters the
paper does not give are the authors' code's (``docs/libacrl.md``): gamma 0.97, critic
lambda 0.65 (actor, process and reference 0), exploration N(0, 1) every third step, the LLR
process model N = 100, k = 10, alpha = 0, residual score, no fallback.  An algorithm or
approximator without a row (one registered later) starts from its settings' defaults.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

from mlac import registry
from mlac.agents.mlac.settings import MLACConfig
from mlac.approximators.llr.settings import LLRConfig
from mlac.approximators.rbf.settings import RBFConfig
from mlac.config.schema import ExperimentConfig, blank
from mlac.errors import ConfigError

__all__ = ["TABLE_I", "TUNINGS", "LLRRow", "RBFRow", "TableIRow", "preset", "table_i_row"]

#: The two tunings of Table I.
TUNINGS = ("quick", "best")

PI = math.pi
_STATE_LOWER, _STATE_UPPER = (-PI, -8 * PI), (PI, 8 * PI)  # the paper's outer centres
_ACTION_BOUND = 3.0
_W_STATE, _W_PROCESS = (1.0, 0.1), (1.0, 0.1, 1.0)  # the authors' LLR distance weights
_CRITIC_LAMBDA = 0.65


@dataclass(frozen=True)
class RBFRow:
    """An RBF entry of Table I: learning rate alpha, centres per input, intersection."""

    alpha: float
    centres: tuple[int, ...]
    isect: float

    def settings(self, lam: float = 0.0) -> RBFConfig:
        """The RBF settings on the paper's pendulum (outer centres at +-pi, +-8 pi, +-3)."""
        extra = len(self.centres) - 2  # the process model's action input
        return RBFConfig(
            learning_rate=self.alpha,
            lam=lam,
            centres=self.centres,
            isect=self.isect,
            lower=_STATE_LOWER + (-_ACTION_BOUND,) * extra,
            upper=_STATE_UPPER + (_ACTION_BOUND,) * extra,
        )


@dataclass(frozen=True)
class LLRRow:
    """An LLR entry of Table I: learning rate alpha, memory size N, neighbours k."""

    alpha: float
    memory: int
    neighbours: int

    def settings(self, lam: float = 0.0) -> LLRConfig:
        """The LLR settings with the authors' distance weights (1 for the angle, 0.1 for the
        velocity)."""
        return LLRConfig(
            learning_rate=self.alpha,
            lam=lam,
            memory_size=self.memory,
            neighbours=self.neighbours,
            distance_weights=_W_STATE,
        )


@dataclass(frozen=True)
class TableIRow:
    """One row of Table I: an algorithm, an approximator and a tuning.

    Attributes:
      algo: The algorithm.
      approx: The approximator of every role.
      tuning: "quick" or "best".
      critic: The critic's entry.
      policy: The actor's entry (SAC, MLAC) or the reference model's (RMAC).
      process: An RBF process model's entry (MLAC, RMAC); None for SAC, and for LLR, whose
        process model is the authors' (``LLR_PROCESS_MODEL``).
    """

    algo: str
    approx: str
    tuning: str
    critic: RBFRow | LLRRow
    policy: RBFRow | LLRRow
    process: RBFRow | None = None


R, L = RBFRow, LLRRow
# fmt: off
TABLE_I = (
    TableIRow("sac", "rbf", "quick", critic=R(0.3, (15, 10), 0.5), policy=R(0.1, (15, 10), 0.5)),
    TableIRow("sac", "rbf", "best", critic=R(0.4, (20, 10), 0.5), policy=R(0.05, (20, 10), 0.9)),
    TableIRow("sac", "llr", "quick", critic=L(0.3, 2000, 25), policy=L(0.1, 2000, 25)),
    TableIRow("sac", "llr", "best", critic=L(0.3, 1000, 10), policy=L(0.05, 2000, 20)),
    TableIRow("mlac", "rbf", "quick", critic=R(0.15, (10, 10), 0.9), policy=R(0.01, (10, 10), 0.7),
              process=R(0.9, (10, 10, 10), 0.7)),
    TableIRow("mlac", "rbf", "best", critic=R(0.1, (10, 10), 0.7), policy=R(0.001, (10, 10), 0.7),
              process=R(0.5, (10, 10, 10), 0.9)),
    TableIRow("mlac", "llr", "quick", critic=L(0.3, 2000, 20), policy=L(0.18, 2000, 25)),
    TableIRow("mlac", "llr", "best", critic=L(0.3, 2000, 15), policy=L(0.12, 2000, 25)),
    TableIRow("rmac", "rbf", "quick", critic=R(0.2, (15, 10), 0.5), policy=R(0.7, (15, 10), 0.7),
              process=R(0.9, (15, 10, 10), 0.7)),
    TableIRow("rmac", "rbf", "best", critic=R(0.15, (10, 10), 0.7), policy=R(0.5, (10, 10), 0.9),
              process=R(0.7, (10, 10, 10), 0.7)),
    TableIRow("rmac", "llr", "quick", critic=L(0.3, 2000, 25), policy=L(0.12, 2000, 25)),
    TableIRow("rmac", "llr", "best", critic=L(0.2, 2000, 15), policy=L(0.04, 2000, 15)),
)
# fmt: on

#: The LLR process model of every LLR row (the authors' code).
LLR_PROCESS_MODEL = LLRConfig(
    learning_rate=0.0,
    memory_size=100,
    neighbours=10,
    distance_weights=_W_PROCESS,
    nearest_fallback=False,
    score="residual",
)


def table_i_row(algo: str, approx: str, tuning: str) -> TableIRow | None:
    """The row of Table I for (algo, approx, tuning), or None where the paper has none."""
    for row in TABLE_I:
        if (row.algo, row.approx, row.tuning) == (algo, approx, tuning):
            return row
    return None


def preset(algo: str, approx: str, tuning: str = "quick") -> ExperimentConfig:
    """The Table I configuration of an algorithm, approximator and tuning (the module
    docstring gives what the paper leaves open).  MLAC zeroes the process model's input
    gradient near the bounds for an RBF process model (the paper).  Without a row of Table I
    (an algorithm or approximator registered later), the algorithm's settings and the
    approximator's defaults (``mlac.config.blank``), whatever the tuning.

    Raises:
      ConfigError: For an unknown algorithm, approximator or tuning.
    """
    spec = registry.algorithm(algo)
    first, second = registry.mix_parts(approx)
    if tuning not in TUNINGS:
        raise ConfigError(f"unknown tuning {tuning!r}; allowed: {', '.join(TUNINGS)}")
    if spec.preset:  # presets built from Table I's rows by the algorithm's own rule
        return registry.load(spec.preset)(approx, tuning)
    if first != second:
        return _mixed(algo, first, second, tuning)
    row = table_i_row(algo, approx, tuning)
    config = blank(algo, approx)
    if row is None:
        return config
    if isinstance(config.agent, MLACConfig):
        config.agent.zero_gradient_near_bounds = row.process is not None
    config.critic = row.critic.settings(lam=_CRITIC_LAMBDA)
    policy_role = "actor" if "actor" in spec.roles else "reference"
    setattr(config, policy_role, row.policy.settings())
    if "process" in spec.roles:
        config.process = row.process.settings() if row.process else copy.copy(LLR_PROCESS_MODEL)
    return config


def _mixed(algo: str, first: str, second: str, tuning: str) -> ExperimentConfig:
    """The mixed approximator ``first+second`` (Section VI's future work): the critic and the
    actor (or reference model) of ``first``'s row of Table I, the process model of
    ``second``'s -- each row's own settings, carried over unchanged.  MLAC zeroes the process
    model's input gradient near the bounds as ``second``'s row does (an RBF process model).

    Raises:
      ConfigError: For an algorithm without a process model (nothing to mix).
    """
    spec = registry.algorithm(algo)
    if "process" not in spec.roles:
        raise ConfigError(
            f"{spec.label} has no process model, so a mixed approximator "
            f"({first}{registry.MIX}{second}: {first} for the critic and the actor, {second} "
            f"for the process model) means nothing for it; give one kind: "
            f"{', '.join(registry.approximator_names())}"
        )
    config = preset(algo, first, tuning)
    other = preset(algo, second, tuning)
    config.process = other.process
    if isinstance(config.agent, MLACConfig) and isinstance(other.agent, MLACConfig):
        config.agent.zero_gradient_near_bounds = other.agent.zero_gradient_near_bounds
    return config
