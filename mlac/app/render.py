"""``mlac render``: a saved agent's greedy final episode, replayed and written as a video."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from mlac.app.experiment import agent_file, read_agent_file, replay_episode, replay_final_episode
from render import Recorder, Trajectory, render_frames, write_video


class Video(NamedTuple):
    """What ``render_agent`` wrote.

    Attributes:
      path: The video file.
      trajectory: The replayed episode.
      final: Whether the episode is the training's final (greedy) episode, whose return is
        the experiment's final return in ``returns.csv``; False for an agent file of an
        earlier version, or of a training whose final episode was not greedy.
      seed: The experiment's seed.
    """

    path: Path
    trajectory: Trajectory
    final: bool
    seed: int


def default_video(agent_path: str | Path, episode: int | str | None = None) -> Path:
    """Where ``mlac render`` writes without ``--out``: beside the agent file, named after it
    (``agent-seed3.mp4``; ``agent-seed3-episode12.mp4``, ``agent-seed3-switch.mp4`` for
    another episode), so a video lies beside the run it shows (git ignores it there, as it
    ignores the agent files)."""
    path = agent_file(agent_path)
    which = "" if episode is None else "-switch" if episode == "switch" else f"-episode{episode}"
    return path.with_name(f"{path.stem}{which}.mp4")


def render_agent(
    agent_path: str | Path,
    out: str | Path | None = None,
    camera: str | None = None,
    size: tuple[int, int] = (640, 480),
    fps: float = 30.0,
    slow_motion: float = 1.0,
    episode: int | str | None = None,
) -> Video:
    """Replays the greedy final episode of a saved agent (``agent-seed<S>.npz``, or a run
    folder: its first seed) and writes the video (MP4 or GIF, by ``out``'s suffix; default
    ``default_video``);
    ``episode`` (a 0-based index, or "switch": a switching agent's first MLAC episode) replays
    that episode of the experiment instead, as it ran in training (``replay_episode``).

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
    out = default_video(agent_path, episode) if out is None else out
    saved = read_agent_file(agent_path)
    config = saved.config
    recorders: list[Recorder] = []

    def wrap(environment):
        recorders.append(Recorder(environment))
        return recorders[-1]

    if episode is None:
        replay_final_episode(agent_path, wrap=wrap)
        final = saved.episode is not None and config.agent.greedy_final_episode
    else:
        index = switching_episode(agent_path, saved.arrays) if episode == "switch" else episode
        replay_episode(agent_path, int(index), wrap=wrap)
        final = int(index) == config.episodes - 1 and config.agent.greedy_final_episode
    trajectory = recorders[0].trajectory(config.env, config.task_kwargs, config.environment_kwargs)
    frames = render_frames(trajectory, camera, size, fps, slow_motion)
    return Video(write_video(frames, out, fps), trajectory, final, saved.seed)


def switching_episode(path: str | Path, arrays: dict) -> int:
    """The episode a switching agent (``--algo switch``) switched to MLAC in: its first
    MLAC episode, as its agent file records it.

    Raises:
      ValueError: For another algorithm's agent, or one that never switched.
    """
    if "switch/switched_at" not in arrays:
        raise ValueError(
            f"{path} is not a switching agent's (--algo switch): it has no switching episode; "
            "give --episode a number"
        )
    switched = int(arrays["switch/switched_at"])
    if switched < 0:
        raise ValueError(f"{path}: the agent never switched to MLAC; give --episode a number")
    return switched
