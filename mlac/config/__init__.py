"""Typed configuration: an experiment's settings, Table I presets, TOML and dotted overrides.

A leaf of the package: it imports the settings classes (``mlac.registry``) and nothing of
the agents' or approximators' implementations, so ``import mlac.config`` loads no numba.

* ``schema`` -- ``ExperimentConfig``, merging nested data, dotted names, coercion;
* ``table_i`` -- the paper's Table I as named records and ``preset``;
* ``migrate`` -- files of earlier versions.
"""

from __future__ import annotations

from typing import Any

from mlac import registry
from mlac.agents.settings import ROLES as ALL_ROLES
from mlac.approximators.llr.settings import LLRConfig
from mlac.approximators.rbf.settings import RBFConfig
from mlac.approximators.settings import ApproximatorConfig
from mlac.config.migrate import upgrade
from mlac.config.schema import (
    DEFAULT_ENV,
    SPEED_ONLY_FIELDS,
    ExperimentConfig,
    InputRanges,
    blank,
    field_names,
    from_dict,
    get_field,
    load_toml,
    optional_role_default,
    set_field,
    set_where_present,
    to_dict,
)
from mlac.config.table_i import TABLE_I, TUNINGS, preset
from mlac.errors import ConfigError

__all__ = [
    "ALGORITHMS",
    "ALL_ROLES",
    "APPROXIMATORS",
    "DEFAULT_ENV",
    "OPTIONAL_ROLES",
    "ROLES",
    "SPEED_ONLY_FIELDS",
    "TABLE_I",
    "TUNINGS",
    "ApproximatorConfig",
    "ConfigError",
    "ExperimentConfig",
    "InputRanges",
    "LLRConfig",
    "RBFConfig",
    "blank",
    "field_names",
    "from_dict",
    "get_field",
    "load_toml",
    "optional_role_default",
    "preset",
    "set_field",
    "set_where_present",
    "to_dict",
    "upgrade",
]


def __getattr__(name: str) -> Any:
    """The registry's current names (an algorithm registered later is among them):
    ``ALGORITHMS``, ``APPROXIMATORS``, ``ROLES`` and ``OPTIONAL_ROLES`` (name -> roles)."""
    if name == "ALGORITHMS":
        return registry.algorithm_names()
    if name == "APPROXIMATORS":
        return registry.approximator_names()
    if name == "ROLES":
        return {a: registry.algorithm(a).roles for a in registry.algorithm_names()}
    if name == "OPTIONAL_ROLES":
        return {a: registry.algorithm(a).optional_roles for a in registry.algorithm_names()}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
