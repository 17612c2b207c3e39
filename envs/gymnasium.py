"""A Gymnasium view of any environment ``envs.make`` builds, for peers such as Stable-Baselines3.

``make("pendulum/swingup")``, ``make("dm_control:cartpole/swingup")`` or
``make("mjcf:plant.xml")`` returns a ``gymnasium.Env`` over the dm_env environment of that
name (``envs.make``, with ``envs.ActionRepeat`` where ``action_repeat`` > 1):

- observation: ``envs.flatten_observation`` of the dm_env observation (its entries raveled and
  concatenated in the observation dictionary's order, the order of ``envs.ModelInfo``) as
  float32, in a ``Box(-inf, inf)``: the specs state no observation bounds;
- action: a float32 ``Box`` of the action spec's minimum and maximum (a task with an unbounded
  action spec is refused); the action is passed on to the dm_env environment as float64,
  unclipped (MuJoCo clamps a limited control to its ``ctrlrange`` itself);
- ``reset(seed=None, options=None) -> (observation, info)``; the first step's reward of a
  dm_env episode (``None``) is never returned;
- ``step(action) -> (observation, reward, terminated, truncated, info)``: at the dm_env
  episode's last step ``terminated`` where its discount is 0 (a terminal state), else
  ``truncated`` (the time limit); ``info`` holds the step's ``discount``.

Seeds: a dm_env task draws its initial states from its random state (``task.random``, a
``numpy.random.RandomState`` made from ``task_kwargs["random"]``: an int seed, a RandomState,
or none: seeded by the operating system).  ``reset(seed=s)`` seeds that random state with
``s`` (and Gymnasium's own ``np_random``), as Gymnasium's API asks: the episode it starts,
and every later one until the next seed, is the one a task built with
``task_kwargs={"random": s}`` starts with, and ``reset(seed=s)`` twice gives the same
observation.  ``reset()`` without a seed draws on from the random state as it is, so
``task_kwargs["random"]`` alone still seeds a view that is never given a seed (mlac's own
learners seed their tasks that way: ``mlac.app.tasks.task_seed``, ``evaluation_seed``).
Stable-Baselines3 passes its ``seed`` to the first ``reset``, which then decides the initial
states.  Gymnasium's ``check_env`` passes on every task of the benchmark
(``tests/envs/test_gymnasium.py``).

With a CUDA build of torch (which brings Triton), a program that learns on this view with
torch must either set ``MUJOCO_GL=disable`` before it imports ``envs`` (physics needs no
OpenGL) or import ``torch._dynamo`` before ``envs``: the EGL and OSMesa libraries of Mesa load
an LLVM (``libLLVM-15``) that makes a later import of Triton -- by torch's optimizers --
crash with a segmentation fault (seen with torch 2.14.1, Triton 3.8.0).

This module is the only one of ``envs`` that imports Gymnasium (the optional ``peer`` extra);
``import envs`` does not import it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

import envs

__all__ = ["DmEnvView", "make"]


def make(
    name: str,
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
    action_repeat: int = 1,
) -> DmEnvView:
    """The Gymnasium view of the environment ``envs.make(name, task_kwargs,
    environment_kwargs)``, its actions repeated ``action_repeat`` times (``envs.ActionRepeat``).

    Args:
      name: An environment name of ``envs.make``: ``DOMAIN/TASK``, ``dm_control:DOMAIN/TASK``
        or ``mjcf:PATH``.
      task_kwargs: Keyword arguments of the task; ``random`` seeds its initial states until
        ``reset(seed=...)`` seeds them anew (the module's docstring).
      environment_kwargs: Keyword arguments of the environment.
      action_repeat: Control steps per action, >= 1.

    Raises:
      ValueError: For a bad name, task or keyword (``envs.make``), a bad action repeat, or an
        action spec with infinite bounds.
    """
    environment = envs.make(name, task_kwargs, environment_kwargs)
    if action_repeat != 1:
        environment = envs.ActionRepeat(environment, action_repeat)
    return DmEnvView(environment, name)


def _observation_size(spec: Any) -> int:
    if isinstance(spec, Mapping):
        return sum(int(np.prod(s.shape)) for s in spec.values())
    return int(np.prod(spec.shape))


class DmEnvView(gymnasium.Env):
    """A ``gymnasium.Env`` over a dm_env environment (the module's docstring).

    Args:
      environment: A dm_env environment with a bounded action spec.
      name: Its name, for messages.

    Attributes:
      environment: The dm_env environment.
      name: Its name.

    Raises:
      ValueError: For an action spec with infinite (or no) bounds.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, environment, name: str = "environment") -> None:
        self.environment = environment
        self.name = name
        spec = environment.action_spec()
        if not (hasattr(spec, "minimum") and hasattr(spec, "maximum")):
            raise ValueError(f"{name}: the action spec is unbounded; a Box needs bounds")
        low = np.broadcast_to(np.asarray(spec.minimum, np.float64), spec.shape)
        high = np.broadcast_to(np.asarray(spec.maximum, np.float64), spec.shape)
        if not (np.isfinite(low).all() and np.isfinite(high).all()):
            raise ValueError(
                f"{name}: the action spec has infinite bounds (minimum {low.tolist()}, maximum "
                f"{high.tolist()}); a Gymnasium Box action space needs finite ones"
            )
        self._action_shape = tuple(spec.shape)
        self.action_space = spaces.Box(low.astype(np.float32), high.astype(np.float32))
        size = _observation_size(environment.observation_spec())
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
        self._needs_reset = True

    def _observation(self, timestep) -> np.ndarray:
        return envs.flatten_observation(timestep.observation).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        """A new episode: ``(observation, {})``.  ``seed`` (0 <= seed < 2**32) seeds the
        task's random state, and Gymnasium's ``np_random`` (the module's docstring);
        ``options`` are ignored.

        Raises:
          ValueError: For a seed outside [0, 2**32), which a RandomState does not take.
        """
        super().reset(seed=seed)
        if seed is not None:
            if not 0 <= int(seed) < 2**32:
                raise ValueError(f"{self.name}: seed must be in [0, 2**32), got {seed!r}")
            random = getattr(getattr(self.environment, "task", None), "random", None)
            if random is not None:  # a dm-control task's RandomState, seeded in place
                random.seed(int(seed))
        timestep = self.environment.reset()
        self._needs_reset = False
        return self._observation(timestep), {}

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One step of the dm_env environment: ``(observation, reward, terminated, truncated,
        {"discount": d})``.

        Raises:
          RuntimeError: Before the first ``reset`` or after an episode's end.
        """
        if self._needs_reset:
            raise RuntimeError(f"{self.name}: call reset() before step() (the episode is over)")
        action = np.asarray(action, dtype=np.float64).reshape(self._action_shape)
        timestep = self.environment.step(action)
        discount = 1.0 if timestep.discount is None else float(timestep.discount)
        terminated = truncated = False
        if timestep.last():
            self._needs_reset = True
            terminated = discount == 0.0
            truncated = not terminated
        reward = 0.0 if timestep.reward is None else float(timestep.reward)
        return self._observation(timestep), reward, terminated, truncated, {"discount": discount}

    def close(self) -> None:
        close = getattr(self.environment, "close", None)
        if close is not None:
            close()
