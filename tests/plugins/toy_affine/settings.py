"""The affine approximator's settings and the rules of the kind."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from mlac.approximators.settings import ApproximatorConfig, Shape


@dataclass
class AffineConfig(ApproximatorConfig):
    """An affine function of the inputs (no sizes to carry over or resolve).

    Attributes:
      kind: Always "affine".
      learning_rate: alpha.
      lam: Trace decay lambda.
    """

    kind: Literal["affine"] = "affine"
    learning_rate: float = 0.001
    lam: float = 0.0

    def build(self, cls: type, shape: Shape) -> Any:
        return cls(
            shape.in_dim,
            shape.out_dim,
            learning_rate=self.learning_rate,
            trace_decay=shape.gamma * self.lam,
            output_bounds=shape.output_bounds,
        )
