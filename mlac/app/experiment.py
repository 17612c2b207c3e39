"""One learning experiment as a pure function of (resolved config, seed), and agent files."""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from dm_control.rl.control import PhysicsError

from mlac.agents import Agent, DivergenceError, make_agent
from mlac.app.tasks import Resolved, make_environment, resolve, task_info
from mlac.config import ExperimentConfig, from_dict, to_dict, upgrade
from mlac.loop import EnvironmentLoop, EpisodeResult
from mlac.spec import TaskInfo


@dataclass
class ExperimentResult:
    """The outcome of one learning experiment.

    Attributes:
      config: Its configuration.
      seed: Its seed.
      returns: Return of each episode, shape (episodes,).
      wall_time: Seconds it took.
      agent: The trained agent, as it is after the last episode.
      error: Why it stopped early (a divergence), or None; ``returns`` then holds the
        episodes completed.
      final_state: The agent's arrays (``Agent.state_dict``) at the start of the last
        episode, the one ``returns[-1]`` scores (the greedy final episode); None when the
        experiment stopped before it.
      evaluation: The returns of the evaluation episodes after the last learning episode
        (``evaluate``; empty when none were asked for or the experiment diverged).
      cpu_time: CPU seconds of this process it took (learning and evaluation).
    """

    config: ExperimentConfig
    seed: int
    returns: np.ndarray
    wall_time: float
    agent: Agent
    error: str | None = None
    final_state: dict[str, np.ndarray] | None = None
    evaluation: np.ndarray = field(default_factory=lambda: np.empty(0))
    cpu_time: float = float("nan")

    def save_agent(self, path: str | Path) -> Path:
        """Writes the agent as it was at the start of the final episode (after the last one
        when the experiment stopped early) with its configuration (``save_agent``), so that
        ``replay_final_episode`` repeats the final episode and its return."""
        return write_agent_file(path, self.agent_file_bytes())

    def agent_file_bytes(self) -> bytes:
        """The contents of the agent file ``save_agent`` writes."""
        if self.final_state is None:
            return agent_file_bytes(self.agent, self.config, self.seed, len(self.returns))
        return agent_file_bytes(
            self.agent, self.config, self.seed, self.config.episodes - 1, self.final_state
        )


def build_experiment(config: ExperimentConfig, seed: int) -> tuple[object, Agent]:
    """The environment and the fresh agent of experiment (``config``, resolved, ``seed``):
    the agent's generator and the task's random state both derive from
    ``np.random.SeedSequence(seed)``."""
    environment = make_environment(config, seed)
    agent_stream = np.random.SeedSequence(seed).spawn(2)[0]
    agent = make_agent(config, task_info(environment), np.random.default_rng(agent_stream))
    return environment, agent


