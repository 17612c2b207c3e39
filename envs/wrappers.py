"""Action repeat: an agent that acts every R control steps, the action held, rewards summed."""

from __future__ import annotations

import math

import dm_env


class ActionRepeat(dm_env.Environment):
    """Holds each action for ``repeat`` control steps of ``environment``: one step of this
    environment is ``repeat`` of the inner one, its reward their sum (so an episode's return
    is the inner environment's), its discount their product, and its observation the last.

    A task tuned for 0.03 s steps (the paper's) then acts on a 0.01 s suite task every
    0.03 s.  Everything else (``physics``, ``task``, specs) is the inner environment's;
    ``envs.model_info`` gives no reward gradient through a repeat (the task's dr/du is of
    one step's reward).

    Args:
      environment: A dm-control environment.
      repeat: Control steps per action, >= 1.
    """

    def __init__(self, environment: dm_env.Environment, repeat: int) -> None:
        if int(repeat) != repeat or repeat < 1:
            raise ValueError(f"action_repeat must be an integer >= 1, got {repeat!r}")
        self.environment = environment
        self.repeat = int(repeat)
        inner = getattr(environment, "_step_limit", math.inf)
        self._step_limit = math.ceil(inner / self.repeat) if math.isfinite(inner) else inner

    def reset(self) -> dm_env.TimeStep:
        return self.environment.reset()

    def step(self, action) -> dm_env.TimeStep:
        total, discount = 0.0, 1.0
        for _ in range(self.repeat):
            timestep = self.environment.step(action)
            total += float(timestep.reward or 0.0)
            discount *= 1.0 if timestep.discount is None else float(timestep.discount)
            if timestep.last():
                break
        return timestep._replace(reward=total, discount=discount)

    def control_timestep(self) -> float:
        """Seconds per (held) action."""
        return self.repeat * self.environment.control_timestep()

    def action_spec(self):
        return self.environment.action_spec()

    def observation_spec(self):
        return self.environment.observation_spec()

    def __getattr__(self, name: str):  # physics, task, ...: the inner environment's
        if name == "environment":
            raise AttributeError(name)
        return getattr(self.environment, name)
