"""The ``mlac`` command line: arguments -> configuration -> one call into ``mlac.app``.

Commands: ``train``, ``reproduce``, ``benchmark``, ``tune``, ``sweep``, ``sensitivity``, ``render``,
``bench``, ``optimum`` and ``demo``.  The algorithm and approximator choices are the registry's
(``mlac.registry``).  Errors are translated in one place, ``main``: the package raises a
``ValueError`` for what a user can fix (``ConfigError``, ``SweepError``, ``StudyError``,
``RunFolderError``, ``RenderError``, ``TuneError``, ``SpaceError``, ``SchedulerUnreachable``,
an environment that cannot be built), printed as one line with exit status 2; ``WorkersLost``
exits 1; Ctrl-C exits 130 and SIGTERM 143, the runners keeping every result finished before
and the last line saying what was kept and the command that resumes.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import signal
import sys
import threading
from collections.abc import Iterator, Sequence


class UsageError(ValueError):
    """A user error the CLI itself finds: printed as one line, exit status 2."""


#: Where the commands write when ``--out`` is not given (``mlac train``: ``runs/train``): a
#: folder git ignores, so that no default run meets the results committed in ``runs/``,
#: which only an explicit ``--out`` writes.
LOCAL = "runs/local"


# ----------------------------------------------------------------------------- commands


@contextlib.contextmanager
def _keeps(out) -> Iterator[None]:
    """An interruption inside says that the experiments finished so far are kept in ``out``
    (unless a runner said what it keeps): the last line of an interrupted command."""
    try:
        yield
    except KeyboardInterrupt as e:
        if not getattr(e, "kept", ""):
            finished = getattr(e, "finished", None)
            by = f" ({finished} by this call)" if finished is not None else ""
            e.kept = f"every experiment finished{by} is kept in {out}"
        raise


def _train(args: argparse.Namespace) -> int:
    """Runs learning experiments (resuming an unfinished run) and writes the run folder."""
    from mlac.app.train import run_folder, train

    config = _configure(args)
    seeds = [args.seed] if args.seed is not None else list(range(args.seeds))
    out = args.out or run_folder(config, args.tuning, config_file=args.config)
    result = train(
        config,
        seeds,
        out,
        workers=args.workers,
        progress=not args.quiet,
        force=args.force,
        scheduler=args.scheduler,
        video=args.video,
        x_axis=args.x_axis,
    )
    for _, error in sorted(result.errors.items()):
        print(f"mlac: {error} (its episodes are in returns.csv)", file=sys.stderr)
    finals = [r[-1] for r in result.returns.values() if len(r) == config.episodes]
    if finals:
        diverged = f", {len(result.errors)} diverged" if result.errors else ""
        earlier = f" ({len(result.resumed)} from an earlier call)" if result.resumed else ""
        print(
            f"{len(finals)} experiment(s) of {config.episodes} episodes{earlier} in "
            f"{result.wall_time:.1f} s{diverged}; mean final return "
            f"{sum(finals) / len(finals):.1f}; results in {result.out}"
        )
    if result.video is not None:
        print(f"video: {result.video}")
    return 0


def _configure(args: argparse.Namespace):
    """The resolved configuration of ``mlac train``: the preset for the environment (Table I
    on the paper's tasks, carried over elsewhere) with ``--config``, ``--set``, ``--env`` /
    ``--model`` and ``--episodes`` applied, then the fields the task implies."""
    from envs import registry
    from mlac import config as cfg
    from mlac.app.tasks import configure

    env = f"{registry.MJCF_PREFIX}{args.model}" if args.model else args.env

    def overrides(config):
        if args.config:
            config = cfg.load_toml(args.config, config)
        for name, value in args.set or ():
            config = cfg.set_field(config, name, value)
        if env is not None:
            config = cfg.set_field(config, "env", env)
        if args.episodes is not None:
            config = cfg.set_field(config, "episodes", args.episodes)
        return config

    return configure(args.algo, args.approx, args.tuning, overrides)


def _reproduce(args: argparse.Namespace) -> int:
    """Runs (or resumes) the paper's studies, then writes figures, metrics and the report."""
    from mlac.app import paper
    from mlac.app.reproduce import reproduce

    tunings = list(paper.TUNINGS) if args.tuning == "both" else [args.tuning]
    with _keeps(args.out):
        result, report = reproduce(
        args.out, tunings, args.experiments, args.episodes, args.reference,
            workers=args.workers, force=args.force, progress=not args.quiet,
            overrides=args.set or (), scheduler=args.scheduler, future_work=args.future_work,
        )  # fmt: skip
    diverged = [(n, e) for n, seeds in result.errors.items() for e in seeds.values()]
    for name, error in diverged:
        print(f"mlac: {name}: {error} (counted in the report)", file=sys.stderr)
    if report is not None:
        print(
            f"{result.ran} experiment(s) run in {result.wall_time / 60:.1f} min; "
            f"{len(result.returns)} configuration(s) complete, {len(diverged)} experiment(s) "
            f"diverged; report: {report}"
        )
    return 0


def _benchmark(args: argparse.Namespace) -> int:
    """Runs (or resumes) the benchmark over tasks and learners, then writes its report."""
    from mlac import defaults
    from mlac.app.benchmark import report, run, tasks

    chosen = tasks.parse_tasks(args.tasks)
    learners = tasks.parse_learners(args.algos)
    if args.steps is not None and args.steps < 1:
        raise UsageError(f"--steps must be >= 1, got {args.steps}")
    out = args.out or default_benchmark_out(args.steps, args.rules)
    with _keeps(out):
        run.run_benchmark(
            chosen,
            learners,
            out,
            steps=args.steps,
            experiments=args.experiments,
            workers=args.workers,
            scheduler=args.scheduler,
            force=args.force,
            progress=not args.quiet,
            rules=defaults.RULE_SETS[args.rules],
        )
    command = " ".join(["mlac benchmark", *sys.argv[2:]]) if sys.argv[1:2] == ["benchmark"] else ""
    print(f"report: {report.write_report(out, command or 'mlac benchmark')}")
    return 0


def default_benchmark_out(steps: int | None, rules: str) -> str:
    """``mlac benchmark``'s folder when ``--out`` is not given, under ``LOCAL`` (git ignores
    it: the committed run, ``runs/benchmark``, is written only by ``--out runs/benchmark``):
    ``runs/local/benchmark`` for the default budgets and rules, else a folder of their own,
    so that a smoke run (``--steps 2000``) or another rule set never meets a full run's
    cells: ``runs/local/benchmark-steps2000``, ``runs/local/benchmark-rules/no-memory``,
    ``runs/local/benchmark-rules/no-memory-steps2000``."""
    folder = "benchmark" if rules == "default" else f"benchmark-rules/{rules}"
    return f"{LOCAL}/{folder}" if steps is None else f"{LOCAL}/{folder}-steps{steps}"


def _tune(args: argparse.Namespace) -> int:
    """Runs (or resumes) an Optuna tuning and its confirmation, then writes its report."""
    from pathlib import Path

    from envs import registry
    from mlac import config as cfg
    from mlac import toml
    from mlac.app.tasks import configure
    from mlac.app.train import env_folder
    from mlac.app.tune import report, search, space

    start: dict[str, object] = toml.flat(toml.read(args.config)) if args.config else {}
    start |= dict(args.set or ())
    env = f"{registry.MJCF_PREFIX}{args.model}" if args.model else args.env
    if env is not None:
        start["env"] = env
    if args.episodes is not None:
        start["episodes"] = args.episodes

    def make(values: dict) -> cfg.ExperimentConfig:
        merged = toml.nested({**start, **values})
        return configure(
            args.algo, args.approx, args.tuning, lambda config: cfg.from_dict(merged, config)
        )

    base = make({})
    request = search.Request(
        label=f"{args.algo.upper()}-{args.approx.upper()} ({args.tuning}) on {base.env}",
        base=base,
        start=start,
        make=make,
        space=space.load(args.space, base),
        trials=args.trials,
        experiments=args.experiments,
        criterion=args.criterion,
        sampler=args.sampler,
        prune=args.prune,
        confirm=args.confirm,
        seed=args.seed,
    )
    out = Path(args.out or Path(LOCAL, "tuning") / f"{env_folder(base.env)}-{args.algo}-"
               f"{args.approx}")  # fmt: skip
    result = search.tune(
        request, out, args.storage, args.study, args.workers, args.scheduler, not args.quiet
    )
    command = " ".join(["mlac tune", *sys.argv[2:]]) if sys.argv[1:2] == ["tune"] else ""
    path = report.write_report(result, out, command or "mlac tune")
    c = result.confirmation
    confirmed = ""
    if c is not None:
        confirmed = (
            f"; confirmed on {len(c.seeds)} fresh seeds: best {c.best.mean():.1f}, start "
            f"{c.start.mean():.1f}, paired difference {(c.best - c.start).mean():+.1f} "
            f"(verdict: {report.verdict(c)})"
        )
    print(
        f"{result.ran} experiment(s) run in {result.wall_time / 60:.1f} min; best trial "
        f"{result.study.best_trial.number} ({result.study.best_value:.1f}){confirmed}; "
        f"report: {path}"
    )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    """Runs (or resumes) a grid sweep, then ranks its points; ``--plot A B``: a heat-map."""
    from pathlib import Path

    from mlac.app import ranking
    from mlac.app import sweep as sw

    if args.grid is None and args.out is None:
        raise UsageError("give --grid FILE.toml (a sweep to run) or --out DIR (one to plot)")
    if args.grid is not None:
        grid = sw.load_grid(args.grid)
        out = Path(args.out or f"{LOCAL}/sweeps/{Path(args.grid).stem}")
    else:  # the results on disk, nothing run
        out = Path(args.out)
        grid, _ = sw.load_sweep(out)
    if grid.kind != "grid":
        raise UsageError(f"{out} holds a sensitivity study, not a grid sweep")
    if args.plot:
        ranking.check_heatmap(grid, *args.plot, args.criterion)
    if args.grid is not None:
        result = _run_points(args, grid, out)
    else:
        result = sw.read_sweep(out)
    _report_divergences(result)
    table = ranking.write_ranking(result, out)
    print(f"ranking: {table}; best points: {out}/best-first50.toml, {out}/best-last50.toml")
    if args.plot:
        print(f"heat-map: {ranking.heatmap(result, *args.plot, out, args.criterion)}")
    return 0


def _sensitivity(args: argparse.Namespace) -> int:
    """One-at-a-time deviations around a configuration: table and plot."""
    from pathlib import Path

    from mlac.app import ranking
    from mlac.app import sweep as sw
    from mlac.app.train import run_folder

    fixed = sw.toml_overrides(args.config) if args.config else {}
    fixed |= dict(args.set or ())
    sweep = sw.sensitivity(
        args.algo, args.approx, args.tuning, fixed, args.episodes, args.params or (), args.factors
    )
    config = sw.base_config(sweep, args.episodes)
    out = Path(args.out or run_folder(config, args.tuning, f"{LOCAL}/sensitivity", args.config))
    result = _run_points(args, sweep, out)
    _report_divergences(result)
    table, plot = ranking.write_sensitivity(result, out)
    print(f"table: {table}; plot: {plot}")
    return 0


def _run_points(args: argparse.Namespace, sweep, out):
    from mlac.app.sweep import run_sweep

    with _keeps(out):
        result = run_sweep(
            sweep,
            out,
            args.experiments,
            args.episodes,
            workers=args.workers,
            scheduler=args.scheduler,
            force=args.force,
            progress=not args.quiet,
        )
    print(
        f"{result.ran} experiment(s) run in {result.wall_time / 60:.1f} min; "
        f"{len(result.returns)} of {len(result.points)} point(s) complete"
    )
    return result


def _report_divergences(result) -> None:
    for name, seeds in result.errors.items():
        for error in seeds.values():
            print(f"mlac: {name}: {error} (counted as a failure)", file=sys.stderr)


def _render(args: argparse.Namespace) -> int:
    """Replays a greedy episode of a saved agent offscreen and writes MP4 or GIF."""
    from mlac.app.render import render_agent

    episode = args.episode
    if episode is not None and episode != "switch":
        try:
            episode = int(episode)
        except ValueError:
            raise UsageError(
                f"--episode must be an episode's number (0-based) or 'switch', got {episode!r}"
            ) from None
    video = render_agent(
        args.agent, args.out, args.camera, args.size, args.fps, args.slow_motion, episode
    )
    if episode is None:
        what = (
            "the final greedy episode" if video.final else "a greedy episode (not the training's)"
        )
    else:
        what = f"episode {episode} as it ran in training" + (
            " (the switching agent's first MLAC episode)" if episode == "switch" else ""
        )
    ret, duration = video.trajectory.episode_return, video.trajectory.duration
    print(f"wrote {video.path}: seed {video.seed}'s {what}, return {ret!r} over {duration:.2f} s")
    return 0


def _bench(args: argparse.Namespace) -> int:
    """Prints microseconds per approximator call and per control step."""
    from mlac.app.bench import run

    run(json_output=args.json, quick=args.quick, env=args.env)
    return 0


def _optimum(args: argparse.Namespace) -> int:
    """Prints the task's optimal return (the committed cache, or computed anew)."""
    from mlac.app.optimum import compute_optimum, load_optimum, write_cache

    found = compute_optimum(args.env) if args.compute else load_optimum(args.env)
    if found is None:
        raise UsageError(f"no cached optimum for {args.env}; run mlac optimum --compute")
    if args.compute:
        print(f"wrote {write_cache(found)}")
    print(
        f"{found.env}: optimal return {found.episode_return:.4f} (the DP policy's rollout "
        f"{found.dp_return:.4f}; grid {found.n_theta} x {found.n_omega} states, "
        f"{found.n_inputs} inputs; L-BFGS-B ftol {found.ftol:g}, gtol {found.gtol:g})"
    )
    return 0


def _demo(args: argparse.Namespace) -> int:
    """One swing-up episode under the pendulum's hand-made controller."""
    from mlac.app.demo import run_demo

    r = run_demo(args.task)
    print(
        f"{r.env}: {r.steps} steps of {r.control_timestep:.3f} s, return "
        f"{r.episode_return:.1f} (doing nothing scores {r.nothing_return:.1f}), final angle "
        f"{r.final_angle:+.3f} rad"
    )
    return 0


# ----------------------------------------------------------------------------- arguments


def _count(text: str) -> int:
    """An integer >= 1 (``--seeds``, ``--workers``, ``--episodes``, ``--experiments``)."""
    if not re.fullmatch(r"\s*[+-]?\d+\s*", text) or int(text) < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return int(text)


def _seed(text: str) -> int:
    if not re.fullmatch(r"\s*\+?\d+\s*", text):
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return int(text)


def _assignment(text: str) -> tuple[str, object]:
    """``--set NAME=VALUE``: (dotted name, VALUE read as TOML, else the plain string)."""
    from mlac import toml

    name, equals, value = text.partition("=")
    if not equals or not name.strip():
        raise argparse.ArgumentTypeError(f"expects NAME=VALUE, got {text!r}")
    return name.strip(), toml.value(value)


def _size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if match is None:
        raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}")
    return int(match[1]), int(match[2])


