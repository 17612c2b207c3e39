"""The switching agent's presets, from Table I's rows (the paper's Section VI: "combine the
quick learning of RMAC/LLR with the good performance of MLAC/LLR")."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mlac import registry
from mlac.config.schema import blank

if TYPE_CHECKING:
    from mlac.config.schema import ExperimentConfig


def preset(approx: str, tuning: str) -> ExperimentConfig:
    """The switching agent for an approximator (a kind, or a mix ``"A+B"``) and a tuning:
    what acts first is quick RMAC's (its critic, reference model and process model: Table I's
    quick RMAC row, the steepest start), what acts after the switch is MLAC's of ``tuning``
    (its actor and its zeroing of df/du near the bounds, which follows the process model's
    kind as in MLAC's presets); the critic and the process model carry over."""
    from mlac.config.table_i import preset as table_i_preset

    rmac = table_i_preset("rmac", approx, "quick")
    mlac = table_i_preset("mlac", approx, tuning)
    config = blank("switch", registry.mix_parts(approx)[0])
    config.critic, config.reference, config.process = rmac.critic, rmac.reference, rmac.process
    config.actor = mlac.actor
    config.agent.zero_gradient_near_bounds = mlac.agent.zero_gradient_near_bounds
    return config
