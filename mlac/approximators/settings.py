"""What every approximator's settings share, and the rules each kind's settings class owns."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from mlac.settings import Settings

__all__ = ["ApproximatorConfig", "Shape"]


@dataclass(frozen=True)
class Shape:
    """What a role asks of its approximator (``mlac.agents.factory.ROLE_SHAPES``).

    Attributes:
      name: The role, for error messages ("critic", "actor", ...).
      angle_dims: Bool per input: angles.  A process model's inputs are the state followed
        by the action; ``action_low``/``action_high`` then give the action inputs' ranges.
      out_dim: Number of outputs.
      gamma: Discount; the traces decay by ``gamma * lam``.
      action_low: Bounds of the trailing action inputs, or None (no action inputs).
      action_high: As ``action_low``.
      output_bounds: Output bounds (the actor's saturation), or None.
      periodic: Whether the approximator treats the angle inputs as periodic (wrapped
        differences); False passes them as plain inputs.
    """

    name: str
    angle_dims: np.ndarray
    out_dim: int
    gamma: float
    action_low: np.ndarray | None = None
    action_high: np.ndarray | None = None
    output_bounds: tuple[np.ndarray, np.ndarray] | None = None
    periodic: bool = True

    @property
    def in_dim(self) -> int:
        """Number of inputs."""
        return int(self.angle_dims.size)

    @property
    def wrapped(self) -> np.ndarray:
        """The inputs the approximator wraps as angles (none unless ``periodic``)."""
        return self.angle_dims if self.periodic else np.zeros(self.in_dim, np.bool_)


@dataclass
class ApproximatorConfig(Settings):
    """The fields every approximator has; a kind's class (``RBFConfig``, ``LLRConfig``) adds
    its own and the rules that belong to the kind.

    Attributes:
      kind: The kind's registered name (``mlac.registry``).
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per step.
    """

    kind: str = ""
    learning_rate: float = 0.1
    lam: float = 0.0

    #: The kind's fields Table I tunes besides the learning rate (what ``mlac sensitivity``
    #: deviates by default).
    TUNED: ClassVar[tuple[str, ...]] = ()

    def check(self) -> None:
        self.need_finite("learning_rate", 0)
        self.need(0 <= self.lam <= 1, "lam", "in [0, 1]")

    def build(self, cls: type, shape: Shape) -> Any:
        """An instance of ``cls`` (the kind's fast or reference class) for a role's shape.

        Raises:
          ConfigError: When the settings do not fit the role's dimensions.
        """
        raise NotImplementedError

    def as_reward_model(self) -> ApproximatorConfig:
        """These settings (a process model's) as those of a learned reward model r(x, u),
        which has the process model's input (x, u): a copy by default."""
        return copy.deepcopy(self)

    def carry_over(
        self,
        inputs: int,
        episode_ratio: float,
        memory_factor: float = 1.0,
        translation_weight: float = 1.0,
    ) -> None:
        """Moves settings tuned on the paper's pendulum to a task with ``inputs`` inputs
        for this role and episodes ``episode_ratio`` times as long (``mlac.defaults``); empties
        the sizes ``resolve`` then fills from the task.  ``memory_factor`` and
        ``translation_weight`` are the rules of a memory-based kind (``mlac.defaults.Rules``).
        Nothing by default."""

    def resolve(
        self,
        name: str,
        low: np.ndarray,
        high: np.ndarray,
        translation: np.ndarray | None = None,
    ) -> None:
        """Fills what the task implies and these settings leave empty, from the inputs'
        finite ranges [low, high] and the inputs that are translational (``translation``,
        ``mlac.defaults.resolve``).  Nothing by default."""