def run_experiment(
    config: ExperimentConfig | Resolved,
    seed: int,
    on_episode: Callable[[EpisodeResult], None] | None = None,
    evaluation: int = 0,
) -> ExperimentResult:
    """Runs ``config.episodes`` episodes of a freshly initialised agent, then ``evaluation``
    evaluation episodes (``evaluate``).

    The result is a pure function of (config, seed): the exploration generator and the
    task's random state both derive from ``np.random.SeedSequence(seed)``.

    Args:
      config: The configuration: a ``Resolved`` one runs as it is; any other is resolved
        first (``mlac.app.tasks.resolve``).
      seed: The experiment's seed.
      on_episode: Called after every learning episode (progress).
      evaluation: Evaluation episodes after learning (none by default).
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    config = resolve(config).config
    environment, agent = build_experiment(config, seed)
    returns: list[float] = []
    hooks = [lambda episode: returns.append(episode.episode_return)]
    loop = EnvironmentLoop(environment, agent, hooks=hooks + ([on_episode] if on_episode else []))
    error, final_state = None, None
    last = config.episodes - 1
    try:
        for episode in range(config.episodes):
            if episode == last:
                final_state = agent.state_dict()  # copies: what the final episode starts from
            loop.run_episode(greedy=config.agent.greedy_final_episode and episode == last)
    except DIVERGENCE as e:  # only a divergence; any other error stops the run with its message
        error = f"seed {seed} diverged in episode {len(returns) + 1}: {type(e).__name__}: {e}"
        final_state = None
    evaluated = np.empty(0)
    if evaluation and error is None:
        try:
            evaluated = evaluate(agent, config, seed, evaluation)
        except DIVERGENCE as e:
            error = f"seed {seed} diverged in an evaluation episode: {type(e).__name__}: {e}"
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return ExperimentResult(
        config, seed, np.array(returns), wall, agent, error, final_state, evaluated, cpu
    )


def evaluate(actor, config: ExperimentConfig, seed: int, episodes: int) -> np.ndarray:
    """The returns of ``episodes`` evaluation episodes of ``actor`` (an agent, or a baseline
    of ``mlac.app.baselines``): greedy (no exploration) and learning nothing, from fresh
    initial states of the experiment's evaluation environment (``make_environment`` with
    ``evaluation``: the same initial states for every learner and baseline on a seed)."""
    environment = make_environment(config, seed, evaluation=True)
    loop = EnvironmentLoop(environment, actor)
    return np.array(
        [loop.run_episode(greedy=True, learn=False).episode_return for _ in range(episodes)]
    )


#: What ends one experiment as a result (its episodes so far and why), not the whole run: the
#: agent's divergence checks, MuJoCo's simulation failures and floating-point errors.
DIVERGENCE = (DivergenceError, PhysicsError, FloatingPointError, np.linalg.LinAlgError)


# ------------------------------------------------------------------ agent files


def save_agent(
    path: str | Path,
    agent: Agent,
    config: ExperimentConfig,
    seed: int = 0,
    episode: int | None = None,
    state: dict[str, np.ndarray] | None = None,
) -> Path:
    """Writes an agent to one ``.npz`` file (``agent_file_bytes``), atomically."""
    return write_agent_file(path, agent_file_bytes(agent, config, seed, episode, state))


def agent_file_bytes(
    agent: Agent,
    config: ExperimentConfig,
    seed: int = 0,
    episode: int | None = None,
    state: dict[str, np.ndarray] | None = None,
) -> bytes:
    """An agent file's contents (``.npz``, no pickle): its approximators' arrays and, as JSON,
    the experiment's resolved configuration, the task's bounds, the experiment's seed and the
    episode the arrays precede.

    Args:
      agent: The agent.
      config: Its experiment's resolved configuration.
      seed: The experiment's seed (the environment's random state derives from it).
      episode: The index of the episode the arrays precede (default: after ``config``'s
        episodes).
      state: The arrays to write (default: ``agent.state_dict()``).
    """
    episode = config.episodes if episode is None else episode
    meta = {"config": to_dict(config), "task": agent.task.to_json(), "seed": seed}
    meta["episode"] = episode
    arrays = agent.state_dict() if state is None else state
    buffer = io.BytesIO()
    np.savez(buffer, __meta__=np.array(json.dumps(meta)), **arrays)
    return buffer.getvalue()


def write_agent_file(path: str | Path, contents: bytes) -> Path:
    """Writes an agent file's contents so that readers see the whole file or none."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    tmp.write_bytes(contents)
    tmp.replace(path)
    return path


class AgentFile(NamedTuple):
    """What an agent file holds (``read_agent_file``).

    Attributes:
      config: The experiment's resolved configuration.
      task: The task's bounds and angle mask.
      arrays: The approximators' arrays.
      seed: The experiment's seed (0 in files of earlier versions).
      episode: The index of the episode the arrays precede (None in files of earlier
        versions, which hold the agent after its last episode).
    """

    config: ExperimentConfig
    task: TaskInfo
    arrays: dict[str, np.ndarray]
    seed: int
    episode: int | None


