"""Typed configuration: dataclasses with defaults, Table I presets, TOML and dotted overrides."""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ALGORITHMS = ("sac", "mlac", "rmac")
APPROXIMATORS = ("rbf", "llr")
TUNINGS = ("quick", "best")


class ConfigError(ValueError):
    """A configuration names a field that does not exist or gives it a bad value."""


@dataclass
class RBFConfig:
    """A normalized RBF network (the paper's eqs. (6)-(7)).

    Attributes:
      kind: Always "rbf".
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per step.
      centres: Number of centres per input dimension (state dimensions, then the action
        dimensions for a process model).
      isect: Height at which neighbouring Gaussians intersect, in (0, 1).
      lower: Outer centres per input dimension, low side; empty: angles at -pi, actions at
        the action bound, any other dimension must be given.
      upper: Outer centres, high side (as ``lower``).
      wrap_angles: Wrap angle inputs to [-pi, pi) before computing features (the authors'
        code does not).
    """

    kind: Literal["rbf"] = "rbf"
    learning_rate: float = 0.1
    lam: float = 0.0
    centres: tuple[int, ...] = (10, 10)
    isect: float = 0.5
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    wrap_angles: bool = True


@dataclass
class LLRConfig:
    """Local linear regression on a memory of samples (the paper's Section IV-B).

    Attributes:
      kind: Always "llr".
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per update.
      memory_size: N, the number of samples kept.
      neighbours: k, the number of nearest neighbours of a local fit.
      distance_weights: Weights of the L1 distance per input dimension; empty: all ones.
      nearest_fallback: Fall back to the nearest neighbour outside the neighbours' bounding
        box (libacrl's "robust" flag).
      score: Redundancy score deciding which sample a full memory replaces: "distance"
        (mean neighbour distance) or "residual" (squared fit error).
      rcond: Relative singular-value cut-off of the local fits (in the distance metric's
        units); guards against unbounded slopes from near-collinear neighbours.
      cache_size: Neighbour lists kept for repeated queries, repaired on every insertion:
        a speed setting that never changes a result (0: no cache). Not the authors' stale
        cache (libacrl Sec. 9.8).
    """

    kind: Literal["llr"] = "llr"
    learning_rate: float = 0.1
    lam: float = 0.0
    memory_size: int = 2000
    neighbours: int = 20
    distance_weights: tuple[float, ...] = ()
    nearest_fallback: bool = True
    score: Literal["distance", "residual"] = "distance"
    rcond: float = 1e-5
    cache_size: int = 4


ApproximatorConfig = RBFConfig | LLRConfig


@dataclass
class ExplorationConfig:
    """Gaussian exploration added to the policy action.

    Attributes:
      sigma: Standard deviation of each draw.
      interval: A fresh draw every ``interval`` steps (k mod interval == 0) and zero in
        between (the authors' code: 3); 1 is the paper's Algorithm 1 literally.
    """

    sigma: float = 1.0
    interval: int = 3


@dataclass
class AgentConfig:
    """Options shared by SAC, MLAC and RMAC, and the choices the paper leaves open.

    Attributes:
      algo: "sac", "mlac" or "rmac".
      gamma: Discount factor.
      exploration: The exploration schedule.
      update_order: "algorithm1": the next action comes from the actor before its update
        (the paper's Algorithm 1); "code": after it (the authors' code).
      mlac_gradient: "reward": the actor gradient is d/du [r(x, u) + gamma V(f(x, u))] at the
        policy action (the authors' code); "eq3": eq. (3) literally, dV/dx' df/du.
      mlac_gradient_at: The policy action at which MLAC's gradient is taken: "current": the
        output of the actor being updated, pi_theta_k(x_k) (Algorithm 1, line 10: the
        gradient of the current actor); "selected": the action selected for x_k, which under
        ``update_order = "algorithm1"`` came from the actor before its previous update.  The
        two coincide under ``update_order = "code"``.
      saturation_threshold: Fraction of the action bound beyond which MLAC zeroes the
        process model's input Jacobian (the code: 0.92).
      zero_gradient_near_bounds: Where MLAC zeroes it: "rbf" (only for an RBF process
        model, the paper), "always", "never".
      rmac_reference: "fresh": eq. (5) with R(x_k) after the last reference update;
        "stale": the value from the previous step (the code).
      rmac_inverse: "taylor": RMAC's action from the first-order Taylor inverse of the
        process model around (x_k, u_{k-1}), as an increment on u_{k-1} (the paper);
        "code": the authors' LLR variant, the model around (x_{k-1}, u_{k-1}) solved for
        the absolute action (libacrl.md §9.9).
      greedy_final_episode: The last episode of an experiment runs without exploration (and
        without actor or reference-model updates).
    """

    algo: Literal["sac", "mlac", "rmac"] = "mlac"
    gamma: float = 0.97
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    update_order: Literal["algorithm1", "code"] = "algorithm1"
    mlac_gradient: Literal["reward", "eq3"] = "reward"
    mlac_gradient_at: Literal["current", "selected"] = "current"
    saturation_threshold: float = 0.92
    zero_gradient_near_bounds: Literal["rbf", "always", "never"] = "rbf"
    rmac_reference: Literal["fresh", "stale"] = "fresh"
    rmac_inverse: Literal["taylor", "code"] = "taylor"
    greedy_final_episode: bool = True


