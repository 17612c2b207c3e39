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


def record_episode(
    environment, agent, env: str, task_kwargs=None, environment_kwargs=None
) -> Trajectory:
    """Runs one greedy episode (no exploration, no learning) and records its states.

    Args:
      environment: A dm-control environment (``envs.make``).
      agent: An agent with the acme actor protocol.
      env: The environment's name (to rebuild it for rendering).
      task_kwargs: Its task keyword arguments.
      environment_kwargs: Its environment keyword arguments.
    """
    from envs import flatten_observation

    physics = environment.physics
    spec = environment.action_spec()
    agent.exploring = False
    timestep = environment.reset()
    agent.observe_first(timestep)
    qpos, qvel = [physics.data.qpos.copy()], [physics.data.qvel.copy()]
    actions, rewards = [], []
    observations = [flatten_observation(timestep.observation)]
    while not timestep.last():
        action = agent.select_action(timestep.observation)
        timestep = environment.step(action)
        agent.observe(action, timestep)
        actions.append(np.clip(action, spec.minimum, spec.maximum))
        rewards.append(timestep.reward)
        qpos.append(physics.data.qpos.copy())
        qvel.append(physics.data.qvel.copy())
        observations.append(flatten_observation(timestep.observation))
    return Trajectory(
        env,
        float(environment.control_timestep()),
        np.array(qpos),
        np.array(qvel),
        np.array(actions),
        np.array(rewards, dtype=np.float64),
        np.array(observations),
        dict(task_kwargs or {}),
        dict(environment_kwargs or {}),
    )