def read_agent_file(path: str | Path) -> AgentFile:
    """Reads a file written by ``save_agent``.

    Raises:
      ValueError: When the file is missing, not an agent file or corrupt.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"agent file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        meta = json.loads(str(arrays.pop("__meta__")))
        config = from_dict(upgrade(meta["config"]))  # files of earlier versions load too
        task = TaskInfo.from_json(meta["task"])
        seed, episode = int(meta.get("seed", 0)), meta.get("episode")
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise ValueError(f"{path} is not a readable mlac agent file ({e})") from None
    return AgentFile(config, task, arrays, seed, None if episode is None else int(episode))


def load_agent(
    path: str | Path, task: TaskInfo | None = None, seed: int = 0
) -> tuple[Agent, ExperimentConfig]:
    """An agent saved by ``save_agent``, ready to act greedily (``exploring`` is False), and
    its experiment's configuration.

    Args:
      path: The ``.npz`` file.
      task: The task description to learn with (it carries the reward gradient, which is
        not saved); default: the saved bounds and angle mask.
      seed: Seed of the exploration generator, should learning continue.

    Raises:
      ValueError: When the file is missing or not a readable agent file.
    """
    saved = read_agent_file(path)
    agent = make_agent(saved.config, task or saved.task, np.random.default_rng(seed))
    try:
        agent.load_state_dict(saved.arrays)
    except (KeyError, ValueError) as e:
        raise ValueError(
            f"{path}: the agent's arrays do not match its configuration ({e})"
        ) from None
    agent.episode = (saved.episode or 0) - 1  # observe_first counts the next one
    agent.exploring = False
    return agent, saved.config


def agent_file(path: str | Path) -> Path:
    """An agent file, or a run folder's first one (``agent-seed<S>.npz``, the lowest S).

    Raises:
      ValueError: For a folder without agent files.
    """
    path = Path(path)
    if not path.is_dir():
        return path

    def seed(file: Path) -> int:  # agent-seed3, agent-seed-03: 3
        digits = file.stem[len("agent-seed") :].lstrip("-")
        return int(digits) if digits.isdigit() else -1

    found = sorted(path.glob("agent-seed*.npz"), key=lambda file: (seed(file), file.name))
    if not found:
        raise ValueError(f"{path} holds no agent-seed<S>.npz file")
    return found[0]


def replay_episode(
    path: str | Path,
    episode: int,
    wrap: Callable[[object], object] | None = None,
) -> tuple[EpisodeResult, Agent, object]:
    """Runs the experiment that saved ``path`` once more from its start (an experiment is a
    pure function of its configuration and seed, ``build_experiment``) up to and including
    episode ``episode`` (0-based), as it ran in training -- exploring and learning, greedy
    only where it was the greedy final episode -- and returns that episode's result: its
    return is the experiment's return of that episode (``returns.csv``).

    Args:
      path: An agent file of ``mlac train`` (``agent-seed<S>.npz``).
      episode: The episode, in [0, episodes).
      wrap: Wraps the environment before the first episode (a recorder keeps the last).

    Raises:
      ValueError: For an unreadable file, or an episode outside the experiment.
    """
    saved = read_agent_file(path)
    config = saved.config
    if not 0 <= episode < config.episodes:
        raise ValueError(
            f"episode {episode} is outside the experiment of {path}: it has episodes 0 to "
            f"{config.episodes - 1}"
        )
    environment, agent = build_experiment(config, saved.seed)
    if wrap is not None:
        environment = wrap(environment)
    loop = EnvironmentLoop(environment, agent)
    last = config.episodes - 1
    for k in range(episode + 1):
        result = loop.run_episode(greedy=config.agent.greedy_final_episode and k == last)
    return result, agent, environment


def replay_final_episode(
    path: str | Path,
    step_hooks: Sequence[Callable[[Agent, np.ndarray, object], None]] = (),
    wrap: Callable[[object], object] | None = None,
) -> tuple[EpisodeResult, Agent, object]:
    """Runs the greedy final episode of the experiment that saved ``path`` once more, through
    the code path of the training (``EnvironmentLoop.run_episode(greedy=True)``, ``update``
    and the greedy episode's learning rule included): the agent as it was at the start of
    that episode, in the environment of the experiment's seed reset as often as before it.
    Its return equals the experiment's final return (``returns.csv``) whenever that episode
    was greedy and the task draws its random numbers only at resets (the pendulum: one
    fixed initial state).

    Args:
      path: An agent file of ``mlac train`` (``agent-seed<S>.npz``).
      step_hooks: Called with (agent, action, timestep) after every step (recording).
      wrap: Wraps the environment before the episode (e.g. a recorder of its states).

    Returns:
      (the episode's result, the agent after it, the environment).

    Raises:
      ValueError: When the file is missing or not a readable agent file.
    """
    saved = read_agent_file(path)
    environment = make_environment(saved.config, saved.seed)
    for _ in range(saved.episode or 0):  # the task's random state as at the final episode
        environment.reset()
    agent, _ = load_agent(path, task_info(environment), saved.seed)
    if wrap is not None:
        environment = wrap(environment)
    loop = EnvironmentLoop(environment, agent, step_hooks=step_hooks)
    loop.episodes_done = saved.episode or 0  # the result carries the episode's index
    return loop.run_episode(greedy=True), agent, environment
