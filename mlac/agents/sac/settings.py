"""The settings of the standard actor-critic (SAC, the paper's Section III-A)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from mlac.agents.settings import AgentConfig


@dataclass
class SACConfig(AgentConfig):
    """SAC's settings.

    Attributes:
      update_order: "algorithm1": the next action comes from the actor before its update
        (the paper's Algorithm 1, line 9); "code": after it (the authors' code).
    """

    update_order: Literal["algorithm1", "code"] = "algorithm1"
