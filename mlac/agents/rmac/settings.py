"""The settings of the reference-model actor-critic (RMAC, the paper's Section III-C)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from mlac.agents.settings import AgentConfig


@dataclass
class RMACConfig(AgentConfig):
    """RMAC's settings.

    Attributes:
      reference_error: The error of eq. (5), x_r - x^_{k+1}: "fresh": x^_{k+1} = R(x_k) of
        the current reference model (eq. (5) with Sec. III-C's x^_{k+1} = R_eta_k(x_k));
        "stale": the R(x_k) computed when u_k was chosen, before the last reference update
        (Algorithm 1, lines 12 and 15, as written, and the authors' code).
      inverse: "taylor": the action from the first-order Taylor inverse of the process model
        around (x_k, u_{k-1}), as an increment on u_{k-1} (the paper); "code": the authors'
        LLR variant, the model around (x_{k-1}, u_{k-1}) solved for the absolute action.
      exploration_steps: Which steps explore: "code": the authors' RMAC schedule, the action
        chosen after a step k with k mod interval == 0 (steps 1, 4, ..., 97 of 100 at
        interval 3), and u_0 only in the agent's first episode; "aligned": steps 0, 3, ...,
        99 in every episode, as SAC and MLAC.
    """

    reference_error: Literal["fresh", "stale"] = "fresh"
    inverse: Literal["taylor", "code"] = "taylor"
    exploration_steps: Literal["code", "aligned"] = "code"

    RENAMED: ClassVar[dict[str, str]] = {
        "rmac_reference": "reference_error",
        "rmac_inverse": "inverse",
    }
    BEFORE_GREEDY_OPTIONS: ClassVar[dict[str, Any]] = {"exploration_steps": "aligned"}
