"""Recording a greedy episode as a trajectory of physics states (the first stage of a video)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Trajectory:
    """States recorded at each control step of one episode.

    Attributes:
      env: The environment's name (``envs.make``).
      control_timestep: Seconds between recorded states.
      qpos: Joint positions, shape (steps + 1, nq), unwrapped (continuous in time).
      qvel: Joint velocities, shape (steps + 1, nv).
      actions: Applied (saturated) inputs, shape (steps, m).
      rewards: Rewards, shape (steps,).
      observations: Flattened observations, shape (steps + 1, n).
      task_kwargs: Keyword arguments of the task.
      environment_kwargs: Keyword arguments of the environment.
    """

    env: str
    control_timestep: float
    qpos: np.ndarray
    qvel: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    observations: np.ndarray
    task_kwargs: dict = field(default_factory=dict)
    environment_kwargs: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Simulated seconds."""
        return len(self.actions) * self.control_timestep

    @property
    def episode_return(self) -> float:
        """The sum of the rewards, added in order as the environment loop adds them."""
        return float(sum(self.rewards.tolist(), 0.0))

    def save(self, path: str | Path) -> Path:
        """Writes the trajectory as ``.npz`` (no pickle)."""
        path = Path(path)
        meta = {
            "env": self.env,
            "control_timestep": self.control_timestep,
            "task_kwargs": self.task_kwargs,
            "environment_kwargs": self.environment_kwargs,
        }
        np.savez(
            path,
            meta=np.array(json.dumps(meta)),
            qpos=self.qpos,
            qvel=self.qvel,
            actions=self.actions,
            rewards=self.rewards,
            observations=self.observations,
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Reads a trajectory written by ``save``.

        Raises:
          ValueError: When the file is missing or not a trajectory file.
        """
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"trajectory file {path} does not exist")
        try:
            with np.load(path, allow_pickle=False) as d:
                meta = json.loads(str(d["meta"]))
                arrays = {k: d[k] for k in ("qpos", "qvel", "actions", "rewards", "observations")}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
            raise ValueError(f"{path} is not a readable trajectory file ({e})") from None
        env = meta.get("env") or f"{meta['domain']}/{meta['task']}"  # or an earlier version's
        return cls(
            env,
            meta["control_timestep"],
            **arrays,
            task_kwargs=meta.get("task_kwargs", {}),
            environment_kwargs=meta.get("environment_kwargs", {}),
        )


class Recorder:
    """An environment whose resets and steps are recorded: joint positions and velocities,
    applied inputs, rewards and observations (everything else is the environment's)."""

    def __init__(self, environment) -> None:
        self._environment = environment
        self._spec = environment.action_spec()
        self.qpos: list[np.ndarray] = []
        self.qvel: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.observations: list[np.ndarray] = []

    def __getattr__(self, name: str):
        return getattr(self._environment, name)

    def reset(self):
        """Resets the environment and starts the record at the initial state."""
        timestep = self._environment.reset()
        for record in (self.qpos, self.qvel, self.actions, self.rewards, self.observations):
            record.clear()
        self._record(timestep)
        return timestep

    def step(self, action):
        """Steps the environment and records the applied input and the new state."""
        timestep = self._environment.step(action)
        self.actions.append(np.clip(action, self._spec.minimum, self._spec.maximum))
        self.rewards.append(timestep.reward)
        self._record(timestep)
        return timestep

    def _record(self, timestep) -> None:
        from envs import flatten_observation

        physics = self._environment.physics
        self.qpos.append(physics.data.qpos.copy())
        self.qvel.append(physics.data.qvel.copy())
        self.observations.append(flatten_observation(timestep.observation))

    def trajectory(self, env: str, task_kwargs=None, environment_kwargs=None) -> Trajectory:
        """The recorded episode."""
        return Trajectory(
            env,
            float(self._environment.control_timestep()),
            np.array(self.qpos),
            np.array(self.qvel),
            np.array(self.actions),
            np.array(self.rewards, dtype=np.float64),
            np.array(self.observations),
            dict(task_kwargs or {}),
            dict(environment_kwargs or {}),
        )


def record_episode(
    environment, agent, env: str, task_kwargs=None, environment_kwargs=None
) -> Trajectory:
    """Runs one greedy episode without learning (``EnvironmentLoop.run_episode(greedy=True,
    learn=False)``) and records its states; ``mlac.app.render.render_agent`` replays a
    trained agent's final episode with its learning instead
    (``mlac.app.experiment.replay_final_episode``).

    Args:
      environment: A dm-control environment (``envs.make``).
      agent: An agent with the acme actor protocol.
      env: The environment's name (to rebuild it for rendering).
      task_kwargs: Its task keyword arguments.
      environment_kwargs: Its environment keyword arguments.
    """
    from mlac.loop import EnvironmentLoop

    recorder = Recorder(environment)
    EnvironmentLoop(recorder, agent).run_episode(greedy=True, learn=False)
    return recorder.trajectory(env, task_kwargs, environment_kwargs)
