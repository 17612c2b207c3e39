"""A task's yardsticks: doing nothing, random actions, the optimum and the failure level.

Every generic tool -- ``train``'s curve, a sweep's ranking and failure counts, the quality
benchmark, the study's report -- takes its yardsticks from the task it runs on, never from
the pendulum's constants:

- **doing nothing** (the zero action, clipped into the action box) and **random actions**
  (uniform in the action box, a fresh draw at every step of the agent) are measured by the
  loop of learning (``mlac.app.baselines.baseline_returns``) on the experiments' own seeds:
  one episode per seed, the first episode of that seed's environment;
- **the optimum** J*, where the task has one (``mlac.app.optimum``: the pendulum swing-up at
  its default keywords);
- **the best known return** J_best: the optimum, else the bound of a ``dm_control:`` suite
  task (the suite's rewards lie in [0, 1] per control step, so an episode's return is at most
  its number of control steps: 1000 for the suite's 1000-step tasks), else unknown;
- **the failure level**: a finished experiment whose mean return over its last 50 learning
  episodes lies below it failed.  By ``failure_level``'s rule:

  1. the level the task states itself, a constant of its domain file at the task's default
     keywords (``envs.pendulum.FAILURE_LEVELS``: -1500 for ``pendulum/swingup``, the paper's
     study; rule 2 would give about -2640 there, halfway from random actions' -4524 to
     J* = -748, where the paper's level asks for 80 % of the way: a swing-up that balances);
  2. else halfway from learning nothing to the best known return:
     b + (J_best - b) / 2, b the better mean of doing nothing and random actions over the
     seeds (``dm_control:cartpole/balance``: doing nothing scores about 756 of 1000, so the
     level is about 878; an experiment that does not get halfway from letting the pole fall
     to balancing it all the time failed);
  3. else (no best return known) b itself: an experiment no better than learning nothing
     failed.

- **the success level**, where the task states one (``envs.pendulum.SUCCESS_LEVELS``: -1000,
  swung up and balancing), else None.

The baselines are cached per task and seed: in memory, and on disk as one JSON file per task
(atomic writes) under ``$MLAC_CACHE_DIR/yardsticks``, ``MLAC_CACHE_DIR`` defaulting to
``$XDG_CACHE_HOME/mlac``, else ``~/.cache/mlac``.  A task is keyed by a digest of the fields
that define its environment (``env``, ``task_kwargs``, ``environment_kwargs``,
``action_repeat``), the content of the files that define the task (a ``mjcf:`` model file;
this package's own domain module and model), the versions of MuJoCo and dm-control and
``BASELINE_VERSION``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mlac.app.results import atomic_write_text

#: Bumped when what a baseline measures changes (the policies, the episode): old caches then
#: miss instead of answering.
BASELINE_VERSION = 1
#: The fraction of the way from learning nothing to the best known return below which an
#: experiment failed, for a task that states no failure level of its own (rule 2).
FAILURE_FRACTION = 0.5
#: The environment variable naming the cache folder.
CACHE_ENV = "MLAC_CACHE_DIR"
#: The environment fields of a configuration that define its task.
TASK_FIELDS = ("env", "task_kwargs", "environment_kwargs", "action_repeat")
#: The line style of each yardstick in a figure (matplotlib keywords): told apart by style,
#: not only by the legend.
STYLES: dict[str, dict[str, Any]] = {
    "nothing": {"color": "0.4", "ls": ":", "lw": 1.1},
    "random": {"color": "0.4", "ls": "-.", "lw": 0.9},
    "optimum": {"color": "k", "ls": (0, (8, 3)), "lw": 0.9},
}


@dataclass(frozen=True)
class Task:
    """What defines a task's environment: the fields of ``TASK_FIELDS`` (duck-types as a
    configuration for ``mlac.app.tasks.make_environment``)."""

    env: str = "pendulum/swingup"
    task_kwargs: dict[str, Any] = field(default_factory=dict)
    environment_kwargs: dict[str, Any] = field(default_factory=dict)
    action_repeat: int = 1

    @classmethod
    def of(cls, config: object) -> Task:
        """The task of an ``ExperimentConfig``, a ``Task`` or a saved configuration (a dict
        as in ``config.json``, where absent fields have their defaults)."""
        if isinstance(config, Task):
            return config
        get = config.get if isinstance(config, Mapping) else lambda k, d: getattr(config, k, d)
        return cls(
            str(get("env", cls.env)),
            dict(get("task_kwargs", None) or {}),
            dict(get("environment_kwargs", None) or {}),
            int(get("action_repeat", 1)),
        )

    @property
    def at_defaults(self) -> bool:
        """Whether the task runs as its domain defines it: no task keywords (a ``random``
        seed aside), no environment keywords, no action repeat."""
        keywords = {k for k in self.task_kwargs if k != "random"}
        return not keywords and not self.environment_kwargs and self.action_repeat == 1

    def key(self) -> str:
        """A digest of what determines the task's baselines (``mlac.app.yardsticks``)."""
        data = {
            "task": {k: getattr(self, k) for k in TASK_FIELDS},
            "version": BASELINE_VERSION,
            "packages": _versions(),
        }
        for name, path in _definition_files(self.env).items():
            try:
                data[name] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
            except OSError:
                data[name] = None
        text = json.dumps(data, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True, eq=False)
