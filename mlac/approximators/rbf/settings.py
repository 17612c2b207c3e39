"""The settings of a normalized RBF network, and the rules that belong to the kind."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mlac.approximators.settings import ApproximatorConfig, Shape
from mlac.errors import ConfigError

__all__ = ["DEFAULT_CENTRES", "RBFConfig", "check_feature_budget"]

#: Centres per input of an RBF whose ``centres`` are left empty (Table I's smallest grid).
DEFAULT_CENTRES = 10


@dataclass
class RBFConfig(ApproximatorConfig):
    """A normalized RBF network (the paper's eqs. (6)-(7)).

    Attributes:
      kind: Always "rbf".
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per step.
      centres: Number of centres per input dimension (state dimensions, then the action
        dimensions for a process model); empty: ``DEFAULT_CENTRES`` per input.
      isect: Height at which neighbouring Gaussians intersect, in (0, 1).
      lower: Outer centres per input dimension, low side; empty: angles at -pi, actions at
        the action bound, any other dimension from the experiment's input ranges
        (``mlac.defaults``).
      upper: Outer centres, high side (as ``lower``).
      wrap_angles: Wrap angle inputs to [-pi, pi) before computing features (the authors'
        code does not).
      feature_budget: The most features (the product of ``centres``) the full tensor grid
        may have; a larger grid is refused with a suggestion (LLR, or fewer centres).
    """

    kind: Literal["rbf"] = "rbf"
    learning_rate: float = 0.1
    lam: float = 0.0
    centres: tuple[int, ...] = ()
    isect: float = 0.5
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    wrap_angles: bool = True
    feature_budget: int = 20_000

    def check(self) -> None:
        super().check()
        self.need(
            all(c >= 2 for c in self.centres), "centres", "counts >= 2 (empty: from the task)"
        )
        self.need(self.feature_budget >= 1, "feature_budget", ">= 1")
        self.need(0 < self.isect < 1, "isect", "in (0, 1)")
        self.need(len(self.lower) == len(self.upper), "lower", "as long as upper")

    def build(self, cls: type, shape: Shape) -> Any:
        lower, upper = self._ranges(shape)
        centres = self.centres or (DEFAULT_CENTRES,) * shape.in_dim
        if len(centres) != shape.in_dim:
            raise ConfigError(
                f"{shape.name}.centres must give one count per input ({shape.in_dim}: "
                f"{'state' if shape.action_low is None else 'state, then action'}), "
                f"got {list(centres)}"
            )
        check_feature_budget(shape.name, centres, self.feature_budget)
        return cls(
            centres,
            lower,
            upper,
            out_dim=shape.out_dim,
            isect=self.isect,
            learning_rate=self.learning_rate,
            trace_decay=shape.gamma * self.lam,
            angle_dims=shape.wrapped,
            output_bounds=shape.output_bounds,
            wrap_angles=self.wrap_angles,
        )

    def as_reward_model(self) -> RBFConfig:
        """The process model's grid, learning rate 0.5 (an RBF learns its targets by gradient
        steps; an LLR's memory samples are its targets, so its copy keeps learning rate 0)."""
        model = copy.deepcopy(self)
        model.learning_rate = 0.5
        return model

    def carry_over(
        self,
        inputs: int,
        episode_ratio: float,
        memory_factor: float = 1.0,
        translation_weight: float = 1.0,
    ) -> None:
        """The grid and its range come from the new task (``resolve``); the memory rules do
        not apply."""
        self.centres, self.lower, self.upper = (), (), ()

    def resolve(
        self,
        name: str,
        low: np.ndarray,
        high: np.ndarray,
        translation: np.ndarray | None = None,
    ) -> None:
        """``DEFAULT_CENTRES`` per input and the inputs' ranges as the outer centres, where
        empty; refuses a grid beyond the feature budget."""
        if not self.centres:
            self.centres = (DEFAULT_CENTRES,) * low.size
        if not self.lower:
            self.lower, self.upper = tuple(low.tolist()), tuple(high.tolist())
        check_feature_budget(name, self.centres, self.feature_budget)

    def _ranges(self, shape: Shape) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The outer centres: as given, else angles at +-pi and actions at their bounds."""
        angle_dims, name = shape.angle_dims, shape.name
        n_state = angle_dims.size - (0 if shape.action_low is None else shape.action_low.size)
        if self.lower:
            if len(self.lower) != angle_dims.size:
                raise ConfigError(
                    f"{name}.lower and {name}.upper must give one value per input "
                    f"({angle_dims.size}), got {len(self.lower)}"
                )
            return self.lower, self.upper
        lower, upper = [], []
        for j, is_angle in enumerate(angle_dims):
            if j >= n_state:
                lower.append(float(shape.action_low[j - n_state]))
                upper.append(float(shape.action_high[j - n_state]))
            elif is_angle:
                lower.append(-math.pi)
                upper.append(math.pi)
            else:
                raise ConfigError(
                    f"{name}.lower and {name}.upper must be given: input {j} is not an angle, "
                    f"so its RBF centre range is unknown (mlac.defaults.resolve sets it from "
                    f"the experiment's input ranges)"
                )
        return tuple(lower), tuple(upper)


def check_feature_budget(name: str, centres: tuple[int, ...], budget: int) -> None:
    """Refuses a full tensor grid of more than ``budget`` features, suggesting what to do."""
    features = math.prod(centres)
    if features > budget:
        fewer = max(2, int(budget ** (1 / len(centres))))
        raise ConfigError(
            f"{name}: an RBF grid of {' x '.join(map(str, centres))} = {features:,} features "
            f"exceeds its feature budget of {budget:,} ({name}.feature_budget); use LLR "
            f"(--approx llr) or fewer centres (e.g. {name}.centres = "
            f"{[fewer] * len(centres)})"
        )
