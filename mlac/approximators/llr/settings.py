"""The settings of local linear regression, and the rules that belong to the kind."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from mlac.approximators.settings import ApproximatorConfig, Shape
from mlac.errors import ConfigError

__all__ = ["RCOND", "LLRConfig"]

#: The default relative singular-value cut-off of the local fits (fast and reference).
RCOND = 1e-5


@dataclass
class LLRConfig(ApproximatorConfig):
    """Local linear regression on a memory of samples (the paper's Section IV-B).

    Attributes:
      kind: Always "llr".
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per update.
      memory_size: N, the number of samples kept.
      neighbours: k, the number of nearest neighbours of a local fit.
      distance_weights: Weights of the L1 distance per input dimension; empty: all ones
        (on a task other than the paper's: filled by ``resolve``).
      translation_weight: Where ``resolve`` fills the distance weights: a translational
        input's weight (a slide joint's position or velocity, as the task flags it) as a
        share of 1 / span; other inputs get 1 / span (``mlac.defaults.Rules``).
      nearest_fallback: Fall back to the nearest neighbour outside the neighbours' bounding
        box (the authors' "robust" flag).
      score: Redundancy score deciding which sample a full memory replaces: "distance"
        (mean neighbour distance) or "residual" (squared fit error).
      rcond: Relative singular-value cut-off of the local fits (in the distance metric's
        units); guards against unbounded slopes from near-collinear neighbours.
      cache_size: Neighbour lists kept for repeated queries, repaired on every insertion:
        a speed setting that never changes a result (0: no cache). Not the authors' stale
        cache, which reused neighbour lists without repairing them.
      search: How the neighbours are found: "brute" (a scan of the memory), "index" (an
        exact k-d tree, ``mlac.approximators.llr._index``) or "auto" (on memories of at
        least ``_index.AUTO_FROM`` samples, the index where it looks at few enough rows
        per search to beat brute force, ``_index.judge``; brute force elsewhere). A speed
        setting that never changes a result: every search finds the same neighbours in the
        same order.
    """

    kind: Literal["llr"] = "llr"
    learning_rate: float = 0.1
    lam: float = 0.0
    memory_size: int = 2000
    neighbours: int = 20
    distance_weights: tuple[float, ...] = ()
    translation_weight: float = 1.0
    nearest_fallback: bool = True
    score: Literal["distance", "residual"] = "distance"
    rcond: float = RCOND
    cache_size: int = 4
    search: Literal["auto", "brute", "index"] = "auto"

    TUNED: ClassVar[tuple[str, ...]] = ("neighbours",)

    def check(self) -> None:
        super().check()
        self.need(self.memory_size >= 1, "memory_size", ">= 1")
        self.need(1 <= self.neighbours <= self.memory_size, "neighbours", "in [1, memory_size]")
        self.need(all(w >= 0 for w in self.distance_weights), "distance_weights", ">= 0")
        self.need(self.translation_weight > 0, "translation_weight", "> 0")
        self.need(0 <= self.rcond < 1, "rcond", "in [0, 1)")
        self.need(self.cache_size >= 0, "cache_size", ">= 0")

    def build(self, cls: type, shape: Shape) -> Any:
        weights = self.distance_weights or None
        if weights is not None and len(weights) != shape.in_dim:
            raise ConfigError(
                f"{shape.name}.distance_weights must give one weight per input "
                f"({shape.in_dim}), got {list(weights)}"
            )
        return cls(
            shape.in_dim,
            shape.out_dim,
            memory_size=self.memory_size,
            neighbours=self.neighbours,
            learning_rate=self.learning_rate,
            trace_decay=shape.gamma * self.lam,
            distance_weights=weights,
            angle_dims=shape.wrapped,
            output_bounds=shape.output_bounds,
            nearest_fallback=self.nearest_fallback,
            score=self.score,
            rcond=self.rcond,
            cache_size=self.cache_size,
            search=self.search,
        )

    def carry_over(
        self,
        inputs: int,
        episode_ratio: float,
        memory_factor: float = 1.0,
        translation_weight: float = 1.0,
    ) -> None:
        """The same number of episodes remembered, times ``memory_factor`` (N' = N *
        episode_ratio * memory_factor), at least 2 (d + 1) neighbours for d inputs (twice a
        local linear fit's unknowns); the distance weights come from the new task
        (``resolve``), translational inputs at ``translation_weight`` of 1 / span."""
        self.memory_size = max(1, round(self.memory_size * episode_ratio * memory_factor))
        self.neighbours = min(self.memory_size, max(self.neighbours, 2 * (inputs + 1)))
        self.distance_weights = ()
        self.translation_weight = float(translation_weight)

    def resolve(
        self,
        name: str,
        low: np.ndarray,
        high: np.ndarray,
        translation: np.ndarray | None = None,
    ) -> None:
        """Distance weights 1 / span per input, where empty; ``translation_weight`` / span
        for the inputs ``translation`` flags."""
        if not self.distance_weights:
            flags = np.zeros(low.size, np.bool_) if translation is None else translation
            share = np.where(flags, self.translation_weight, 1.0)
            self.distance_weights = tuple((share / (high - low)).tolist())