@dataclass
class ExperimentConfig:
    """One learning experiment: a task, an agent and its approximators.

    Attributes:
      domain: Domain name for ``envs.load``.
      task: Task name for ``envs.load``.
      task_kwargs: Keyword arguments of the task.
      environment_kwargs: Keyword arguments of the environment (e.g. ``n_sub_steps``).
      episodes: Episodes per learning experiment.
      agent: The algorithm and its options.
      critic: The critic V(x).
      actor: The actor pi(x) (SAC, MLAC).
      process: The process model f(x, u) (MLAC, RMAC).
      reference: The reference model R(x) (RMAC).
    """

    domain: str = "pendulum"
    task: str = "swingup"
    task_kwargs: dict[str, Any] = field(default_factory=dict)
    environment_kwargs: dict[str, Any] = field(default_factory=dict)
    episodes: int = 600
    agent: AgentConfig = field(default_factory=AgentConfig)
    critic: RBFConfig | LLRConfig = field(default_factory=LLRConfig)
    actor: RBFConfig | LLRConfig = field(default_factory=LLRConfig)
    process: RBFConfig | LLRConfig = field(default_factory=LLRConfig)
    reference: RBFConfig | LLRConfig = field(default_factory=LLRConfig)


# --------------------------------------------------------------------------- presets

PI = math.pi
_STATE_LOWER, _STATE_UPPER = (-PI, -8 * PI), (PI, 8 * PI)  # the paper's outer centres
_ACTION_BOUND = 3.0
_W_STATE, _W_PROCESS = (1.0, 0.1), (1.0, 0.1, 1.0)  # libacrl's LLR distance weights
_CRITIC_LAMBDA = 0.65

# Table I of the paper, one row per (algorithm, approximator, tuning): the actor (or
# reference model) and the critic as (alpha, N or RBF grid, k or isect), the process model
# as (alpha, RBF grid, isect) for RBF.  ../shared/paper/table-1.md.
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


def preset(algo: str, approx: str, tuning: str = "quick") -> ExperimentConfig:
    """The Table I configuration of an algorithm, approximator and tuning.

    Parameters the paper does not give are the authors' code's (libacrl.md §3): gamma 0.97,
    critic lambda 0.65 (actor, process and reference 0), exploration N(0, 1) every third
    step, the LLR process model N = 100, k = 10, alpha = 0, residual score, no fallback.

    Raises:
      ConfigError: For an unknown algorithm, approximator or tuning.
    """
    _choice("algo", algo, ALGORITHMS)
    _choice("approx", approx, APPROXIMATORS)
    _choice("tuning", tuning, TUNINGS)
    row = TABLE_I[(algo, approx, tuning)]
    make = _rbf if approx == "rbf" else _llr
    config = ExperimentConfig(agent=AgentConfig(algo=algo))
    config.critic = make(*row["critic"], lam=_CRITIC_LAMBDA)
    policy = row.get("actor", row.get("reference"))
    config.actor = make(*policy)
    config.reference = make(*policy)
    if approx == "rbf":
        config.process = _rbf(*row["process"]) if "process" in row else _rbf(0.5, (10, 10, 10), 0.7)
    else:
        config.process = LLRConfig(
            learning_rate=0.0,
            memory_size=100,
            neighbours=10,
            distance_weights=_W_PROCESS,
            nearest_fallback=False,
            score="residual",
        )
    return config


