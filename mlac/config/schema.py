"""The configuration's schema: an experiment's settings, dotted names, merging and coercion.

It imports the settings classes through ``mlac.registry`` and nothing of the agents'
or approximators' implementations (no numba): each settings class validates its own fields
(``mlac.settings.Settings.check``); this module coerces values to the fields' types and
names the field in every message.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from mlac import registry
from mlac.agents.settings import ROLES, AgentConfig
from mlac.approximators.settings import ApproximatorConfig
from mlac.config.migrate import check_renamed
from mlac.errors import ConfigError
from mlac.settings import FieldError, Settings
from mlac.toml import read as read_toml

__all__ = [
    "DEFAULT_ENV",
    "SPEED_ONLY_FIELDS",
    "ExperimentConfig",
    "InputRanges",
    "blank",
    "field_names",
    "from_dict",
    "get_field",
    "load_toml",
    "optional_role_default",
    "set_field",
    "set_where_present",
    "to_dict",
]

#: The environment of the paper (``envs.registry`` names every other).
DEFAULT_ENV = "pendulum/swingup"


def _default_approximator() -> ApproximatorConfig:
    return registry.approximator(registry.DEFAULT_APPROXIMATOR).settings()


@dataclass
class InputRanges(Settings):
    """The range of each element of the flattened state, from which the approximators'
    sizes follow: RBF centre ranges (``lower``/``upper``) and LLR distance weights
    (1 / span) where those are left empty.

    Attributes:
      low: Low side per state element; empty: from the task (``mlac.app.tasks``): a bounded
        observation spec, the task's stated ranges (joint ranges, documented velocity
        bounds), else a seeded warm-up of random actions.
      high: High side, as ``low``.
      warmup_episodes: Episodes of the warm-up that estimates the ranges the task does not
        state (random corner actions held for random durations, seed 0).
      margin: The warm-up's ranges are widened by this fraction of their span on each side.
    """

    low: tuple[float, ...] = ()
    high: tuple[float, ...] = ()
    warmup_episodes: int = 5
    margin: float = 0.5

    def check(self) -> None:
        one_by_one = not self.low or not self.high  # set one, then the other (--set)
        self.need(one_by_one or len(self.low) == len(self.high), "low", "as long as high")
        pairs = zip(self.low, self.high, strict=False)
        self.need(all(h > lo for lo, h in pairs), "high", "above low")
        self.need(self.warmup_episodes >= 1, "warmup_episodes", ">= 1")
        self.need(self.margin >= 0, "margin", ">= 0")


@dataclass
class ExperimentConfig(Settings):
    """One learning experiment: a task, an algorithm with its settings and its approximators.

    Only the roles of ``algo`` are set (``ROLES``); the others are None and left out of
    ``to_dict``, TOML files and ``config.json``.

    Attributes:
      algo: A registered algorithm (``mlac.registry``; the paper's are SAC, MLAC and RMAC);
        chosen with the preset, it fixes the type of ``agent`` and which roles exist.
      env: The environment's name (``envs.make``): ``pendulum/swingup`` (this package's),
        ``dm_control:cartpole/balance`` (the suite's) or ``mjcf:path/to/plant.xml``.
      task_kwargs: Keyword arguments of the task.
      environment_kwargs: Keyword arguments of the environment (e.g. ``n_sub_steps``).
      action_repeat: The agent acts every this many control steps of the environment, the
        action held and the rewards summed (``envs.wrappers.ActionRepeat``); 1 on the
        paper's tasks, carried over elsewhere to the step nearest the paper's 0.03 s.
      episodes: Episodes per learning experiment.
      ranges: The state's input ranges (empty: from the task, see ``InputRanges``).
      agent: The algorithm's settings (its spec's ``settings`` class, e.g. ``MLACConfig``).
      critic: The critic V(x) (every algorithm), the settings of a registered approximator
        kind (``RBFConfig``, ``LLRConfig``, ...).
      actor: The actor pi(x) (SAC, MLAC).
      process: The process model f(x, u) (MLAC, RMAC).
      reference: The reference model R(x) (RMAC).
      reward: The learned reward model r(x, u) (an optional role of MLAC, with
        ``agent.reward_gradient = "learned"``).
    """

    algo: str = registry.DEFAULT_ALGORITHM
    env: str = DEFAULT_ENV
    task_kwargs: dict[str, Any] = field(default_factory=dict)
    environment_kwargs: dict[str, Any] = field(default_factory=dict)
    action_repeat: int = 1
    episodes: int = 600
    ranges: InputRanges = field(default_factory=InputRanges)
    agent: AgentConfig = field(
        default_factory=lambda: registry.algorithm(registry.DEFAULT_ALGORITHM).settings()
    )
    critic: ApproximatorConfig | None = field(default_factory=_default_approximator)
    actor: ApproximatorConfig | None = field(default_factory=_default_approximator)
    process: ApproximatorConfig | None = field(default_factory=_default_approximator)
    reference: ApproximatorConfig | None = None
    reward: ApproximatorConfig | None = None

    def __post_init__(self) -> None:
        spec = registry.algorithm(self.algo)
        settings = spec.settings
        if not isinstance(self.agent, settings):
            raise ConfigError(
                f"the agent settings of algo {self.algo!r} are a {settings.__name__}, got a "
                f"{type(self.agent).__name__}; start from config.blank({self.algo!r}) or "
                f"config.preset({self.algo!r}, ...)"
            )
        present = tuple(role for role in ROLES if getattr(self, role) is not None)
        required = spec.roles
        if present[: len(required)] != required or not set(present[len(required) :]) <= set(
            spec.optional_roles
        ):
            raise ConfigError(
                f"{spec.label} has the roles {', '.join(required)}, this configuration "
                f"{', '.join(present) or 'none'}; start from config.blank({self.algo!r}) or "
                f"config.preset({self.algo!r}, ...)"
            )
        self.check()

    @property
    def roles(self) -> tuple[str, ...]:
        """The approximators of this configuration: ``algo``'s roles, then the optional ones
        it has (MLAC's reward model)."""
        spec = registry.algorithm(self.algo)
        return spec.roles + tuple(r for r in spec.optional_roles if getattr(self, r) is not None)

    def check(self) -> None:
        """Raises ``FieldError`` for a top-level field out of its range."""
        self.need(self.episodes >= 1, "episodes", ">= 1")
        self.need(self.action_repeat >= 1, "action_repeat", ">= 1")
        self.need(isinstance(self.env, str) and self.env != "", "env", "an environment name")


def blank(algo: str, approx: str = registry.DEFAULT_APPROXIMATOR) -> ExperimentConfig:
    """The configuration of ``algo`` with its default settings and the default settings of
    the approximator kind ``approx`` in each of its roles.

    Raises:
      ConfigError: For an unknown algorithm or approximator.
    """
    spec = registry.algorithm(algo)
    kind = registry.approximator(approx).settings
    roles = {role: kind() if role in spec.roles else None for role in ROLES}
    return ExperimentConfig(algo=algo, agent=spec.settings(), **roles)


def optional_role_default(config: ExperimentConfig, role: str) -> ApproximatorConfig:
    """The default of an optional role set by a file: the learned reward model r(x, u), the
    process model's settings as the kind carries them to a reward model
    (``ApproximatorConfig.as_reward_model``), where the configuration has a process model;
    else the default approximator."""
    if role == "reward" and config.process is not None:
        return config.process.as_reward_model()
    return _default_approximator()


# --------------------------------------------------------------------------- conversion


#: Fields that change how fast an experiment runs, never its results: the digest that
#: identifies a configuration's results (``mlac.app.results.config_hash``) leaves them out.
SPEED_ONLY_FIELDS = frozenset({"cache_size", "search"})


def to_dict(config: Any) -> dict[str, Any]:
    """A configuration as plain JSON-compatible data (tuples become lists; the roles an
    algorithm does not have are left out)."""
    data = json.loads(json.dumps(dataclasses.asdict(config)))
    return {k: v for k, v in data.items() if v is not None}


def from_dict(data: dict[str, Any], base: ExperimentConfig | None = None) -> ExperimentConfig:
    """Builds an ``ExperimentConfig`` from nested data (a TOML file, a saved config.json).

    Fields not given keep the values of ``base`` (default: ``blank(data["algo"])``, the
    algorithm's defaults).  An approximator table may change ``kind``; its other fields then
    start from that kind's defaults.  ``algo`` cannot change on top of a base (its preset
    fixes the settings and roles).

    Raises:
      ConfigError: For a field that does not exist (a renamed one: with its new name), a
        role the algorithm does not have, or a value of the wrong type or range.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"a configuration must be a table, got {data!r}")
    algo = data.get("algo", ExperimentConfig.algo if base is None else base.algo)
    check_renamed(data, algo)
    if base is None:
        base = blank(algo)
    elif data.get("algo", base.algo) != base.algo:
        raise ConfigError(
            f"algo is {base.algo!r} in this configuration (its preset fixes the agent's settings "
            f"and roles); start from the {data['algo']!r} preset instead (--algo)"
        )
    return _merge(copy.deepcopy(base), data, "")


def _merge(obj: Any, data: dict[str, Any], prefix: str) -> Any:
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix.rstrip('.') or 'config'} must be a table, got {data!r}")
    if isinstance(obj, ApproximatorConfig) and data.get("kind", obj.kind) != obj.kind:
        try:
            obj = registry.approximator(data["kind"]).settings()
        except ConfigError as e:
            raise ConfigError(f"{prefix}kind: {e}") from None
    hints = typing.get_type_hints(type(obj))
    names = [f.name for f in dataclasses.fields(obj) if getattr(obj, f.name) is not None]
    if isinstance(obj, ExperimentConfig):
        spec = registry.algorithm(obj.algo)
        for key in data:
            if key in spec.optional_roles and getattr(obj, key) is None:
                setattr(obj, key, optional_role_default(obj, key))  # set: its default
                names.append(key)
    for key, value in data.items():
        if isinstance(obj, ExperimentConfig) and key in ROLES and key not in obj.roles:
            raise ConfigError(f"{spec.label} has no {key}; its roles: {', '.join(spec.all_roles)}")
        if key not in names:
            what = prefix.rstrip(".") or "the experiment"
            if isinstance(obj, AgentConfig):
                what += f" ({type(obj).__name__})"
            raise ConfigError(
                f"unknown configuration field '{prefix}{key}'; fields of {what}: {', '.join(names)}"
            )
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            setattr(obj, key, _merge(current, value, f"{prefix}{key}."))
        elif isinstance(current, dict) and isinstance(value, dict):  # task_kwargs: a table
            setattr(obj, key, _merge_table(current, value))
        else:
            setattr(obj, key, _coerce(value, hints[key], f"{prefix}{key}"))
    if isinstance(obj, Settings):
        try:
            obj.check()
        except FieldError as e:
            raise e.within(prefix) from None
    return obj


def _merge_table(current: dict[str, Any], value: dict[str, Any]) -> dict[str, Any]:
    """A table-valued field (``task_kwargs``, ``environment_kwargs``) with ``value``'s keys
    set, the others kept, tables within merged alike: so ``--set task_kwargs.keyframe=down``
    and ``--set task_kwargs.time_limit=8`` give both keys, whatever their order, as a TOML
    file's ``[task_kwargs]`` does."""
    merged = dict(current)
    for key, item in value.items():
        earlier = merged.get(key)
        both = isinstance(earlier, dict) and isinstance(item, dict)
        merged[key] = _merge_table(earlier, item) if both else item
    return merged


#: Values of earlier versions that a field no longer takes, with what to write instead.
_OLD_VALUES = {
    "agent.zero_gradient_near_bounds": (
        " (it is a switch now: the presets set it true for an RBF process model and false for"
        " LLR; 'always' is true, 'never' false)"
    ),
}


def _coerce(value: Any, hint: Any, name: str) -> Any:
    origin = typing.get_origin(hint)
    if origin is Literal:
        allowed = typing.get_args(hint)
        if value not in allowed:
            raise ConfigError(
                f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}"
            )
        return value
    if hint is bool:
        if not isinstance(value, bool):
            hint_text = _OLD_VALUES.get(name, "")
            raise ConfigError(f"{name} must be true or false, got {value!r}{hint_text}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name} must be an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{name} must be a number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} must be a string, got {value!r}")
        return value
    if origin is tuple:
        item = typing.get_args(hint)[0]
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{name} must be a list, got {value!r}")
        return tuple(_coerce(v, item, f"{name}[{i}]") for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{name} must be a table, got {value!r}")
        return dict(value)
    raise ConfigError(f"{name}: unsupported type {hint}")  # pragma: no cover


def load_toml(path: str | Path, base: ExperimentConfig) -> ExperimentConfig:
    """Applies a TOML file's tables and fields on top of ``base``.

    Raises:
      ConfigError: For an unreadable file, a malformed one, or a bad field.
    """
    return from_dict(read_toml(path), base)


def set_field(config: ExperimentConfig, dotted: str, value: Any) -> ExperimentConfig:
    """Returns a copy of ``config`` with the field named by a dotted name set, e.g.
    ``set_field(c, "critic.learning_rate", 0.2)``; a name within a table-valued field sets
    that key and keeps the others (``task_kwargs.keyframe``)."""
    data: dict[str, Any] = {}
    node = data
    *parents, last = dotted.split(".")
    for p in parents:
        node = node.setdefault(p, {})
    node[last] = value
    return from_dict(data, config)


def set_where_present(
    configs: dict[str, ExperimentConfig], overrides: Sequence[tuple[str, Any]]
) -> dict[str, ExperimentConfig]:
    """Each (dotted name, value) of ``overrides`` set in every configuration that has the
    field (``agent.inverse`` changes the RMAC configurations of a study, say).

    Raises:
      ConfigError: When no configuration has the field, or a value is bad.
    """
    configs = dict(configs)
    for name, value in overrides:
        having = [key for key, config in configs.items() if name in field_names(config)]
        if not having:  # no configuration has it: the first one says why
            set_field(next(iter(configs.values())), name, value)
        for key in having:
            configs[key] = set_field(configs[key], name, value)
    return configs


def get_field(config: Any, dotted: str) -> Any:
    """The value of the field named by a dotted name, e.g. ``critic.learning_rate``."""
    for part in dotted.split("."):
        config = getattr(config, part)
    return config


def field_names(config: Any, prefix: str = "") -> list[str]:
    """Every field's dotted name, e.g. ``agent.exploration.sigma``."""
    names = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if value is None:
            continue
        if dataclasses.is_dataclass(value):
            names.extend(field_names(value, f"{prefix}{f.name}."))
        else:
            names.append(f"{prefix}{f.name}")
    return names
