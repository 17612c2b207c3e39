"""Typed configuration: an experiment's settings, Table I presets, TOML and dotted overrides."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from mlac.agents import AGENTS, SETTINGS, AgentConfig, ExplorationConfig, MLACConfig
from mlac.approximators.factory import LLRConfig, RBFConfig
from mlac.errors import ConfigError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "ALGORITHMS",
    "APPROXIMATORS",
    "DEFAULT_ENV",
    "OPTIONAL_ROLES",
    "ROLES",
    "TABLE_I",
    "TUNINGS",
    "ConfigError",
    "ExperimentConfig",
    "InputRanges",
    "LLRConfig",
    "RBFConfig",
    "blank",
    "field_names",
    "from_dict",
    "load_toml",
    "preset",
    "reward_model",
    "set_field",
    "set_where_present",
    "to_dict",
    "upgrade",
]

ALGORITHMS = ("sac", "mlac", "rmac")
APPROXIMATORS = ("rbf", "llr")
TUNINGS = ("quick", "best")
#: The approximators each algorithm has (its roles); a configuration holds only these.
ROLES: dict[str, tuple[str, ...]] = {algo: AGENTS[algo].ROLES for algo in ALGORITHMS}
#: The approximators an algorithm may have besides its roles: MLAC's learned reward model.
OPTIONAL_ROLES: dict[str, tuple[str, ...]] = {
    algo: AGENTS[algo].OPTIONAL_ROLES for algo in ALGORITHMS
}
_ALL_ROLES = ("critic", "actor", "process", "reference", "reward")
#: The environment of the paper (``envs.registry`` names every other).
DEFAULT_ENV = "pendulum/swingup"

#: Names of earlier versions -> (their names now, the algorithm they belong to or None).
RENAMED: dict[str, tuple[str, str | None]] = {
    "agent.algo": ("algo", None),
    "agent.mlac_gradient": ("agent.gradient", "mlac"),
    "agent.mlac_gradient_at": ("agent.gradient_at", "mlac"),
    "agent.rmac_reference": ("agent.reference_error", "rmac"),
    "agent.rmac_inverse": ("agent.inverse", "rmac"),
    "domain": ("env", None),
    "task": ("env", None),
}


@dataclass
class InputRanges:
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


@dataclass
class ExperimentConfig:
    """One learning experiment: a task, an algorithm with its settings and its approximators.

    Only the roles of ``algo`` are set (``ROLES``); the others are None and left out of
    ``to_dict``, TOML files and ``config.json``.

    Attributes:
      algo: "sac", "mlac" or "rmac"; chosen with the preset, it fixes the type of ``agent``
        and which roles exist.
      env: The environment's name (``envs.make``): ``pendulum/swingup`` (this package's),
        ``dm_control:cartpole/balance`` (the suite's) or ``mjcf:path/to/plant.xml``.
      task_kwargs: Keyword arguments of the task.
      environment_kwargs: Keyword arguments of the environment (e.g. ``n_sub_steps``).
      action_repeat: The agent acts every this many control steps of the environment, the
        action held and the rewards summed (``envs.wrappers.ActionRepeat``); 1 on the
        paper's tasks, carried over elsewhere to the step nearest the paper's 0.03 s.
      episodes: Episodes per learning experiment.
      ranges: The state's input ranges (empty: from the task, see ``InputRanges``).
      agent: The algorithm's settings (``SACConfig``, ``MLACConfig`` or ``RMACConfig``).
      critic: The critic V(x) (every algorithm).
      actor: The actor pi(x) (SAC, MLAC).
      process: The process model f(x, u) (MLAC, RMAC).
      reference: The reference model R(x) (RMAC).
      reward: The learned reward model r(x, u) (MLAC with ``agent.reward_gradient =
        "learned"``; optional).
    """

    algo: Literal["sac", "mlac", "rmac"] = "mlac"
    env: str = DEFAULT_ENV
    task_kwargs: dict[str, Any] = field(default_factory=dict)
    environment_kwargs: dict[str, Any] = field(default_factory=dict)
    action_repeat: int = 1
    episodes: int = 600
    ranges: InputRanges = field(default_factory=InputRanges)
    agent: AgentConfig = field(default_factory=MLACConfig)
    critic: RBFConfig | LLRConfig | None = field(default_factory=LLRConfig)
    actor: RBFConfig | LLRConfig | None = field(default_factory=LLRConfig)
    process: RBFConfig | LLRConfig | None = field(default_factory=LLRConfig)
    reference: RBFConfig | LLRConfig | None = None
    reward: RBFConfig | LLRConfig | None = None

    def __post_init__(self) -> None:
        _choice("algo", self.algo, ALGORITHMS)
        settings = SETTINGS[self.algo]
        if not isinstance(self.agent, settings):
            raise ConfigError(
                f"the agent settings of algo {self.algo!r} are a {settings.__name__}, got a "
                f"{type(self.agent).__name__}; start from config.blank({self.algo!r}) or "
                f"config.preset({self.algo!r}, ...)"
            )
        present = tuple(role for role in _ALL_ROLES if getattr(self, role) is not None)
        required = ROLES[self.algo]
        if present[: len(required)] != required or not set(present[len(required) :]) <= set(
            OPTIONAL_ROLES[self.algo]
        ):
            raise ConfigError(
                f"{self.algo.upper()} has the roles {', '.join(required)}, this configuration "
                f"{', '.join(present) or 'none'}; start from config.blank({self.algo!r}) or "
                f"config.preset({self.algo!r}, ...)"
            )

    @property
    def roles(self) -> tuple[str, ...]:
        """The approximators of this configuration: ``algo``'s roles, then the optional ones
        it has (MLAC's reward model)."""
        optional = OPTIONAL_ROLES[self.algo]
        return ROLES[self.algo] + tuple(r for r in optional if getattr(self, r) is not None)


def blank(algo: str) -> ExperimentConfig:
    """The configuration of ``algo`` with default settings and a default LLR in each role.

    Raises:
      ConfigError: For an unknown algorithm.
    """
    _choice("algo", algo, ALGORITHMS)
    roles = {role: LLRConfig() if role in ROLES[algo] else None for role in _ALL_ROLES}
    return ExperimentConfig(algo=algo, agent=SETTINGS[algo](), **roles)


# --------------------------------------------------------------------------- presets

PI = math.pi
_STATE_LOWER, _STATE_UPPER = (-PI, -8 * PI), (PI, 8 * PI)  # the paper's outer centres
_ACTION_BOUND = 3.0
_W_STATE, _W_PROCESS = (1.0, 0.1), (1.0, 0.1, 1.0)  # the authors' LLR distance weights
_CRITIC_LAMBDA = 0.65

# Table I of the paper, one row per (algorithm, approximator, tuning): the actor (or
# reference model) and the critic as (alpha, N or RBF grid, k or isect), the process model
# as (alpha, RBF grid, isect) for RBF.
TABLE_I: dict[tuple[str, str, str], dict[str, tuple]] = {
    ("sac", "rbf", "quick"): {"actor": (0.1, (15, 10), 0.5), "critic": (0.3, (15, 10), 0.5)},
    ("sac", "rbf", "best"): {"actor": (0.05, (20, 10), 0.9), "critic": (0.4, (20, 10), 0.5)},
    ("sac", "llr", "quick"): {"actor": (0.1, 2000, 25), "critic": (0.3, 2000, 25)},
    ("sac", "llr", "best"): {"actor": (0.05, 2000, 20), "critic": (0.3, 1000, 10)},
    ("mlac", "rbf", "quick"): {
        "actor": (0.01, (10, 10), 0.7),
        "critic": (0.15, (10, 10), 0.9),
        "process": (0.9, (10, 10, 10), 0.7),
    },
    ("mlac", "rbf", "best"): {
        "actor": (0.001, (10, 10), 0.7),
        "critic": (0.1, (10, 10), 0.7),
        "process": (0.5, (10, 10, 10), 0.9),
    },
    ("mlac", "llr", "quick"): {"actor": (0.18, 2000, 25), "critic": (0.3, 2000, 20)},
    ("mlac", "llr", "best"): {"actor": (0.12, 2000, 25), "critic": (0.3, 2000, 15)},
    ("rmac", "rbf", "quick"): {
        "reference": (0.7, (15, 10), 0.7),
        "critic": (0.2, (15, 10), 0.5),
        "process": (0.9, (15, 10, 10), 0.7),
    },
    ("rmac", "rbf", "best"): {
        "reference": (0.5, (10, 10), 0.9),
        "critic": (0.15, (10, 10), 0.7),
        "process": (0.7, (10, 10, 10), 0.7),
    },
    ("rmac", "llr", "quick"): {"reference": (0.12, 2000, 25), "critic": (0.3, 2000, 25)},
    ("rmac", "llr", "best"): {"reference": (0.04, 2000, 15), "critic": (0.2, 2000, 15)},
}


def _rbf(alpha: float, centres: tuple[int, ...], isect: float, lam: float = 0.0) -> RBFConfig:
    lower = _STATE_LOWER + (-_ACTION_BOUND,) * (len(centres) - 2)
    upper = _STATE_UPPER + (_ACTION_BOUND,) * (len(centres) - 2)
    return RBFConfig(
        learning_rate=alpha, lam=lam, centres=centres, isect=isect, lower=lower, upper=upper
    )


def _llr(alpha: float, memory: int, k: int, lam: float = 0.0) -> LLRConfig:
    return LLRConfig(
        learning_rate=alpha, lam=lam, memory_size=memory, neighbours=k, distance_weights=_W_STATE
    )


#: The LLR process model of every LLR preset (the authors' code).
_LLR_PROCESS_MODEL = LLRConfig(
    learning_rate=0.0,
    memory_size=100,
    neighbours=10,
    distance_weights=_W_PROCESS,
    nearest_fallback=False,
    score="residual",
)


def preset(algo: str, approx: str, tuning: str = "quick") -> ExperimentConfig:
    """The Table I configuration of an algorithm, approximator and tuning.

    Parameters the paper does not give are the authors' code's: gamma 0.97, critic lambda
    0.65 (actor, process and reference 0), exploration N(0, 1) every third step, the LLR
    process model N = 100, k = 10, alpha = 0, residual score, no fallback.  MLAC zeroes the
    process model's input gradient near the bounds for an RBF process model (the paper).

    Raises:
      ConfigError: For an unknown algorithm, approximator or tuning.
    """
    _choice("algo", algo, ALGORITHMS)
    _choice("approx", approx, APPROXIMATORS)
    _choice("tuning", tuning, TUNINGS)
    row = TABLE_I[(algo, approx, tuning)]
    make = _rbf if approx == "rbf" else _llr
    config = blank(algo)
    if isinstance(config.agent, MLACConfig):
        config.agent.zero_gradient_near_bounds = approx == "rbf"
    config.critic = make(*row["critic"], lam=_CRITIC_LAMBDA)
    for role in ("actor", "reference"):
        if role in config.roles:
            setattr(config, role, make(*row[role]))
    if "process" in config.roles:
        config.process = _rbf(*row["process"]) if approx == "rbf" else copy.copy(_LLR_PROCESS_MODEL)
    return config


def reward_model(config: ExperimentConfig) -> RBFConfig | LLRConfig:
    """The default learned reward model r(x, u) of an MLAC configuration: the process
    model's configuration (its input is the process model's, (x, u)), learning rate 0.5 for
    an RBF (an LLR's memory samples are its targets, learning rate 0)."""
    model = copy.deepcopy(config.process)
    if isinstance(model, RBFConfig):
        model.learning_rate = 0.5
    return model


def _choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ConfigError(f"unknown {name} {value!r}; allowed: {', '.join(allowed)}")


# --------------------------------------------------------------------------- conversion


#: Fields that change how fast an experiment runs, never its results: the digest that
#: identifies a configuration's results (``mlac.app.results.config_hash``) leaves them out.
SPEED_ONLY_FIELDS = frozenset({"cache_size"})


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
    _check_renamed(data, algo)
    if base is None:
        _choice("algo", algo, ALGORITHMS)
        base = blank(algo)
    elif data.get("algo", base.algo) != base.algo:
        raise ConfigError(
            f"algo is {base.algo!r} in this configuration (its preset fixes the agent's settings "
            f"and roles); start from the {data['algo']!r} preset instead (--algo)"
        )
    return _merge(copy.deepcopy(base), data, "")


def _check_renamed(data: dict[str, Any], algo: str) -> None:
    """Raises one error naming every field of an earlier version in ``data``."""
    problems = []
    for key, value in data.items():
        old_names = [f"{key}.{k}" for k in value] if isinstance(value, dict) else [key]
        for old in old_names:
            if old not in RENAMED:
                continue
            new, owner = RENAMED[old]
            if owner in (None, algo):
                problems.append(f"'{old}' is now '{new}'")
            else:
                problems.append(
                    f"'{old}' is an {owner.upper()} setting (now '{new}'), which a "
                    f"{str(algo).upper()} configuration does not have: remove it"
                )
    if problems:
        raise ConfigError(
            f"configuration field(s) of an earlier version: {'; '.join(problems)} (each "
            f"algorithm has its own settings)"
        )


def upgrade(data: dict[str, Any]) -> dict[str, Any]:
    """A configuration saved by an earlier version (one agent table with ``algo`` and the
    options of all three algorithms, all four roles) in the current layout, e.g. to load an
    old agent file; a configuration of the current layout is returned as it is.

    ``domain`` and ``task`` become the environment name ``env`` ("DOMAIN/TASK").  MLAC's
    zeroing rule becomes the switch the preset would set: "rbf" -> whether the process
    model is an RBF, "always" -> true, "never" -> false.  A configuration saved before the
    greedy episode's learning and RMAC's exploration steps were options ran under the rules
    of then: ``agent.greedy_learning = "models"`` and ``agent.exploration_steps = "aligned"``.
    """
    data = copy.deepcopy(data)
    if "domain" in data or "task" in data:
        domain, task = data.pop("domain", "pendulum"), data.pop("task", "swingup")
        data["env"] = f"{domain}/{task}"
    agent = data.get("agent")
    if isinstance(agent, dict) and "greedy_learning" not in agent:
        agent["greedy_learning"] = "models"
        if data.get("algo", agent.get("algo")) == "rmac":
            agent["exploration_steps"] = "aligned"
    if not isinstance(agent, dict) or "algo" not in agent:
        return data
    agent = data["agent"]
    algo = data["algo"] = agent.pop("algo")
    for old, (new, _) in RENAMED.items():
        if old.startswith("agent.") and old[6:] in agent:
            agent[new[6:]] = agent.pop(old[6:])
    zero = agent.pop("zero_gradient_near_bounds", "rbf")
    if algo == "mlac":
        process_kind = data.get("process", {}).get("kind", "llr")
        agent["zero_gradient_near_bounds"] = zero == "always" or (
            zero == "rbf" and process_kind == "rbf"
        )
    if algo in SETTINGS:
        own = {f.name for f in dataclasses.fields(SETTINGS[algo])}
        data["agent"] = {k: v for k, v in agent.items() if k in own}
        for role in _ALL_ROLES:
            if role not in ROLES[algo]:
                data.pop(role, None)
    return data


def _merge(obj: Any, data: dict[str, Any], prefix: str) -> Any:
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix.rstrip('.') or 'config'} must be a table, got {data!r}")
    if isinstance(obj, RBFConfig | LLRConfig) and data.get("kind", obj.kind) != obj.kind:
        kinds = {"rbf": RBFConfig, "llr": LLRConfig}
        _choice(f"{prefix}kind", data["kind"], tuple(kinds))
        obj = kinds[data["kind"]]()
    hints = typing.get_type_hints(type(obj))
    names = [f.name for f in dataclasses.fields(obj) if getattr(obj, f.name) is not None]
    if isinstance(obj, ExperimentConfig):
        for key in data:
            if key in OPTIONAL_ROLES[obj.algo] and getattr(obj, key) is None:
                setattr(obj, key, reward_model(obj))  # an optional role, set: its default
                names.append(key)
    for key, value in data.items():
        if isinstance(obj, ExperimentConfig) and key in _ALL_ROLES and key not in obj.roles:
            raise ConfigError(
                f"{obj.algo.upper()} has no {key}; its roles: "
                f"{', '.join(ROLES[obj.algo] + OPTIONAL_ROLES[obj.algo])}"
            )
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
        else:
            setattr(obj, key, _coerce(value, hints[key], f"{prefix}{key}"))
    validate(obj, prefix)
    return obj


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


def validate(obj: Any, prefix: str = "") -> None:
    """Checks the ranges of one configuration object's fields."""

    def need(ok: bool, name: str, allowed: str) -> None:
        if not ok:
            raise ConfigError(f"{prefix}{name} must be {allowed}, got {getattr(obj, name)!r}")

    if isinstance(obj, RBFConfig | LLRConfig):
        need(obj.learning_rate >= 0 and math.isfinite(obj.learning_rate), "learning_rate", ">= 0")
        need(0 <= obj.lam <= 1, "lam", "in [0, 1]")
    if isinstance(obj, RBFConfig):
        need(all(c >= 2 for c in obj.centres), "centres", "counts >= 2 (empty: from the task)")
        need(obj.feature_budget >= 1, "feature_budget", ">= 1")
        need(0 < obj.isect < 1, "isect", "in (0, 1)")
        need(len(obj.lower) == len(obj.upper), "lower", "as long as upper")
    if isinstance(obj, LLRConfig):
        need(obj.memory_size >= 1, "memory_size", ">= 1")
        need(1 <= obj.neighbours <= obj.memory_size, "neighbours", "in [1, memory_size]")
        need(all(w >= 0 for w in obj.distance_weights), "distance_weights", ">= 0")
        need(0 <= obj.rcond < 1, "rcond", "in [0, 1)")
        need(obj.cache_size >= 0, "cache_size", ">= 0")
    if isinstance(obj, ExplorationConfig):
        need(obj.sigma >= 0 and math.isfinite(obj.sigma), "sigma", ">= 0")
        need(obj.interval >= 1, "interval", ">= 1")
    if isinstance(obj, AgentConfig):
        need(0 <= obj.gamma < 1, "gamma", "in [0, 1)")
        need(obj.reward_scale > 0 and math.isfinite(obj.reward_scale), "reward_scale", "> 0")
    if isinstance(obj, MLACConfig):
        need(0 < obj.saturation_threshold <= 1, "saturation_threshold", "in (0, 1]")
    if isinstance(obj, InputRanges):
        one_by_one = not obj.low or not obj.high  # set one, then the other (--set)
        need(one_by_one or len(obj.low) == len(obj.high), "low", "as long as high")
        need(all(h > lo for lo, h in zip(obj.low, obj.high, strict=False)), "high", "above low")
        need(obj.warmup_episodes >= 1, "warmup_episodes", ">= 1")
        need(obj.margin >= 0, "margin", ">= 0")
    if isinstance(obj, ExperimentConfig):
        need(obj.episodes >= 1, "episodes", ">= 1")
        need(obj.action_repeat >= 1, "action_repeat", ">= 1")
        need(isinstance(obj.env, str) and obj.env != "", "env", "an environment name")


def load_toml(path: str | Path, base: ExperimentConfig) -> ExperimentConfig:
    """Applies a TOML file's tables and fields on top of ``base``.

    Raises:
      ConfigError: For an unreadable file, a malformed one, or a bad field.
    """
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as e:
        raise ConfigError(f"cannot read configuration file {path}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"configuration file {path} is not valid TOML: {e}") from None
    return from_dict(data, base)


def set_field(config: ExperimentConfig, dotted: str, value: Any) -> ExperimentConfig:
    """Returns a copy of ``config`` with the field named by a dotted name set, e.g.
    ``set_field(c, "critic.learning_rate", 0.2)``."""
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