def _choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ConfigError(f"unknown {name} {value!r}; allowed: {', '.join(allowed)}")


# --------------------------------------------------------------------------- conversion


#: Fields that change how fast an experiment runs, never its results: the digest that
#: identifies a configuration's results (``mlac.results.config_hash``) leaves them out.
SPEED_ONLY_FIELDS = frozenset({"cache_size"})


def to_dict(config: Any) -> dict[str, Any]:
    """A configuration as plain JSON-compatible data (tuples become lists)."""
    return json.loads(json.dumps(dataclasses.asdict(config)))


def from_dict(data: dict[str, Any], base: ExperimentConfig | None = None) -> ExperimentConfig:
    """Builds an ``ExperimentConfig`` from nested data (a TOML file, a saved config.json).

    Fields not given keep the values of ``base`` (default: ``ExperimentConfig()``).  An
    approximator table may change ``kind``; its other fields then start from that kind's
    defaults.

    Raises:
      ConfigError: For a field that does not exist or a value of the wrong type or range.
    """
    copy = from_plain(
        to_dict(base if base is not None else ExperimentConfig()), ExperimentConfig, ""
    )
    return _merge(copy, data, "")


def _merge(obj: Any, data: dict[str, Any], prefix: str) -> Any:
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix.rstrip('.') or 'config'} must be a table, got {data!r}")
    if isinstance(obj, RBFConfig | LLRConfig) and data.get("kind", obj.kind) != obj.kind:
        kinds = {"rbf": RBFConfig, "llr": LLRConfig}
        _choice(f"{prefix}kind", data["kind"], tuple(kinds))
        obj = kinds[data["kind"]]()
    hints = typing.get_type_hints(type(obj))
    names = [f.name for f in dataclasses.fields(obj)]
    for key, value in data.items():
        if key not in names:
            raise ConfigError(
                f"unknown configuration field '{prefix}{key}'; fields of "
                f"{prefix.rstrip('.') or 'the experiment'}: {', '.join(names)}"
            )
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            setattr(obj, key, _merge(current, value, f"{prefix}{key}."))
        else:
            setattr(obj, key, _coerce(value, hints[key], f"{prefix}{key}"))
    validate(obj, prefix)
    return obj


def from_plain(data: dict[str, Any], cls: type, prefix: str) -> Any:
    """Inverse of ``to_dict`` for a dataclass type (kinds resolved by their ``kind`` field)."""
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name not in data:
            continue
        value, hint = data[f.name], hints[f.name]
        target = _dataclass_of(hint, value)
        if target is not None:
            kwargs[f.name] = from_plain(value, target, f"{prefix}{f.name}.")
        else:
            kwargs[f.name] = _coerce(value, hint, f"{prefix}{f.name}")
    return cls(**kwargs)


def _dataclass_of(hint: Any, value: Any) -> type | None:
    options = typing.get_args(hint) if _is_union(hint) else (hint,)
    classes = [o for o in options if dataclasses.is_dataclass(o)]
    if not classes:
        return None
    if len(classes) == 1:
        return classes[0]
    kind = value.get("kind") if isinstance(value, dict) else None
    for c in classes:
        if c().kind == kind:
            return c
    raise ConfigError(f"approximator kind {kind!r} unknown; allowed: rbf, llr")


def _is_union(hint: Any) -> bool:
    return typing.get_origin(hint) in (typing.Union, types.UnionType)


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
            raise ConfigError(f"{name} must be true or false, got {value!r}")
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
        need(len(obj.centres) > 0 and all(c >= 2 for c in obj.centres), "centres", "counts >= 2")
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
        need(0 < obj.saturation_threshold <= 1, "saturation_threshold", "in (0, 1]")
    if isinstance(obj, ExperimentConfig):
        need(obj.episodes >= 1, "episodes", ">= 1")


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


def field_names(config: Any, prefix: str = "") -> list[str]:
    """Every field's dotted name, e.g. ``agent.exploration.sigma``."""
    names = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            names.extend(field_names(value, f"{prefix}{f.name}."))
        else:
            names.append(f"{prefix}{f.name}")
    return names
