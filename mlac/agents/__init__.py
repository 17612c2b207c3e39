"""Agents: one folder per algorithm (``sac``, ``mlac``, ``rmac``), registered in ``mlac.registry``.

Importing this package loads no numba: the fast agents and ``make_agent`` are imported on
first use, so a configuration may import the algorithms' settings classes alone.
"""

from __future__ import annotations

import importlib
from typing import Any

from mlac.agents.settings import AgentConfig, ExplorationConfig

#: Lazily imported names -> their modules (the fast path loads numba).
_LAZY = {
    "Agent": "mlac.agents.base",
    "Exploration": "mlac.agents.base",
    "DivergenceError": "mlac.errors",
    "make_agent": "mlac.agents.factory",
    "make_approximators": "mlac.agents.factory",
    "SAC": "mlac.agents.sac.agent",
    "MLAC": "mlac.agents.mlac.agent",
    "RMAC": "mlac.agents.rmac.agent",
    "SACConfig": "mlac.agents.sac.settings",
    "MLACConfig": "mlac.agents.mlac.settings",
    "RMACConfig": "mlac.agents.rmac.settings",
}

__all__ = ["AgentConfig", "ExplorationConfig", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
