"""The evidence for the two failure modes of ``runs/paper/NOTES.md``, from the failing seeds.

    python benchmarks/failure_modes.py [--part rmac|mlac|both]   (about 2 minutes on one core)

1. RMAC-LLR's greedy final episode under the library's first schedule (RMAC explored on
   steps 0, 3, ...; the critic and the process model learned in the greedy episode:
   ``agent.greedy_learning = "models"``, ``agent.exploration_steps = "aligned"``).  For the
   seeds whose greedy episode failed in that study, the 599 learning episodes are run again,
   then the greedy episode twice from the same agent: with the process model learning
   ("models") and with nothing learning ("none", the authors' code).  It counts the steps
   whose inverse model saw an input slope df/du of exactly zero: the process memory's
   neighbours of the Taylor point all hold the same saturated input once the greedy episode
   stores its own unexplored actions, and the Taylor inverse then repeats u_{k-1}.
2. MLAC-RBF (best tuning): for a failing and a good seed, per stretch of episodes, the share
   of the actor's steps whose process-model term gamma dV/dx' df/du has the sign of the same
   term with the plant's true df/du (finite differences of the MuJoCo model at the bottom,
   where the trap lies), and the share of steps whose df/du is zeroed near the input bound.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac.angles import wrap_angle
from mlac.app import paper
from mlac.app import yardsticks as ys
from mlac.app.experiment import build_experiment
from mlac.app.tasks import make_environment, resolve_config, task_info
from mlac.loop import EnvironmentLoop
from mlac.spec import flatten_observation

#: The seeds whose greedy final episode failed under the first schedule (runs/paper before
#: issue 13: final < -1500 or far below its learning episodes 550-599).
RMAC_SEEDS = paper.RMAC_GREEDY_SEEDS
#: best MLAC-RBF: seed 4 never leaves the trap (last 50 about -4300), seed 12 never enters it.
MLAC_SEEDS = paper.MLAC_TRAP_SEEDS
STRETCHES = paper.MLAC_TRAP_STRETCHES


def rmac_part() -> None:
    print(f"{paper.label(*paper.RMAC_GREEDY)}, the first schedule: greedy final episode after 599")
    print("learning episodes")
    print("tuning seed | process learns: return, steps with df/du = 0 | nothing learns: same")
    for tuning, seeds in RMAC_SEEDS.items():
        config = cfg.preset(*paper.RMAC_GREEDY, tuning)
        config = cfg.set_field(config, "agent.greedy_learning", "models")
        config = resolve_config(cfg.set_field(config, "agent.exploration_steps", "aligned"))
        for seed in seeds:
            environment, agent = build_experiment(config, seed)
            loop = EnvironmentLoop(environment, agent)
            for _ in range(config.episodes - 1):
                loop.run_episode()
            row = []
            for rule in ("models", "none"):
                trial = copy.deepcopy(agent)
                trial.greedy_learning = rule
                flat = []
                process = trial.process
                query = process.value_and_jacobian

                def recorded(z, query=query, flat=flat, n=trial.task.state_dim):
                    value, jacobian = query(z)
                    flat.append(not np.any(jacobian[:, n:]))  # no input slope at all
                    return value, jacobian

                process.value_and_jacobian = recorded
                episode = EnvironmentLoop(environment, trial).run_episode(greedy=True)
                row.append(f"{episode.episode_return:8.1f}, {sum(flat):3d} of {len(flat)}")
            print(f"{tuning:5} {seed:4d} | {row[0]} | {row[1]}")


def true_input_gradient(config: cfg.ExperimentConfig) -> np.ndarray:
    """d x_{k+1} / d u of the plant at the bottom at rest, by central differences."""
    environment = make_environment(config, 0)
    h = 1e-4
    states = []
    for u in (-h, h):
        environment.reset()
        states.append(flatten_observation(environment.step(np.array([u])).observation))
    change = states[1] - states[0]
    angles = task_info(environment).angle_mask
    change[angles] = wrap_angle(change[angles])  # across the seam at the bottom
    return change / (2 * h)


def mlac_trap(study: Path = Path("runs/paper")) -> None:
    """From the committed returns: which best MLAC-RBF runs have a 10-episode stretch worse
    than doing nothing (the trap), and when each first reaches a 10-episode mean of -2000."""
    name = paper.name(paper.MLAC_TRAP_TUNING, *paper.MLAC_TRAP)
    with np.load(study / "returns.npz") as data:
        learning = data[name][:, :-1]
    nothing = ys.measure(paper.configurations()[name], range(len(learning))).nothing_mean
    means = np.array([np.convolve(r, np.ones(10) / 10, "valid") for r in learning])
    trapped = np.flatnonzero((means < nothing).any(axis=1))
    escape = [int(np.argmax(m > -2000)) + 1 if (m > -2000).any() else None for m in means]
    label = f"{paper.label(*paper.MLAC_TRAP)} ({paper.MLAC_TRAP_TUNING})"
    print(f"\n{label}, {study}: {len(trapped)} of {len(means)} runs have 10 episodes in")
    print(f"a row worse than doing nothing ({nothing:.1f}); their worst 10-episode means:")
    print(f"{means[trapped].min(axis=1).max():.0f} to {means[trapped].min(axis=1).min():.0f}.")
    left = [e for e in escape if e is not None]
    never = [seed for seed, e in enumerate(escape) if e is None]
    print(f"First 10-episode mean above -2000: episodes {min(left)} to {max(left)}; never:")
    print(f"seeds {never} (last-50 means {learning[never, -50:].mean(axis=1).max():.0f} to ")
    print(f"{learning[never, -50:].mean(axis=1).min():.0f}).")


def mlac_part() -> None:
    mlac_trap()
    config = resolve_config(cfg.preset(*paper.MLAC_TRAP, paper.MLAC_TRAP_TUNING))
    truth = true_input_gradient(config)
    label = f"{paper.label(*paper.MLAC_TRAP)} ({paper.MLAC_TRAP_TUNING})"
    print(f"\n{label}: the plant's df/du at the bottom = {np.round(truth, 4).tolist()}")
    print("seed episodes | mean return | zeroed | model term's sign = true term's sign")
    for seed in MLAC_SEEDS:
        environment, agent = build_experiment(config, seed)
        n = agent.task.state_dim
        steps: list[tuple[int, bool, bool]] = []  # (episode, zeroed, signs agree)
        chain_rule = agent._chain_rule

        def recorded(x, u_pol, jacobian, dv, chain_rule=chain_rule, agent=agent, n=n, steps=steps):
            g = chain_rule(x, u_pol, jacobian, dv)
            zeroed = bool(agent._zeroed.any())
            model = float(dv[0] @ jacobian[:, n:][:, 0])
            true = float(dv[0] @ truth)
            steps.append((agent.episode, zeroed, np.sign(model) == np.sign(true)))
            return g

        agent._chain_rule = recorded
        returns = [
            episode.episode_return
            for episode in EnvironmentLoop(environment, agent).run(config.episodes)
        ]
        record = np.array(steps)
        for start, stop in STRETCHES:
            rows = record[(record[:, 0] >= start) & (record[:, 0] < stop)]
            free = rows[rows[:, 1] == 0]
            print(
                f"{seed:4d} {start + 1:3d}-{stop:3d} | {np.mean(returns[start:stop]):11.0f} | "
                f"{rows[:, 1].mean():6.2f} | {free[:, 2].mean():5.2f}"
            )


def main() -> None:
    rmac, mlac = paper.RMAC_GREEDY[0], paper.MLAC_TRAP[0]  # the parts' names: the algorithms'
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--part", default="both", choices=[rmac, mlac, "both"])
    args = parser.parse_args()
    if args.part in (rmac, "both"):
        rmac_part()
    if args.part in (mlac, "both"):
        mlac_part()


if __name__ == "__main__":
    main()