def _factors(text: str) -> tuple[float, ...]:
    """``--factors``: finite positive numbers other than 1, comma-separated."""
    number = r"\s*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\s*"
    items = [v for v in text.split(",") if v.strip()]
    if not items or not all(re.fullmatch(number, v) for v in items):
        raise argparse.ArgumentTypeError(f"must be numbers separated by commas, got {text!r}")
    factors = tuple(float(v) for v in items)
    if any(not (0 < f < math.inf) or f == 1 for f in factors):
        raise argparse.ArgumentTypeError(
            f"must be finite positive numbers other than 1, got {text!r}"
        )
    return factors


def _names(text: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in text.split(",") if p.strip())


def search_criteria() -> tuple[str, ...]:
    """``mlac tune``'s criteria (``mlac.app.tune.search.CRITERIA``, without importing it)."""
    return ("first50", "last50", "final", "evaluation")


def _preset_options(parser: argparse.ArgumentParser, tuning: str) -> None:
    """``--algo``, ``--approx`` and ``--tuning``: the preset, by the registry's names."""
    from mlac import registry
    from mlac.config import TUNINGS

    parser.add_argument("--algo", required=True, choices=registry.algorithm_names())
    parser.add_argument("--approx", required=True, choices=registry.approx_names())
    parser.add_argument(
        "--tuning", default=tuning, choices=TUNINGS, help=f"the preset's tuning ({tuning})"
    )


