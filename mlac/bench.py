"""``mlac bench``: microseconds per approximator call and per control step."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

PI = math.pi


def _per_call(fn: Callable[[], object], min_time: float = 0.2, repeat: int = 3) -> float:
    """Best-of-``repeat`` microseconds per call of ``fn`` (each run at least ``min_time``)."""
    fn()
    n = 1
    while True:
        start = time.perf_counter()
        for _ in range(n):
            fn()
        if time.perf_counter() - start > min_time / 4:
            break
        n *= 4
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - start) / n)
    return best * 1e6


def _full_llr(memory: int, k: int, rng: np.random.Generator):
    from mlac.approximators import LLR

    llr = LLR(
        2,
        1,
        memory_size=memory,
        neighbours=k,
        learning_rate=0.3,
        trace_decay=0.6305,
        distance_weights=(1.0, 0.1),
        angle_dims=(True, False),
    )
    xs = np.column_stack((rng.uniform(-PI, PI, memory), rng.uniform(-20, 20, memory)))
    for x in xs:
        llr.update(x, 0.0, math.sin(x[0]) + 0.01 * x[1])
    return llr


def approximator_costs(quick: bool = False) -> dict[str, float]:
    """Per-call costs of the approximators at the paper's sizes."""
    from mlac.approximators import RBF

    rng = np.random.default_rng(0)
    x = np.array([0.3, 1.0])
    costs: dict[str, float] = {}
    llr = _full_llr(2000, 25, rng)
    queries = np.column_stack((rng.uniform(-PI, PI, 64), rng.uniform(-20, 20, 64)))
    i = iter(range(1 << 62))

    def query():
        llr.value_and_jacobian(queries[next(i) & 63])

    def update():
        q = queries[next(i) & 63]
        llr.update(q, 0.01, math.sin(q[0]))

    costs["llr/query"] = _per_call(query)
    costs["llr/update"] = _per_call(update)
    for memory in (20_000,) if quick else (20_000, 200_000):
        big = _full_llr(memory, 25, rng)
        costs[f"llr/query/N={memory}"] = _per_call(
            lambda big=big: big.value_and_jacobian(queries[next(i) & 63])
        )
    rbf = RBF(
        (15, 10),
        (-PI, -8 * PI),
        (PI, 8 * PI),
        isect=0.5,
        learning_rate=0.3,
        trace_decay=0.6305,
        angle_dims=(True, False),
    )
    rbf.load_state_dict({"theta": rng.normal(size=(150, 1)), "traces": np.zeros(150)})
    costs["rbf/value_grad"] = _per_call(lambda: rbf.value_and_jacobian(x))
    costs["rbf/update"] = _per_call(lambda: rbf.update(x, 0.01, 0.0))
    process = RBF(
        (10, 10, 10),
        (-PI, -8 * PI, -3.0),
        (PI, 8 * PI, 3.0),
        out_dim=2,
        isect=0.7,
        learning_rate=0.9,
        angle_dims=(True, False, False),
    )
    z = np.array([0.3, 1.0, 0.5])
    costs["rbf3/value_grad"] = _per_call(lambda: process.value_and_jacobian(z))
    return costs


def step_costs(warmup_episodes: int = 25, rounds: int = 20) -> dict[str, float]:
    """Per-control-step costs (environment included) of the six combinations, and of the
    bare environment step, after ``warmup_episodes`` so that LLR memories are full.

    The measurements are interleaved: each of ``rounds`` rounds times one bare episode and
    one learning episode of every combination, and each cost is the fastest round, so that
    a slow spell of the machine does not fall on one name only.
    """
    from mlac import config as cfg
    from mlac.agents import make_agent
    from mlac.experiment import make_environment, task_info
    from mlac.loop import EnvironmentLoop

    env = make_environment(cfg.preset("sac", "rbf"), 0)
    action = np.array([1.0])

    def bare_episode() -> float:
        start = time.perf_counter()
        ts = env.reset()
        steps = 0
        while not ts.last():
            ts = env.step(action)
            steps += 1
        return (time.perf_counter() - start) / steps

    loops = {}
    for algo in ("sac", "mlac", "rmac"):
        for approx in ("rbf", "llr"):
            config = cfg.preset(algo, approx, "quick")
            environment = make_environment(config, 0)
            agent = make_agent(config, task_info(environment), np.random.default_rng(0))
            loop = EnvironmentLoop(environment, agent)
            for _ in range(warmup_episodes):
                loop.run_episode()
            loops[f"step/{algo}-{approx}"] = loop
    best = dict.fromkeys(["step/env", *loops], math.inf)
    for _ in range(rounds):
        best["step/env"] = min(best["step/env"], bare_episode())
        for name, loop in loops.items():
            result = loop.run_episode()
            best[name] = min(best[name], result.wall_time / result.steps)
    return {name: value * 1e6 for name, value in best.items()}


def run(json_output: bool = False, quick: bool = False) -> dict[str, float]:
    """Measures and prints all costs (a table, or one JSON object of name -> microseconds)."""
    import json

    costs = approximator_costs(quick=quick)
    costs.update(step_costs(warmup_episodes=3 if quick else 25, rounds=3 if quick else 20))
    if json_output:
        print(json.dumps({k: round(v, 3) for k, v in costs.items()}))
    else:
        env = costs["step/env"]
        for name, value in costs.items():
            extra = f"  ({value / env:.2f} x step/env)" if name.startswith("step/") else ""
            print(f"{name:24s} {value:9.2f} us{extra}")
    return costs
