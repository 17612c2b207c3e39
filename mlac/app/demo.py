"""``mlac demo``: one episode of the pendulum under its hand-made swing-up controller."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DemoResult:
    """One demo episode.

    Attributes:
      env: The task's name.
      steps: Its control steps.
      control_timestep: Seconds per step.
      episode_return: The controller's return.
      nothing_return: The return of doing nothing (zero input) from the same start.
      final_angle: The angle at the end, 0 upright.
    """

    env: str
    steps: int
    control_timestep: float
    episode_return: float
    nothing_return: float
    final_angle: float


def run_demo(task: str = "swingup", seed: int = 0) -> DemoResult:
    """Runs one episode of ``pendulum/<task>`` under ``envs.pendulum.energy_pumping_policy``,
    and one of doing nothing from the same start (the task's random state from ``seed``).

    Raises:
      ValueError: For an unknown task.
    """
    from envs.pendulum import energy_pumping_policy

    steps, dt, total, angle = _episode(task, seed, lambda env: energy_pumping_policy(env.physics))
    nothing = _episode(task, seed, lambda env: lambda observation: np.zeros(1))[2]
    return DemoResult(f"pendulum/{task}", steps, dt, total, nothing, angle)


def _episode(task: str, seed: int, controller) -> tuple[int, float, float, float]:
    """(steps, control timestep, return, final angle) of one episode under
    ``controller(environment)``, an observation -> action function."""
    import envs

    env = envs.load("pendulum", task, task_kwargs={"random": seed})
    policy = controller(env)
    timestep, total, steps = env.reset(), 0.0, 0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        total += timestep.reward
        steps += 1
    angle = float(timestep.observation["angle"][0])
    return steps, float(env.control_timestep()), float(total), angle
