"""One way to name an environment: this package's tasks, the dm-control suite, MJCF files.

=============================  ==========================================================
name                           environment
=============================  ==========================================================
``pendulum/swingup``           a task of this package (``envs.ALL_TASKS``)
``dm_control:cartpole/swingup``  a task of ``dm_control.suite`` (``SUITE_TASKS``)
``mjcf:path/to/plant.xml``     the generic task over a user's MJCF model (``load_mjcf``);
                               a bare path ending in ``.xml`` means the same
=============================  ==========================================================
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable
from dataclasses import dataclass

from dm_control.rl import control

SUITE_PREFIX = "dm_control:"
MJCF_PREFIX = "mjcf:"
#: The keywords of ``control.Environment`` a suite task's ``environment_kwargs`` may give.
SUITE_ENVIRONMENT_KEYWORDS = ("control_timestep", "n_sub_steps", "flat_observation", "legacy_step")


@dataclass(frozen=True)
class EnvironmentName:
    """A parsed environment name.

    Attributes:
      source: "envs" (this package), "dm_control" (the suite) or "mjcf" (a model file).
      domain: The domain (empty for a model file).
      task: The task (empty for a model file).
      path: The model file (empty otherwise).
    """

    source: str
    domain: str = ""
    task: str = ""
    path: str = ""

    def __str__(self) -> str:
        if self.source == "mjcf":
            return f"{MJCF_PREFIX}{self.path}"
        prefix = SUITE_PREFIX if self.source == "dm_control" else ""
        return f"{prefix}{self.domain}/{self.task}"


def parse(name: str) -> EnvironmentName:
    """Parses an environment name (the forms of this module's docstring).

    Raises:
      ValueError: For a name of none of the three forms.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"an environment name must be a non-empty string, got {name!r}")
    if name.startswith(MJCF_PREFIX) or (name.endswith(".xml") and ":" not in name[:2]):
        path = name[len(MJCF_PREFIX) :] if name.startswith(MJCF_PREFIX) else name
        if not path:
            raise ValueError(f"{name!r} names no model file; write mjcf:path/to/plant.xml")
        return EnvironmentName("mjcf", path=path)
    source = "envs"
    rest = name
    if name.startswith(SUITE_PREFIX):
        source, rest = "dm_control", name[len(SUITE_PREFIX) :]
    domain, slash, task = rest.partition("/")
    if not (slash and domain and task) or "/" in task:
        raise ValueError(
            f"unknown environment name {name!r}; write DOMAIN/TASK (e.g. pendulum/swingup), "
            f"{SUITE_PREFIX}DOMAIN/TASK (e.g. {SUITE_PREFIX}cartpole/swingup) or "
            f"{MJCF_PREFIX}path/to/plant.xml"
        )
    return EnvironmentName(source, domain, task)


def absolute(name: str) -> str:
    """The name with a model file's path made absolute (so that a saved agent finds it
    from any folder); other names unchanged."""
    parsed = parse(name)
    if parsed.source != "mjcf":
        return str(parsed)
    return f"{MJCF_PREFIX}{os.path.abspath(os.path.expanduser(parsed.path))}"


def suite_tasks() -> tuple[str, ...]:
    """The names of every task of ``dm_control.suite``."""
    from dm_control import suite

    return tuple(f"{SUITE_PREFIX}{d}/{t}" for d, t in suite.ALL_TASKS)


def check_keywords(
    what: str, given: dict, allowed: list[str] | tuple[str, ...], name: str = ""
) -> None:
    """Raises one ValueError naming the unknown keywords of ``given`` (the ``what`` keywords
    of environment ``name``) and the allowed ones."""
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        of = f" for {name}" if name else ""
        raise ValueError(
            f"unknown {what} keyword argument(s) {', '.join(unknown)}{of}; allowed: "
            f"{', '.join(allowed) or 'none'}"
        )


def factory_keywords(factory: Callable) -> list[str]:
    """The keyword arguments of a task factory, ``environment_kwargs`` left out."""
    return [p for p in inspect.signature(factory).parameters if p != "environment_kwargs"]


def load_suite(
    domain: str, task: str, task_kwargs: dict | None, environment_kwargs: dict | None
) -> control.Environment:
    """A task of ``dm_control.suite``, with its names and keywords checked.

    Raises:
      ValueError: For an unknown domain, task or keyword, naming the valid ones.
    """
    from dm_control import suite

    if domain not in suite._DOMAINS:
        raise ValueError(
            f"unknown dm_control suite domain {domain!r}; available domains: "
            f"{', '.join(sorted(suite._DOMAINS))}"
        )
    tasks = suite._DOMAINS[domain].SUITE
    name = f"{SUITE_PREFIX}{domain}/{task}"
    if task not in tasks:
        raise ValueError(
            f"unknown task {task!r} of dm_control suite domain {domain!r}; available tasks: "
            f"{', '.join(sorted(tasks))}"
        )
    task_kwargs = dict(task_kwargs or {})
    check_keywords("task", task_kwargs, factory_keywords(tasks[task]), name)
    check_keywords("environment", dict(environment_kwargs or {}), SUITE_ENVIRONMENT_KEYWORDS, name)
    if environment_kwargs:
        task_kwargs["environment_kwargs"] = dict(environment_kwargs)
    try:
        return tasks[task](**task_kwargs)
    except TypeError as e:  # a keyword the task sets itself, or a value of the wrong type
        raise ValueError(f"{name}: {e}") from None
