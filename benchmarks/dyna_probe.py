"""A probe of Dyna-MLAC on the paper's pendulum, outside the package's agents (issue 35).

    python benchmarks/dyna_probe.py --n 64 --scale 0.05 --adjust --seeds 0 1 2
    python benchmarks/dyna_probe.py --n 0 --seeds 0 1 2          # plain MLAC, the same loop

It patches the fast MLAC agent for this process only: after every real learning step from
episode ``--start`` on, ``--n`` imagined steps (Costa, Caarls and Menasche, BRACIS 2015).
An imagined trajectory starts at the episode's first state (``--mode costa``) or at a real
state drawn from those seen (``--mode branch``), runs for ``--horizon`` steps at most, and
restarts when the predicted velocity leaves the documented range. At an imagined state x:
u_pol = sat(pi(x)), the applied u = sat(u_pol + sigma N(0, 1)), x' = f(x, u) from the
learned process model (angle wrapped), r = eq. (8) at (x, u) (known, as in Costa's code),
the TD error r + gamma V(x') - V(x), and MLAC's actor gradient at (x, u_pol) (eq. (3) plus
dr/du). Critic and actor then learn with their rates times ``--scale``: by their ordinary
update (an LLR inserts the sample) or, with ``--adjust``, by ``adjust`` (the neighbours'
stored outputs move; nothing is inserted). The real episode's eligibility traces are saved
before the imagined steps and restored after them. The imagined exploration draws from a
generator of its own (seed 12345 for every experiment: this is a probe).

Prints one JSON line per seed: the learning returns' mean over episodes 6-10 and 16-20, the
last 19 learning episodes, the greedy final episode, the first learning episode >= -1000
(-1: none) and the CPU seconds. ``agent.dyna`` in the package is to replace it.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import time
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac.agents._kernels import chain_rule_gradient
from mlac.agents.mlac.agent import MLAC
from mlac.app.experiment import run_experiment

P = dict(n=0, scale=0.005, horizon=100, start=4, sigma=1.0, mode="costa", adjust=False)
GAMMA = 0.97
_learn, _start_episode = MLAC._learn, MLAC._start_episode


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def start_episode(self: MLAC) -> None:
    _start_episode(self)
    self._x0 = self._x_tm1.copy()
    self._xi = None
    if not hasattr(self, "_irng"):
        self._irng = np.random.default_rng(12345)
        self._real_states = []


def imagine(self: MLAC) -> None:
    critic, actor, process = self.critic, self.actor, self.process
    n, m = self._n, self._m
    saved = [(a, a._traces.copy(), a.learning_rate) for a in (critic, actor)]
    for a, _, rate in saved:
        a.learning_rate = rate * P["scale"]
    z = np.empty(n + m)
    for _ in range(P["n"]):
        if self._xi is None or self._steps >= P["horizon"]:
            states = self._real_states
            start = self._x0 if P["mode"] == "costa" else states[self._irng.integers(len(states))]
            self._xi, self._steps = start.copy(), 0
        x = self._xi
        u_pol = self._saturate(actor.value(x))
        z[:n], z[n:] = x, u_pol
        x_pol, jacobian = process.value_and_jacobian(z)
        x_pol = x_pol.copy()
        x_pol[0] = _wrap(x_pol[0])
        u = self._saturate(u_pol + P["sigma"] * self._irng.standard_normal(m))
        z[n:] = u
        x_next = process.value(z).copy()
        x_next[0] = _wrap(x_next[0])
        if abs(x_next[1]) > 25.0 or not np.isfinite(x_next).all():
            self._xi = None
            continue
        r = -(5.0 * x[0] ** 2 + 0.1 * x[1] ** 2 + float(u @ u))
        values, jacobians = critic.predict_and_jacobians(np.stack([x_pol, x_next, x]))
        g = np.empty(m)
        chain_rule_gradient(
            jacobians[0], jacobian, n, np.zeros(m, np.bool_), GAMMA, -2.0 * u_pol, g
        )
        delta = r + GAMMA * values[1, 0] - values[2, 0]
        if P["adjust"]:
            actor.adjust(x, g, actor.learning_rate)
            critic.adjust(x, delta, critic.learning_rate)
        else:
            actor.update(x, g, u)
            critic.update(x, delta, values[2, 0])
        self._xi = x_next
        self._steps += 1
    for a, traces, rate in saved:
        a.learning_rate = rate
        a._traces[:] = traces


def learn(self: MLAC) -> None:
    _learn(self)
    if P["mode"] != "costa":
        self._real_states.append(self._x_tm1.copy())
    if P["n"] and self.exploring and self.episode >= P["start"]:
        imagine(self)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=0, help="imagined steps per real step")
    parser.add_argument("--scale", type=float, default=0.005, help="rate scale (Costa: 1/200)")
    parser.add_argument("--horizon", type=int, default=100)
    parser.add_argument("--mode", choices=("costa", "branch"), default="costa")
    parser.add_argument("--adjust", action="store_true", help="learn without inserting")
    parser.add_argument("--sigma", type=float, default=1.0)
    parser.add_argument("--process-memory", type=int, default=1000)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--config", default="quick_mlac_llr", help="a runs/paper configuration")
    args = parser.parse_args()
    P.update(n=args.n, scale=args.scale, horizon=args.horizon, mode=args.mode, sigma=args.sigma,
             adjust=args.adjust)  # fmt: skip
    MLAC._learn, MLAC._start_episode = learn, start_episode
    study = json.loads(Path("runs/paper/study.json").read_text())["configs"]
    data = copy.deepcopy(study[args.config]["config"])
    data["episodes"] = args.episodes
    data["process"]["memory_size"] = args.process_memory
    for seed in args.seeds:
        cpu = time.process_time()
        returns = run_experiment(cfg.from_dict(data), seed).returns
        first = next((i for i, v in enumerate(returns) if v >= -1000), -1)
        print(json.dumps(dict(
            args=vars(args), seed=seed, cpu=round(time.process_time() - cpu, 1),
            ep10=round(float(np.mean(returns[5:10])), 1),
            ep20=round(float(np.mean(returns[15:20])), 1),
            last=round(float(np.mean(returns[-20:-1])), 1), final=round(float(returns[-1]), 1),
            first1000=first,
        )), flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