class Yardsticks:
    """A task's yardsticks on some seeds (see the module's docstring).

    Attributes:
      task: The task.
      seeds: The seeds the baselines were measured on.
      nothing: The return of doing nothing, per seed.
      random: The return of random actions, per seed.
      optimum: The task's optimum J*, or None.
      best: The best known return (the optimum, a suite task's bound), or None.
      failure: The failure level.
      rule: How the failure level was set, in words.
      success: The level the task calls success (the pendulum: swung up), or None.
    """

    task: Task
    seeds: tuple[int, ...]
    nothing: np.ndarray
    random: np.ndarray
    optimum: float | None
    best: float | None
    failure: float
    rule: str
    success: float | None = None

    @property
    def nothing_mean(self) -> float:
        return float(np.mean(self.nothing)) if self.nothing.size else math.nan

    @property
    def random_mean(self) -> float:
        return float(np.mean(self.random)) if self.random.size else math.nan

    def lines(self) -> dict[str, tuple[float, dict[str, Any]]]:
        """The yardsticks a figure draws: label -> (return, line style); doing nothing,
        random actions and, where known, the optimum (``STYLES``)."""
        found = {
            f"doing nothing ({self.nothing_mean:.1f})": (self.nothing_mean, STYLES["nothing"]),
            f"random actions ({self.random_mean:.1f})": (self.random_mean, STYLES["random"]),
        }
        if self.optimum is not None:
            found[f"optimum ({self.optimum:.1f})"] = (self.optimum, STYLES["optimum"])
        return {k: v for k, v in found.items() if math.isfinite(v[0])}


def failure_level(
    nothing: float, random: float, best: float | None = None, stated: float | None = None
) -> tuple[float, str]:
    """The failure level of a task and its rule in words (the module's docstring): the
    ``stated`` level; else ``FAILURE_FRACTION`` of the way from the better of ``nothing``
    and ``random`` (mean returns) to ``best``; else that better baseline itself."""
    if stated is not None:
        return float(stated), "the level the task states"
    base = max(nothing, random)
    if best is not None and math.isfinite(best) and best > base:
        level = base + FAILURE_FRACTION * (best - base)
        return level, (
            f"halfway from learning nothing ({base:.1f}: the better of doing nothing and random "
            f"actions) to the best known return ({best:.1f})"
        )
    return base, (
        f"learning nothing ({base:.1f}: the better of doing nothing and random actions; the "
        "task has no best known return)"
    )


