"""dm-control tasks over the MJCF plants in ``models/``, loaded like ``dm_control.suite``.

``envs`` imports nothing of ``mlac``: it states what a model-based agent needs to know of a
task (``ModelInfo``, ``flatten_observation``) and ``mlac.spec`` adapts to it.
"""

from __future__ import annotations

import inspect

from envs._gl import select_backend

select_backend()  # must precede the first dm_control import

from envs import cartpole, pendulum  # noqa: E402
from envs.environment import Environment, ModelInfo, flatten_observation, model_info  # noqa: E402

_DOMAINS = {"cartpole": cartpole, "pendulum": pendulum}

__all__ = [
    "ALL_TASKS",
    "Environment",
    "ModelInfo",
    "flatten_observation",
    "load",
    "model_info",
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
    allowed = [p for p in inspect.signature(factory).parameters if p != "environment_kwargs"]
    unknown = sorted(set(task_kwargs) - set(allowed))
    if unknown:
        raise ValueError(
            f"unknown task keyword argument(s) {', '.join(unknown)} for {domain_name}/"
            f"{task_name}; allowed: {', '.join(allowed)}"
        )
    return factory(environment_kwargs=environment_kwargs, **task_kwargs)
