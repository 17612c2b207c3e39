"""A run's learning curve (``curve.png`` of ``mlac train``): the mean return over its seeds with
the 95 % band, and its task's yardsticks measured on the same seeds."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from mlac import registry
from mlac.app import yardsticks
from mlac.app.plots import learning_curve

#: The x axes a curve can have: episodes, or minutes of simulated time (the paper's figures:
#: each episode is its length times the task's control step).
X_AXES = ("episode", "minutes")


def x_axis(config: object, axis: str = "episode") -> tuple[float, str]:
    """(x per episode, the axis' label) of ``axis`` ("episode" or "minutes").

    Raises:
      ValueError: For another axis.
    """
    if axis == "episode":
        return 1.0, "episode"
    if axis == "minutes":
        return yardsticks.episode_seconds(config) / 60.0, "simulated time (minutes)"
    raise ValueError(f"unknown x axis {axis!r}; allowed: {', '.join(X_AXES)}")


def title(config) -> str:
    """E.g. "MLAC-LLR on pendulum/swingup" (the registry's labels); a model file by its name,
    "SAC-RBF on mjcf:plant.xml", not by the absolute path the resolved configuration holds."""
    import envs

    algo = registry.algorithm(config.algo).label
    approx = registry.approximator(config.critic.kind).label
    env = config.env
    if envs.registry.parse(env).source == "mjcf":
        env = f"{envs.registry.MJCF_PREFIX}{Path(envs.registry.parse(env).path).name}"
    return f"{algo}-{approx} on {env}"


def write_curve(
    path: str | Path,
    config,
    returns: Mapping[int, np.ndarray],
    axis: str = "episode",
) -> Path | None:
    """Writes the curve of the seeds that finished every episode (None, and nothing written,
    where none did), with doing nothing, random actions and, where known, the optimum of
    the configuration's task, measured on the run's seeds (``mlac.app.yardsticks``)."""
    complete = [np.asarray(r) for _, r in sorted(returns.items()) if len(r) == config.episodes]
    if not complete:
        return None
    sticks = yardsticks.measure(config, sorted(returns))
    scale, label = x_axis(config, axis)
    name = title(config)
    return learning_curve(
        {name: np.stack(complete)},
        path,
        title=name,
        x_scale=scale,
        x_label=label,
        yardsticks=sticks.lines(),
    )