def measure(config: object, seeds: Iterable[int]) -> Yardsticks:
    """The yardsticks of ``config``'s task (an ``ExperimentConfig``, a saved configuration or
    a ``Task``) on ``seeds``, the baselines from the cache where it has them.

    Raises:
      ValueError: For an environment that cannot be built.
    """
    task = Task.of(config)
    seeds = tuple(int(s) for s in seeds)
    nothing = baseline(task, "zero", seeds)
    random = baseline(task, "random", seeds)
    optimum = optimum_of(task)
    best = optimum if optimum is not None else suite_bound(task)
    stated = stated_level(task, "FAILURE_LEVELS")
    level, rule = failure_level(
        float(np.mean(nothing)) if seeds else math.nan,
        float(np.mean(random)) if seeds else math.nan,
        best,
        stated,
    )
    return Yardsticks(
        task,
        seeds,
        nothing,
        random,
        optimum,
        best,
        level,
        rule,
        stated_level(task, "SUCCESS_LEVELS"),
    )


# ----------------------------------------------------------------------------- the task's own


def stated_level(config: object, name: str) -> float | None:
    """The level ``name`` (``FAILURE_LEVELS`` or ``SUCCESS_LEVELS``) that the task's domain
    file states for it (this package's domains, ``envs.<domain>``), at the task's default
    keywords; else None."""
    task = Task.of(config)
    if not task.at_defaults:
        return None
    import envs

    try:
        parsed = envs.registry.parse(task.env)
    except ValueError:
        return None
    if parsed.source != "envs" or (parsed.domain, parsed.task) not in envs.ALL_TASKS:
        return None
    value = getattr(getattr(envs, parsed.domain, None), name, {}).get(parsed.task)
    return None if value is None else float(value)


def optimum_of(config: object) -> float | None:
    """The task's best achievable return J* (``mlac.app.optimum``) where it applies: a task
    it was computed for, at its default keywords; else None."""
    task = Task.of(config)
    if not task.at_defaults:
        return None
    try:
        from mlac.app.optimum import optimum_return
    except ImportError:
        return None
    try:
        value = optimum_return(task.env)
    except ValueError:  # an environment it does not cover
        return None
    return None if value is None else float(value)


def suite_bound(config: object) -> float | None:
    """The largest return of a ``dm_control:`` suite task's episode (its rewards lie in
    [0, 1] per control step: the number of control steps), else None."""
    import envs

    task = Task.of(config)
    try:
        if envs.registry.parse(task.env).source != "dm_control":
            return None
    except ValueError:
        return None
    steps = _timing(task)[3]  # the suite's own control steps, through an action repeat
    return float(round(steps)) if math.isfinite(steps) else None


def episode_seconds(config: object) -> float:
    """Simulated seconds per episode: the environment's control step times its steps per
    episode (the pendulum swing-up: 0.03 s x 100 = 3 s; through an action repeat, the inner
    environment's)."""
    return _timing(Task.of(config))[2]


def episode_steps(config: object) -> int:
    """The agent's steps per episode (an action repeat's held actions counted once)."""
    return int(_timing(Task.of(config))[1])


def environment_steps(config: object) -> int:
    """The environment's control steps per episode, each step an action repeat holds counted
    (the suite's 1000; the budget unit of ``mlac benchmark``)."""
    return int(_timing(Task.of(config))[3])


def _timing(task: Task) -> tuple[float, float, float, float]:
    """(the agent's step in seconds, its steps per episode, simulated seconds per episode,
    the inner environment's control steps per episode, an action repeat's counted each)."""
    import envs
    from mlac.app.tasks import make_environment

    key = ("timing", task.key())
    if key not in _FACTS:
        environment = make_environment(task, 0)
        info = envs.model_info(environment)
        inner = envs.model_info(getattr(environment, "environment", environment))
        seconds = float(inner.control_timestep * inner.step_limit)
        _FACTS[key] = (
            float(info.control_timestep),
            float(info.step_limit),
            seconds,
            float(inner.step_limit),
        )
    return _FACTS[key]


