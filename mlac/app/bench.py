"""``mlac bench``: microseconds per approximator call and per control step."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from mlac import registry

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


def _full_llr(memory: int, k: int, rng: np.random.Generator, cache_size: int = 4):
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
        cache_size=cache_size,
    )
    for x in _inputs(rng, memory):
        llr.update(x, 0.0, math.sin(x[0]) + 0.01 * x[1])
    return llr


def _full_llr5(memory: int, k: int, rng: np.random.Generator):
    """A full LLR memory over a 5-D input in [-1, 1]^5 (no angles, unit distance weights)."""
    from mlac.approximators import LLR

    llr = LLR(5, 1, memory_size=memory, neighbours=k, learning_rate=0.3, trace_decay=0.6305)
    for x in rng.uniform(-1.0, 1.0, (memory, 5)):
        llr.update(x, 0.0, math.sin(x[0]) + x[1] * x[2])
    return llr


#: Fresh inputs drawn for the LLR entries, taken in turn: an input comes again only after
#: 65,536 updates, when its sample has long been replaced (none of 2000 is left after 40,000).
_FRESH = 1 << 16


def _inputs(rng: np.random.Generator, n: int) -> np.ndarray:
    """n random states of the pendulum (angle, angular velocity), one C-contiguous row each."""
    return np.column_stack((rng.uniform(-PI, PI, n), rng.uniform(-20, 20, n)))


def _llr_costs(rng: np.random.Generator, costs: dict[str, float], min_time: float) -> None:
    """The LLR entries: a full memory (N = 2000, k = 25, the critic's settings) at a stream
    of fresh random inputs, as an agent meets them (each call takes the next input).

    * ``llr/query``: value and Jacobian at a fresh input (a search, a fit).
    * ``llr/update``: an update at a fresh input with no query before it (its own search
      and fit, the insertion over the lowest-score row, the trace step on all rows).
    * ``llr/query+update``: a query, then an update at the same input, which reuses the
      query's neighbours and fit (compare with ``llr/query`` + ``llr/update``).
    * ``llr/agent-step``: what an LLR critic does every step (and MLAC's actor when it
      queries again): ``predict`` at (x_k+1, x_k), then ``update`` at x_k, with x_k+1 fresh
      and x_k the previous step's x_k+1; x_k's neighbours come from the neighbour cache and
      the update reuses its fit.
    * ``.../cache=0``: the same with ``cache_size=0`` (no neighbour cache: x_k is searched
      again, and no list is stored or repaired).
    * ``llr/update/trace_decay=0``: the update's shortcut without traces (only the
      neighbours and the new row are stepped), against the trace step on all 2000 rows.

    Fresh inputs keep the memory as an agent's: the former entry cycled through 64 fixed
    inputs, so that for 20,000 updates a third of the rows were never a neighbour, and
    their traces, decayed and never reset, stuck at the smallest subnormal number
    (5e-324 * 0.6305 rounds back to 5e-324): every update then multiplied about 700
    subnormals twice, which costs about 30 us on an Intel CPU (about 40 us instead of 9-11).
    An agent resets the traces every episode (100 steps), so it never meets them.
    """
    mask = _FRESH - 1
    seeds = rng.integers(1 << 32, size=2)

    def entries(cache_size: int, suffix: str = "") -> None:
        # The same memory and the same inputs for every cache size.
        llr = _full_llr(2000, 25, np.random.default_rng(seeds[0]), cache_size)
        xs = _inputs(np.random.default_rng(seeds[1]), _FRESH)
        counter = iter(range(1 << 62))
        pair = np.empty((2, 2))

        def query():
            llr.value_and_jacobian(xs[next(counter) & mask])

        def update():
            x = xs[next(counter) & mask]
            llr.update(x, 0.01, math.sin(x[0]))

        def query_update():
            x = xs[next(counter) & mask]
            llr.value_and_jacobian(x)
            llr.update(x, 0.01, math.sin(x[0]))

        def agent_step():
            j = next(counter)
            x = xs[j & mask]
            pair[0] = xs[(j + 1) & mask]
            pair[1] = x
            llr.predict(pair)
            llr.update(x, 0.01, math.sin(x[0]))

        if not suffix:
            costs["llr/query"] = _per_call(query, min_time)
        costs["llr/update" + suffix] = _per_call(update, min_time)
        costs["llr/query+update" + suffix] = _per_call(query_update, min_time)
        costs["llr/agent-step" + suffix] = _per_call(agent_step, min_time)
        if not suffix:
            llr.trace_decay = 0.0
            costs["llr/update/trace_decay=0"] = _per_call(update, min_time)
            llr.trace_decay = 0.6305

    entries(4)
    entries(0, "/cache=0")


#: Updates between two resets of the traces in the scale entries: the pendulum's episode.
EPISODE = 100


def _scale_costs(
    prefix: str, memory: int, rng: np.random.Generator, costs: dict[str, float], min_time: float
) -> None:
    """The LLR's costs as its memory grows: a full memory of ``memory`` rows, k = 25, over
    the pendulum's 2-D states (``llr``, the critic's weights) or a 5-D input in [-1, 1]^5
    (``llr5``: the cart-pole's process model, 4 states and the action), uniformly spread --
    for an index the hard case (an agent's samples lie along its trajectories: ``docs/
    speed.md``) -- under ``search = "auto"`` (what an agent gets: an index from
    ``_index.AUTO_FROM`` rows, used where it wins) and, as ``.../brute``, by brute force:

    * ``PREFIX/query/N=...``: value and Jacobian at one of 64 inputs in turn (too many for
      the neighbour cache: each query is a search); ``llr/query`` is N = 2000's; the
      ``.../brute`` entries only where "auto" indexes (below it they are the same search);
    * ``PREFIX/batch/N=...``: ``predict`` at the 64 inputs at once, per input;
    * ``PREFIX/update/N=...``: an update (an insertion over the lowest-score row, with its
      own search and fit and the trace steps) at a fresh input, the traces reset every
      ``EPISODE`` updates as an agent resets them every episode (the trace steps go over
      the rows traced since);
    * ``PREFIX/query+update/N=...``: a query, then an update at the same fresh input.

    Memories of 20,000 rows and more are loaded (``load_state_dict``: rows at random, the
    index built afresh at the first search; the traces then reset, as an agent's are at the
    start of an episode), not learned sample by sample.
    """
    from mlac.approximators import LLR

    d = 2 if prefix == "llr" else 5
    settings = dict(memory_size=memory, neighbours=25, learning_rate=0.3, trace_decay=0.6305)
    if d == 2:
        settings |= dict(distance_weights=(1.0, 0.1), angle_dims=(True, False))

        def draw(n: int) -> np.ndarray:
            return _inputs(rng, n)
    else:

        def draw(n: int) -> np.ndarray:
            return rng.uniform(-1.0, 1.0, (n, d))

    def target(x: np.ndarray) -> float:
        return math.sin(x[0]) + (0.01 * x[1] if d == 2 else x[1] * x[2])

    if memory <= 2_000 and d == 2:
        llr = _full_llr(memory, 25, rng)
    elif memory <= 2_000:
        llr = _full_llr5(memory, 25, rng)
    else:
        inputs = draw(memory)
        llr = LLR(d, 1, **settings)
        llr.load_state_dict({
            "inputs": inputs, "outputs": np.array([[target(x)] for x in inputs]),
            "scores": rng.uniform(0.0, 1.0, memory), "traces": np.zeros(memory),
            "fill": np.array(memory),
        })  # fmt: skip
        llr.reset_traces()  # as an agent's at the start of an episode (a reload lists all)
    brute = LLR(d, 1, search="brute", **settings)
    brute.load_state_dict(llr.state_dict())
    queries, fresh = draw(64), draw(_FRESH)
    counter = iter(range(1 << 62))
    mask = _FRESH - 1
    searches = [("", llr), ("/brute", brute)] if llr.indexed else [("", llr)]
    for name, which in searches:
        if (prefix, memory, name) != ("llr", 2_000, ""):  # that one is llr/query
            costs[f"{prefix}/query/N={memory}{name}"] = _per_call(
                lambda which=which: which.value_and_jacobian(queries[next(counter) & 63]),
                min_time,
            )
        costs[f"{prefix}/batch/N={memory}{name}"] = (
            _per_call(lambda which=which: which.predict(queries), min_time) / 64
        )

    def update() -> None:
        j = next(counter)
        if j % EPISODE == 0:
            llr.reset_traces()
        x = fresh[j & mask]
        llr.update(x, 0.01, target(x))

    def query_update() -> None:
        j = next(counter)
        if j % EPISODE == 0:
            llr.reset_traces()
        x = fresh[j & mask]
        llr.value_and_jacobian(x)
        llr.update(x, 0.01, target(x))

    costs[f"{prefix}/update/N={memory}"] = _per_call(update, min_time)
    costs[f"{prefix}/query+update/N={memory}"] = _per_call(query_update, min_time)


def approximator_costs(quick: bool = False) -> dict[str, float]:
    """Per-call costs of the approximators at the paper's sizes (see ``_llr_costs``); ``quick``
    times shorter runs and leaves out the largest memory."""
    from mlac.approximators import RBF

    rng = np.random.default_rng(0)
    x = np.array([0.3, 1.0])
    costs: dict[str, float] = {}
    min_time = 0.05 if quick else 0.2
    _llr_costs(rng, costs, min_time)
    for memory in (2_000, 20_000) if quick else (2_000, 20_000, 200_000):
        _scale_costs("llr", memory, rng, costs, min_time)
        _scale_costs("llr5", memory, rng, costs, min_time)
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
    costs["rbf/value_grad"] = _per_call(lambda: rbf.value_and_jacobian(x), min_time)
    costs["rbf/update"] = _per_call(lambda: rbf.update(x, 0.01, 0.0), min_time)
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
    costs["rbf3/value_grad"] = _per_call(lambda: process.value_and_jacobian(z), min_time)
    return costs


#: The approximator ``mlac bench`` times every algorithm with on other environments than the
#: pendulum: LLR, whose presets carry over to any task (an RBF grid grows exponentially with
#: the state's dimension).
OTHER_ENV_APPROXIMATOR = registry.DEFAULT_APPROXIMATOR


def registered_combinations() -> tuple[tuple[str, str], ...]:
    """Every registered (algorithm, approximator) pair (``mlac.registry``), in registration
    order: what ``mlac bench`` times on the pendulum."""

    return tuple(
        (algo, approx)
        for algo in registry.algorithm_names()
        for approx in registry.approximator_names()
    )


def other_env_combinations() -> tuple[tuple[str, str], ...]:
    """Every registered algorithm with ``OTHER_ENV_APPROXIMATOR``: what ``mlac bench`` times
    on other environments."""

    return tuple((algo, OTHER_ENV_APPROXIMATOR) for algo in registry.algorithm_names())


def step_costs(
    warmup_episodes: int = 25,
    rounds: int = 20,
    env: str | None = None,
    combinations: tuple[tuple[str, str], ...] | None = None,
) -> dict[str, float]:
    """Per-control-step costs (environment included) of agents, and of the bare environment.

    On the paper's pendulum (``env`` None) these are every registered combination
    (``registered_combinations``: the six of Table I, and any algorithm or approximator
    registered since), named ``step/<algo>-<approx>``; on another environment (any
    ``envs.make`` name) every algorithm with LLR (``other_env_combinations``), their presets
    carried over, named ``step/<env>/<algo>-<approx>``, and the bare step
    ``step/<env>/env``.  The agents run ``warmup_episodes`` learning episodes first (their
    memories fill).

    The measurements are interleaved: each of ``rounds`` rounds times one bare episode and
    one learning episode of every combination, and each cost is the fastest round, so that
    a slow spell of the machine does not fall on one name only.
    """
    from mlac import config as cfg
    from mlac.agents import make_agent
    from mlac.app.tasks import make_environment, preset_for, resolve_config, task_info
    from mlac.loop import EnvironmentLoop

    if env is None:
        prefix, pairs = "step", combinations or registered_combinations()
        configs = {c: resolve_config(cfg.preset(*c, "quick")) for c in pairs}
    else:
        prefix, pairs = f"step/{env}", combinations or other_env_combinations()
        configs = {c: resolve_config(preset_for(*c, "quick", env)) for c in pairs}
    bare = make_environment(next(iter(configs.values())), 0)
    action = task_info(bare).action_high.copy()

    def bare_episode() -> float:
        start = time.perf_counter()
        ts = bare.reset()
        steps = 0
        while not ts.last():
            ts = bare.step(action)
            steps += 1
        return (time.perf_counter() - start) / steps

    loops = {}
    for (algo, approx), config in configs.items():
        environment = make_environment(config, 0)
        agent = make_agent(config, task_info(environment), np.random.default_rng(0))
        loop = EnvironmentLoop(environment, agent)
        for _ in range(warmup_episodes):
            loop.run_episode()
        loops[f"{prefix}/{algo}-{approx}"] = loop
    best = dict.fromkeys([f"{prefix}/env", *loops], math.inf)
    for _ in range(rounds):
        best[f"{prefix}/env"] = min(best[f"{prefix}/env"], bare_episode())
        for name, loop in loops.items():
            result = loop.run_episode()
            best[name] = min(best[name], result.wall_time / result.steps)
    return {name: value * 1e6 for name, value in best.items()}


#: The environments besides the pendulum on which ``mlac bench`` always times the agents.
STEP_ENVIRONMENTS = ("cartpole/swingup", "dm_control:cartpole/swingup")


def environments(env: str | None) -> list[str]:
    """The environments ``--env`` names: one name, comma-separated names, or a benchmark
    task set (``mlac.app.benchmark.tasks.SETS``: every task of ``mlac benchmark``)."""
    if env is None:
        return []
    from mlac.app.benchmark.tasks import SETS

    if env in SETS:
        return [t.env for t in SETS[env]]
    return [name.strip() for name in env.split(",") if name.strip()]


def run(json_output: bool = False, quick: bool = False, env: str | None = None) -> dict[str, float]:
    """Measures and prints all costs (a table, or one JSON object of name -> microseconds):
    the approximators, every registered agent on the pendulum (with its cost hint), every
    algorithm with LLR on ``STEP_ENVIRONMENTS`` (this package's cart-pole and dm-control's),
    and on each environment of ``env`` when given
    (``environments``: e.g. ``suite``, the benchmark's suite tasks)."""
    import json

    warmup, rounds = (3, 3) if quick else (25, 20)
    costs = approximator_costs(quick=quick)
    costs.update(step_costs(warmup_episodes=warmup, rounds=rounds))
    for name in dict.fromkeys([*STEP_ENVIRONMENTS, *environments(env)]):
        if name != "pendulum/swingup":
            costs.update(step_costs(warmup_episodes=warmup, rounds=rounds, env=name))
    if json_output:
        print(json.dumps({k: round(v, 3) for k, v in costs.items()}))
    else:
        for name, value in costs.items():
            extra = ""
            if name.startswith("step/"):
                base = name.rsplit("/", 1)[0] + "/env" if name.count("/") > 1 else "step/env"
                extra = f"  ({value / costs[base]:.2f} x {base}{_hint(name, costs)})"
            print(f"{name:36s} {value:9.2f} us{extra}")
    return costs


def _hint(name: str, costs: dict[str, float]) -> str:
    """For ``step/<algo>-<approx>`` on the pendulum: the algorithm's cost hint in the
    registry (its per-step cost relative to ``registry.COST_UNIT``'s, SAC, by which a study
    starts its costliest jobs first) beside the measured ratio, to check the hint by."""
    for algo, approx in registered_combinations():
        unit = f"step/{registry.COST_UNIT}-{approx}"
        if name == f"step/{algo}-{approx}" and costs.get(unit):
            hint = registry.algorithm(algo).cost
            return f"; {costs[name] / costs[unit]:.2f} x {unit}, cost hint {hint:g}"
    return ""
