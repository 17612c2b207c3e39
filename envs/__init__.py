"""dm-control tasks over MJCF plants: this package's, the suite's and a user's, by one name.

``make("pendulum/swingup")``, ``make("dm_control:cartpole/balance")`` and
``make("mjcf:plant.xml")`` (or ``load_mjcf("plant.xml")``) build them (``envs.registry``).
``envs`` imports nothing of ``mlac``: it states what a model-based agent needs to know of a
task (``ModelInfo``, ``flatten_observation``) and ``mlac.spec`` adapts to it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from envs._gl import select_backend

select_backend()  # must precede the first dm_control import

from envs import cartpole, pendulum, registry  # noqa: E402
from envs.environment import Environment, ModelInfo, flatten_observation, model_info  # noqa: E402
from envs.mjcf import load_mjcf  # noqa: E402
from envs.wrappers import ActionRepeat  # noqa: E402

if TYPE_CHECKING:
    from dm_control.rl import control

_DOMAINS = {"cartpole": cartpole, "pendulum": pendulum}

__all__ = [
    "ALL_TASKS",
    "ActionRepeat",
    "Environment",
    "ModelInfo",
    "flatten_observation",
    "load",
    "load_mjcf",
    "make",
    "model_info",
    "names",
]

ALL_TASKS: tuple[tuple[str, str], ...] = tuple(
    (domain, task) for domain in sorted(_DOMAINS) for task in _DOMAINS[domain].SUITE
)


def load(
    domain_name: str,
    task_name: str,
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
) -> Environment:
    """Returns an environment from a domain and a task, like ``dm_control.suite.load``.

    Args:
      domain_name: A domain, e.g. ``"pendulum"``.
      task_name: A task of that domain, e.g. ``"swingup"``.
      task_kwargs: Keyword arguments of the task's factory (e.g. ``time_limit``,
        ``initial_state``, ``state_weights``, ``input_weight``, ``random``).
      environment_kwargs: Keyword arguments of the environment (e.g. ``n_sub_steps``).

    Raises:
      ValueError: For an unknown domain, task or task keyword, naming the valid choices.
    """
    if domain_name not in _DOMAINS:
        raise ValueError(
            f"unknown domain {domain_name!r}; available domains: {', '.join(sorted(_DOMAINS))}"
        )
    suite = _DOMAINS[domain_name].SUITE
    if task_name not in suite:
        raise ValueError(
            f"unknown task {task_name!r} of domain {domain_name!r}; "
            f"available tasks: {', '.join(sorted(suite))}"
        )
    factory = suite[task_name]
    task_kwargs = dict(task_kwargs or {})
    registry.check_keywords(
        "task", task_kwargs, registry.factory_keywords(factory), f"{domain_name}/{task_name}"
    )
    return factory(environment_kwargs=environment_kwargs, **task_kwargs)


def make(
    name: str, task_kwargs: dict | None = None, environment_kwargs: dict | None = None
) -> control.Environment:
    """The environment of a name: ``DOMAIN/TASK`` (this package's, ``ALL_TASKS``),
    ``dm_control:DOMAIN/TASK`` (``dm_control.suite``) or ``mjcf:PATH`` (``load_mjcf``).

    Args:
      name: The environment's name (``envs.registry``).
      task_kwargs: Keyword arguments of the task (e.g. ``time_limit``, ``random``).
      environment_kwargs: Keyword arguments of the environment (e.g. ``control_timestep``).

    Raises:
      ValueError: For a bad name, an unknown task or keyword, or a model that cannot be
        used; one message naming what is wrong and what is allowed.
    """
    parsed = registry.parse(name)
    if parsed.source == "mjcf":
        return load_mjcf(parsed.path, environment_kwargs=environment_kwargs, **(task_kwargs or {}))
    if parsed.source == "dm_control":
        return registry.load_suite(parsed.domain, parsed.task, task_kwargs, environment_kwargs)
    return load(parsed.domain, parsed.task, task_kwargs, environment_kwargs)


def names() -> tuple[str, ...]:
    """Every task name ``make`` knows without a model file: this package's, then the suite's."""
    return tuple(f"{d}/{t}" for d, t in ALL_TASKS) + registry.suite_tasks()