# ----------------------------------------------------------------------------- the cache

_PACKAGE = __name__.partition(".")[0]  # the cache's folder is named after the package
_MEMORY: dict[tuple[str, str, int], float] = {}
_FACTS: dict[tuple[str, str], object] = {}


def cache_dir() -> Path:
    """The folder of the yardsticks' disk cache: ``$MLAC_CACHE_DIR/yardsticks``, else
    ``$XDG_CACHE_HOME/mlac/yardsticks``, else ``~/.cache/mlac/yardsticks``."""
    root = os.environ.get(CACHE_ENV)
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(xdg, _PACKAGE)
    return Path(root) / "yardsticks"


def clear_memory() -> None:
    """Forgets the in-memory cache (the disk cache stays)."""
    _MEMORY.clear()
    _FACTS.clear()


def baseline(config: object, policy: str, seeds: Iterable[int]) -> np.ndarray:
    """The return of ``policy`` ("zero" or "random") per seed on the task, measured by
    ``baseline_returns`` (one episode per seed) where no cache holds it."""
    task = Task.of(config)
    seeds = [int(s) for s in seeds]
    key = task.key()
    missing = [s for s in seeds if (key, policy, s) not in _MEMORY]
    if missing:
        stored = _read(key).get(policy, {})
        for s in missing:
            if str(s) in stored:
                _MEMORY[(key, policy, s)] = float(stored[str(s)])
        missing = [s for s in missing if (key, policy, s) not in _MEMORY]
    if missing:
        from mlac.app.baselines import baseline_returns

        values = baseline_returns(task, policy, missing)[:, 0]
        for s, v in zip(missing, values, strict=True):
            _MEMORY[(key, policy, s)] = float(v)
        _write(key, task, policy, dict(zip(missing, map(float, values), strict=True)))
    return np.array([_MEMORY[(key, policy, s)] for s in seeds], dtype=np.float64)


def _read(key: str) -> dict:
    try:
        data = json.loads((cache_dir() / f"{key}.json").read_text())
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def _write(key: str, task: Task, policy: str, values: dict[int, float]) -> None:
    """Adds ``values`` to the task's cache file, atomically (a reader sees the old file or
    the new one); a cache that cannot be written is skipped (it only saves time)."""
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        data = _read(key)
        data["task"] = {k: getattr(task, k) for k in TASK_FIELDS}
        data["version"] = BASELINE_VERSION
        stored = data.setdefault(policy, {})
        stored.update({str(s): v for s, v in values.items()})
        text = json.dumps(data, indent=1, sort_keys=True, default=repr) + "\n"
        atomic_write_text(folder / f"{key}.json", text)
    except OSError:
        pass


def _definition_files(env: str) -> dict[str, str]:
    """The files that define a task besides its keywords: a ``mjcf:`` model file; for this
    package's own domains, the domain's module and its MJCF model (so that editing either
    invalidates the cache); none for a suite task (its package's version is in the key)."""
    if not isinstance(env, str):
        return {}
    if env.startswith("mjcf:"):
        return {"model": os.path.expanduser(env[len("mjcf:") :])}
    if env.endswith(".xml"):
        return {"model": os.path.expanduser(env)}
    import importlib

    import envs

    try:
        name = envs.registry.parse(env)
        if name.source != "envs":
            return {}
        module = importlib.import_module(f"envs.{name.domain}")
    except (ValueError, ImportError):
        return {}
    model = Path(next(iter(envs.models.__path__))) / f"{name.domain}.xml"
    return {"domain": module.__file__, "model": str(model)}


@functools.lru_cache(maxsize=1)
def _versions() -> dict[str, str]:
    from importlib import metadata

    found = {}
    for package in ("mujoco", "dm-control"):
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[package] = ""
    return found
