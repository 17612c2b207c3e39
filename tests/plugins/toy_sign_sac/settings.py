"""Sign-SAC's settings."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from mlac.agents.settings import AgentConfig


@dataclass
class SignSACConfig(AgentConfig):
    """Sign-SAC's settings.

    Attributes:
      actor_error: "sign": the actor moves along sign(delta) Delta u; "delta": delta Delta u
        (SAC's eq. (2)).
    """

    actor_error: Literal["sign", "delta"] = "sign"
