"""Offscreen rendering of learned policies and recorded trajectories to MP4 or GIF."""

from pathlib import Path

from render.trajectory import Trajectory, record_episode
from render.video import RenderError, frame_times, render_frames, write_video

__all__ = [
    "RenderError",
    "Trajectory",
    "frame_times",
    "record_episode",
    "render_agent",
    "render_frames",
    "write_video",
]


def render_agent(
    agent_path: str | Path,
    out: str | Path,
    camera: str | None = None,
    size: tuple[int, int] = (640, 480),
    fps: float = 30.0,
    slow_motion: float = 1.0,
) -> tuple[Path, Trajectory]:
    """Replays one greedy episode of a saved agent (``agent-seed<S>.npz``, or a run folder:
    its first seed) and writes the video; returns (video path, trajectory).  The agent's
    configuration names its environment (``envs.make``), which is rebuilt; ``camera`` None
    is the model's "fixed" camera, else its first, else MuJoCo's free camera.  The output
    folder is created.

    Raises:
      ValueError: For a missing or corrupt agent file; RenderError for bad options.
    """
    from mlac.app.experiment import load_agent, make_environment, read_agent_file, task_info

    agent_path = Path(agent_path)
    if agent_path.is_dir():
        found = sorted(agent_path.glob("agent-seed*.npz"))
        if not found:
            raise ValueError(f"{agent_path} holds no agent-seed<S>.npz file")
        agent_path = found[0]
    config = read_agent_file(agent_path)[0]
    env = make_environment(config, 0)
    agent, _ = load_agent(agent_path, task_info(env))
    trajectory = record_episode(
        env, agent, config.env, config.task_kwargs, config.environment_kwargs
    )
    frames = render_frames(trajectory, camera, size, fps, slow_motion)
    return write_video(frames, out, fps), trajectory
