"""``mlac render``: a saved agent's greedy final episode, replayed and written as a video."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from mlac.app.experiment import agent_file, read_agent_file, replay_final_episode
from render import Recorder, Trajectory, render_frames, write_video


class Video(NamedTuple):
    """What ``render_agent`` wrote.

    Attributes:
      path: The video file.
      trajectory: The replayed episode.
      final: Whether the episode is the training's final (greedy) episode, whose return is
        the experiment's final return in ``returns.csv``; False for an agent file of an
        earlier version, or of a training whose final episode was not greedy.
    """

    path: Path
    trajectory: Trajectory
    final: bool


def render_agent(
    agent_path: str | Path,
    out: str | Path,
    camera: str | None = None,
    size: tuple[int, int] = (640, 480),
    fps: float = 30.0,
    slow_motion: float = 1.0,
) -> Video:
    """Replays the greedy final episode of a saved agent (``agent-seed<S>.npz``, or a run
    folder: its first seed) and writes the video (MP4 or GIF, by ``out``'s suffix).

    The episode runs through the training's code path (``replay_final_episode``: the agent
    as it was at the start of its final episode, ``update`` and the greedy episode's
    learning included), so its return is the experiment's final return in ``returns.csv``.
    The agent's configuration names its environment (``envs.make``), which is rebuilt;
    ``camera`` None is the model's "fixed" camera, else its first, else MuJoCo's free
    camera.  The output folder is created.

    Raises:
      ValueError: For a missing or corrupt agent file; ``render.RenderError`` for bad
        options or no way to render here.
    """
    agent_path = agent_file(agent_path)
    saved = read_agent_file(agent_path)
    config = saved.config
    recorders: list[Recorder] = []

    def wrap(environment):
        recorders.append(Recorder(environment))
        return recorders[-1]

    replay_final_episode(agent_path, wrap=wrap)
    trajectory = recorders[0].trajectory(config.env, config.task_kwargs, config.environment_kwargs)
    frames = render_frames(trajectory, camera, size, fps, slow_motion)
    final = saved.episode is not None and config.agent.greedy_final_episode
    return Video(write_video(frames, out, fps), trajectory, final)
