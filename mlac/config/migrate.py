"""Configurations of earlier versions: old field names pointed to their new ones, old files
upgraded for loading.

Each algorithm's settings class states its own history (``RENAMED``: old agent field ->
new; ``upgrade_agent``: how an old agent table becomes its own; ``BEFORE_GREEDY_OPTIONS``:
the options it ran under before the greedy episode's learning was an option); this module
applies them.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

from mlac import registry
from mlac.agents.settings import ROLES
from mlac.errors import ConfigError

__all__ = ["RENAMED", "check_renamed", "renamed_fields", "upgrade"]

#: Top-level names of earlier versions -> their names now.
RENAMED = {"agent.algo": "algo", "domain": "env", "task": "env"}


def renamed_fields() -> dict[str, tuple[str, str | None]]:
    """Every name of an earlier version -> (its name now, the algorithm it belongs to or None)."""
    names: dict[str, tuple[str, str | None]] = {old: (new, None) for old, new in RENAMED.items()}
    for algo in registry.algorithm_names():
        for old, new in registry.algorithm(algo).settings.RENAMED.items():
            names[f"agent.{old}"] = (f"agent.{new}", algo)
    return names


def check_renamed(data: dict[str, Any], algo: str) -> None:
    """Raises one error naming every field of an earlier version in ``data``."""
    renamed = renamed_fields()
    problems = []
    for key, value in data.items():
        old_names = [f"{key}.{k}" for k in value] if isinstance(value, dict) else [key]
        for old in old_names:
            if old not in renamed:
                continue
            new, owner = renamed[old]
            if owner in (None, algo):
                problems.append(f"'{old}' is now '{new}'")
            else:
                problems.append(
                    f"'{old}' is an {registry.algorithm(owner).label} setting (now '{new}'), "
                    f"which a {_label(algo)} configuration does not have: remove it"
                )
    if problems:
        raise ConfigError(
            f"configuration field(s) of an earlier version: {'; '.join(problems)} (each "
            f"algorithm has its own settings)"
        )


def _label(algo: object) -> str:
    try:
        return registry.algorithm(algo).label
    except ConfigError:
        return str(algo).upper()


def upgrade(data: dict[str, Any]) -> dict[str, Any]:
    """A configuration saved by an earlier version (one agent table with ``algo`` and the
    options of all algorithms, all four roles) in the current layout, e.g. to load an old
    agent file; a configuration of the current layout is returned as it is.

    ``domain`` and ``task`` become the environment name ``env`` ("DOMAIN/TASK").  A
    configuration saved before the greedy episode's learning was an option ran under the
    rules of then: ``agent.greedy_learning = "models"`` and each algorithm's
    ``BEFORE_GREEDY_OPTIONS`` (RMAC: ``exploration_steps = "aligned"``).  Each algorithm's
    ``upgrade_agent`` turns the old agent table into its own (MLAC's zeroing rule becomes
    the switch the preset would set).
    """
    data = copy.deepcopy(data)
    if "domain" in data or "task" in data:
        domain, task = data.pop("domain", "pendulum"), data.pop("task", "swingup")
        data["env"] = f"{domain}/{task}"
    agent = data.get("agent")
    if isinstance(agent, dict) and "greedy_learning" not in agent:
        agent["greedy_learning"] = "models"
        settings = _settings(data.get("algo", agent.get("algo")))
        if settings is not None:
            agent.update(settings.BEFORE_GREEDY_OPTIONS)
    if not isinstance(agent, dict) or "algo" not in agent:
        return data
    algo = data["algo"] = agent.pop("algo")
    for old, (new, _) in renamed_fields().items():
        if old.startswith("agent.") and old[6:] in agent:
            agent[new[6:]] = agent.pop(old[6:])
    settings = _settings(algo)
    if settings is None:
        return data
    settings.upgrade_agent(agent, data)
    own = {f.name for f in dataclasses.fields(settings)}
    data["agent"] = {k: v for k, v in agent.items() if k in own}
    for role in ROLES:
        if role not in registry.algorithm(algo).roles:
            data.pop(role, None)
    return data


def _settings(algo: object) -> type | None:
    try:
        return registry.algorithm(algo).settings
    except ConfigError:
        return None