def _executor_options(parser: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--scheduler``: where the experiments run (``mlac.app.execute``)."""
    parser.add_argument(
        "--workers",
        type=_count,
        help="worker processes of the local Dask cluster (default: all cores); 1 runs the "
        "experiments in this process",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster of this scheduler (e.g. tcp://HOST:8786) instead",
    )


#: What every ``--set`` help says of its values.
SET_VALUES = (
    '; repeatable. VALUE is read as TOML (0.3, [10, 5], true, "down"); anything else is '
    "taken as a plain string (down: no quotes needed). A name inside a table sets that key and "
    "keeps the others (task_kwargs.keyframe=down, then task_kwargs.time_limit=8 gives both)"
)


def _set_option(parser: argparse.ArgumentParser, help: str) -> None:
    parser.add_argument(
        "--set", action="append", type=_assignment, metavar="NAME=VALUE", help=help + SET_VALUES
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mlac`` command."""
    from mlac.app.train import RUN_FOLDER

    parser = argparse.ArgumentParser(
        prog=__package__.partition(".")[0],
        description="Model-learning actor-critic RL on MuJoCo plants.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    train = sub.add_parser("train", help="run learning experiments (Table I presets)")
    _preset_options(train, "quick")
    train.add_argument("--config", help="TOML file overriding any configuration field")
    _set_option(train, "set a field by its dotted name")
    train.add_argument("--episodes", type=_count, help="episodes per experiment (default 600)")
    seeds = train.add_mutually_exclusive_group()
    seeds.add_argument("--seeds", type=_count, default=10, help="run seeds 0 .. N-1 (10)")
    seeds.add_argument("--seed", type=_seed, help="run this one seed")
    where = train.add_mutually_exclusive_group()
    where.add_argument(
        "--env",
        help="environment: DOMAIN/TASK (pendulum/swingup, the default; cartpole/swingup), "
        "dm_control:DOMAIN/TASK (any dm-control suite task) or mjcf:FILE.xml",
    )
    where.add_argument("--model", metavar="FILE.xml", help="an MJCF plant (the generic task)")
    train.add_argument(
        "--out",
        help=f"output folder (default {RUN_FOLDER}, from the resolved configuration: ENV the "
        "environment, e.g. pendulum-swingup, dm_control-cartpole-balance or the model file's "
        "name; APPROX the approximator kind of its roles, e.g. llr, or rbf+llr where they "
        "differ; CONFIG the --config file's name, e.g. -best for best.toml). A rerun of the "
        "same configuration resumes it",
    )
    train.add_argument(
        "--force", action="store_true", help="replace an earlier run in --out, not resume it"
    )
    _executor_options(train)
    train.add_argument("--quiet", action="store_true", help="no progress line")
    train.add_argument(
        "--video",
        action="store_true",
        help="render the first seed's final greedy episode (agent-seed<S>.mp4)",
    )
    train.add_argument(
        "--x-axis",
        default="episode",
        choices=["episode", "minutes"],
        help="curve.png's x axis: episodes, or minutes of simulated time as in the paper's "
        "figures (episode)",
    )
    train.set_defaults(func=_train)

    rep = sub.add_parser("reproduce", help="the paper's Table I studies, figures and report")
    from mlac.app.paper import TUNINGS

    rep.add_argument("--tuning", default="both", choices=[*TUNINGS, "both"])
    rep.add_argument("--experiments", type=_count, default=30, help="per configuration (30)")
    rep.add_argument("--episodes", type=_count, default=600, help="per experiment (600)")
    rep.add_argument(
        "--out",
        default=f"{LOCAL}/paper",
        help=f"output folder ({LOCAL}/paper; the committed study: --out runs/paper)",
    )
    _set_option(rep, "set a field, by its dotted name, in every configuration that has it")
    _executor_options(rep)
    rep.add_argument("--force", action="store_true", help="discard results of other configs")
    rep.add_argument(
        "--reference",
        default="runs/libacrl",
        help="folder of the reference-code runs to compare with (runs/libacrl; '' for none)",
    )
    rep.add_argument(
        "--future-work",
        action="store_true",
        help="the paper's future work too (Section VI): mixed approximators and RMAC->MLAC "
        "switching in both tunings, their variants and tuned configurations, findings F1 "
        "and F2 and Fig. 3",
    )
    rep.add_argument("--quiet", action="store_true", help="no progress line")
    rep.set_defaults(func=_reproduce)

    ben = sub.add_parser(
        "benchmark", help="the learners over suite tasks and plants, beside baselines and peers"
    )
    from mlac.app.benchmark import tasks as bench_tasks

    ben.add_argument(
        "--tasks",
        metavar="NAME,...|SET",
        help="environment names, comma-separated, or a set: "
        + ", ".join(bench_tasks.SETS)
        + " (default: the default set, docs/benchmark.md)",
    )
    ben.add_argument(
        "--algos",
        metavar="ALGO-APPROX,...",
        help="learners, comma-separated (default "
        + ",".join(bench_tasks.DEFAULT_LEARNERS)
        + "; any registered pair)",
    )
    ben.add_argument(
        "--steps",
        type=int,
        help="budget in environment steps for every task (default: 100,000 on suite tasks, "
        "the paper's 600 episodes on this package's)",
    )
    ben.add_argument("--experiments", type=_count, default=10, help="seeds per cell (10)")
    ben.add_argument(
        "--out",
        help=f"output folder ({LOCAL}/benchmark; with --steps N {LOCAL}/benchmark-stepsN, with "
        f"--rules NAME {LOCAL}/benchmark-rules/NAME[-stepsN]; the committed run: --out "
        "runs/benchmark)",
    )
    ben.add_argument(
        "--force", action="store_true", help="recompute cells stored for other configurations"
    )
    from mlac import defaults as carry

    ben.add_argument(
        "--rules",
        choices=list(carry.RULE_SETS),
        default="default",
        help="the carry-over rules (default: the defaults'); another set measures a rule's "
        "effect (docs/other-plants.md)",
    )
    _executor_options(ben)
    ben.add_argument("--quiet", action="store_true", help="no progress bar")
    ben.set_defaults(func=_benchmark)

    tun = sub.add_parser("tune", help="automatic tuning with Optuna, confirmed on fresh seeds")
    _preset_options(tun, "quick")
    where = tun.add_mutually_exclusive_group()
    where.add_argument("--env", help="environment (as for train; default pendulum/swingup)")
    where.add_argument("--model", metavar="FILE.xml", help="an MJCF plant (the generic task)")
    tun.add_argument("--config", help="TOML file of the starting configuration's fields")
    _set_option(tun, "set a field of the starting configuration by its dotted name")
    tun.add_argument("--episodes", type=_count, help="episodes per experiment (default 600)")
    tun.add_argument(
        "--space", required=True, metavar="SPACE.toml", help="the search space (docs/tuning.md)"
    )
    tun.add_argument("--trials", type=_count, default=20, help="trials of the study (20)")
    tun.add_argument("--experiments", type=_count, default=5, help="seeds per trial (5)")
    tun.add_argument(
        "--criterion",
        default="last50",
        choices=search_criteria(),
        help="a trial's value: mean return of the first or last 50 learning episodes, the "
        "greedy final episode, or 10 greedy evaluation episodes after learning (last50)",
    )
    tun.add_argument("--sampler", default="tpe", choices=["tpe", "cmaes", "random"])
    tun.add_argument("--prune", action="store_true", help="prune trials (median pruner)")
    tun.add_argument(
        "--storage",
        metavar="URL",
        help="the study's database, an SQLAlchemy URL (default sqlite:///OUT/tuning.db)",
    )
    tun.add_argument("--study", default="mlac-tune", help="the study's name (mlac-tune)")
    tun.add_argument(
        "--confirm", type=_seed, default=30, help="fresh seeds of the confirmation (30; 0: none)"
    )
    tun.add_argument("--seed", type=_seed, default=0, help="the sampler's seed (0)")
    _executor_options(tun)
    tun.add_argument("--out", help=f"output folder (default {LOCAL}/tuning/ENV-ALGO-APPROX)")
    tun.add_argument("--quiet", action="store_true", help="no progress bar")
    tun.set_defaults(func=_tune)

    swp = sub.add_parser("sweep", help="learning experiments over a grid of parameters")
    swp.add_argument("--grid", metavar="FILE.toml", help="the grid file (algo, approx, [grid])")
    swp.add_argument("--experiments", type=_count, default=30, help="per grid point (30)")
    swp.add_argument("--episodes", type=_count, default=600, help="per experiment (600)")
    swp.add_argument("--out", help=f"output folder (default {LOCAL}/sweeps/GRID-FILE-NAME)")
    swp.add_argument("--force", action="store_true", help="discard another sweep's results")
    swp.add_argument(
        "--plot", nargs=2, metavar=("A", "B"), help="a heat-map over two grid parameters"
    )
    swp.add_argument(
        "--criterion",
        default="last50",
        choices=["first50", "last50", "final"],
        help="of the heat-map (last50)",
    )
    _executor_options(swp)
    swp.add_argument("--quiet", action="store_true", help="no progress bar")
    swp.set_defaults(func=_sweep)

    sen = sub.add_parser("sensitivity", help="one-at-a-time deviations around a configuration")
    _preset_options(sen, "best")
    sen.add_argument(
        "--params",
        type=_names,
        help="dotted names, comma-separated (default: the learning rates, LLR neighbours and "
        "critic.lam)",
    )
    sen.add_argument(
        "--factors", type=_factors, default=(0.5, 0.7, 1.4, 2.0), help="multiples (0.5,0.7,1.4,2)"
    )
    sen.add_argument(
        "--config", help="a TOML file of fields fixed at every point (e.g. a sweep's best point)"
    )
    _set_option(sen, "fix a field at every point")
    sen.add_argument("--experiments", type=_count, default=30, help="per point (30)")
    sen.add_argument("--episodes", type=_count, default=600, help="per experiment (600)")
    sen.add_argument(
        "--out", help=f"output folder (default {LOCAL}/sensitivity/ENV/ALGO-APPROX-TUNING)"
    )
    sen.add_argument("--force", action="store_true", help="discard another study's results")
    _executor_options(sen)
    sen.add_argument("--quiet", action="store_true", help="no progress bar")
    sen.set_defaults(func=_sensitivity)

    ren = sub.add_parser("render", help="video of an episode of a saved agent")
    ren.add_argument("--agent", required=True, help="agent-seed<S>.npz, or a run folder")
    ren.add_argument(
        "--out",
        help="output .mp4 or .gif (default: beside the agent file, agent-seed<S>.mp4, or "
        "agent-seed<S>-episode<N>.mp4 with --episode)",
    )
    ren.add_argument(
        "--camera", help="camera name (default: 'fixed', else the model's first, else free)"
    )
    ren.add_argument("--size", type=_size, default=(640, 480), help="WIDTHxHEIGHT (640x480)")
    ren.add_argument("--fps", type=float, default=30.0, help="frames per second of video (30)")
    ren.add_argument(
        "--slow-motion", type=float, default=1.0, help="simulated time slowed by this factor"
    )
    ren.add_argument(
        "--episode",
        help="replay this episode (0-based) of the experiment as it ran in training, or "
        "'switch': a switching agent's first MLAC episode (default: the final greedy episode)",
    )
    ren.set_defaults(func=_render)

    bench = sub.add_parser("bench", help="print microseconds per call and per control step")
    bench.add_argument("--json", action="store_true", help="one JSON object: name -> us")
    bench.add_argument("--quick", action="store_true", help="shorter runs, fewer sizes")
    bench.add_argument(
        "--env",
        help="also time the agents' steps on these environments (as train --env): a name, "
        "comma-separated names, or a benchmark set (default, paper, suite)",
    )
    bench.set_defaults(func=_bench)

    opt = sub.add_parser("optimum", help="the best achievable return of the swing-up task")
    opt.add_argument("--env", default="pendulum/swingup", help="the task (pendulum/swingup)")
    opt.add_argument(
        "--compute", action="store_true", help="compute it anew (about a minute) and cache it"
    )
    opt.set_defaults(func=_optimum)

    demo = sub.add_parser("demo", help="run one episode of a hand-made swing-up controller")
    demo.add_argument("--task", default="swingup", choices=["swingup", "balance"])
    demo.set_defaults(func=_demo)
    return parser


# ----------------------------------------------------------------------------- entry point


class _Signals:
    """``mlac``'s handlers of SIGINT (Ctrl-C) and SIGTERM, installed for one command: the
    first signal raises ``Interrupted`` in the main thread, so that the runners keep every
    result finished before, stop their workers and say what they kept; a second, while they
    do, is ignored (stopping takes at most the running episode), also after the command
    returned, while the process ends; a third ends the process at once, with the same exit
    status."""

    def __init__(self) -> None:
        self.count = 0
        self.previous: dict[int, object] = {}

    def __enter__(self) -> _Signals:
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self.previous[signum] = signal.signal(signum, self.handle)
        return self

    def __exit__(self, *exc) -> None:
        if self.count:  # interrupted: a signal that follows, while the process ends, counts
            return
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)

    def handle(self, signum, frame) -> None:
        from mlac.errors import Interrupted

        self.count += 1
        if self.count == 1:
            raise Interrupted(signum)
        if self.count >= 3:
            print(f"mlac: stopped at once by {_signal_name(signum)}", file=sys.stderr)
            sys.stderr.flush()
            os._exit(128 + signum)


def _signal_name(signum: int) -> str:
    return "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name


def interruption_line(error: KeyboardInterrupt, command: str) -> str:
    """The one line an interrupted command ends with: what stopped it, what it kept (a
    runner's ``kept``), and the command that resumes it."""
    signum = getattr(error, "signum", signal.SIGINT)
    line = f"mlac: interrupted by {_signal_name(signum)}"
    kept = getattr(error, "kept", "")
    if not kept:
        return f"{line}; nothing was written that a rerun needs"
    return f"{line}; {kept}; the same command resumes: {command}"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mlac`` console script; returns the exit status.

    The one place errors become messages: argparse's usage errors (status 2, as argparse
    prints them), a ``ValueError`` from the package -- a user error -- as one line, status
    2; ``WorkersLost`` as one line, status 1; an interruption, Ctrl-C or SIGTERM, as one
    line saying what was kept and the command that resumes, status 130 (SIGINT) or 143
    (SIGTERM).  ``MLAC_TRACEBACK=1`` in the environment shows the traceback of a user error
    instead.
    """
    import shlex

    from mlac.errors import WorkersLost

    argv = list(sys.argv[1:] if argv is None else argv)
    with _Signals():
        try:
            args = build_parser().parse_args(argv)
            return args.func(args)
        except SystemExit as e:  # argparse: --help, or a usage error it has printed
            return e.code if isinstance(e.code, int) else 0 if e.code is None else 2
        except KeyboardInterrupt as e:
            print(interruption_line(e, shlex.join(["mlac", *argv])), file=sys.stderr)
            return 128 + getattr(e, "signum", signal.SIGINT)
        except (ValueError, WorkersLost) as e:
            if os.environ.get("MLAC_TRACEBACK"):
                raise
            print(f"mlac: error: {e}", file=sys.stderr)
            return 1 if isinstance(e, WorkersLost) else 2


if __name__ == "__main__":
    sys.exit(main())
