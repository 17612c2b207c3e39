"""The ``mlac`` command line: ``train``, ``reproduce``, ``sweep``, ``sensitivity``, ``render``,
``bench``, ``optimum`` and ``demo``."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence


def _demo(args: argparse.Namespace) -> int:
    """Runs one swing-up episode under a hand-made energy-pumping controller."""
    import numpy as np

    import envs

    env = envs.load("pendulum", args.task)
    ts = env.reset()
    total, steps = 0.0, 0
    while not ts.last():
        angle, velocity = ts.observation["angle"][0], ts.observation["velocity"][0]
        # Energy relative to resting upright: J w^2 / 2 + m g l (cos(phi) - 1).
        energy = 0.5 * 1.91e-4 * velocity**2 + 0.055 * 9.81 * 0.042 * (np.cos(angle) - 1.0)
        if abs(angle) < 0.5:  # near upright: a PD balancing law
            u = -(10.0 * angle + 0.5 * velocity)
        elif energy < 0:  # pump energy: push along the velocity
            u = 3.0 if velocity >= 0 else -3.0
        else:
            u = 0.0
        ts = env.step(np.array([u]))
        total += ts.reward
        steps += 1
    still = envs.load("pendulum", args.task)  # the yardstick of this task, measured
    nothing, step = 0.0, still.reset()
    while not step.last():
        step = still.step(np.zeros(1))
        nothing += step.reward
    print(
        f"pendulum/{args.task}: {steps} steps of {env.control_timestep():.3f} s, "
        f"return {total:.1f} (doing nothing scores {nothing:.1f}), final angle "
        f"{ts.observation['angle'][0]:+.3f} rad"
    )
    return 0


class UsageError(Exception):
    """A user error: printed as one line, exit status 2."""


def _train(args: argparse.Namespace) -> int:
    """Runs learning experiments and writes the run folder."""
    from mlac import config as cfg
    from mlac.app.execute import SchedulerUnreachable
    from mlac.app.train import RunFolderError, train

    config = _configure(args)
    if args.seeds is not None and args.seeds < 1:
        raise UsageError(f"--seeds must be >= 1, got {args.seeds}")
    _check_workers(args.workers)
    seeds = [args.seed] if args.seed is not None else list(range(args.seeds or 10))
    run = f"{config.algo}-{args.approx}-{args.tuning}"
    where = "" if config.env == cfg.DEFAULT_ENV else f"{_slug(config.env)}/"
    out = args.out or f"runs/train/{where}{run}"
    try:
        result = train(
            config,
            seeds,
            out,
            workers=args.workers,
            progress=not args.quiet,
            force=args.force,
            scheduler=args.scheduler,
        )
    except (RunFolderError, SchedulerUnreachable) as e:
        raise UsageError(str(e)) from None
    finals = [r[-1] for r in result.returns.values() if len(r) == config.episodes]
    for _, error in sorted(result.errors.items()):
        print(f"mlac: {error} (its episodes are in returns.csv)", file=sys.stderr)
    if finals:
        diverged = f", {len(result.errors)} diverged" if result.errors else ""
        print(
            f"{len(finals)} experiment(s) of {config.episodes} episodes in "
            f"{result.wall_time:.1f} s{diverged}; mean final return "
            f"{sum(finals) / len(finals):.1f}; results in {result.out}"
        )
    if args.video and (result.out / f"agent-seed{seeds[0]}.npz").is_file():
        from render import render_agent

        agent = result.out / f"agent-seed{seeds[0]}.npz"
        video, _ = render_agent(agent, result.out / "swingup.mp4")
        print(f"video: {video}")
    return 0


def _configure(args: argparse.Namespace):
    """The resolved configuration of ``mlac train``: the preset for the environment (Table I
    on the paper's tasks, carried over elsewhere) with ``--config``, ``--set``, ``--env`` /
    ``--model`` and ``--episodes`` applied, then the fields the task implies."""
    from envs import registry
    from mlac import config as cfg
    from mlac.app.tasks import configure

    assignments = _assignments(args.set)
    env = f"{registry.MJCF_PREFIX}{args.model}" if args.model else args.env

    def overrides(config):
        if args.config:
            config = cfg.load_toml(args.config, config)
        for name, value in assignments:
            config = cfg.set_field(config, name, value)
        if env is not None:
            config = cfg.set_field(config, "env", env)
        if args.episodes is not None:
            config = cfg.set_field(config, "episodes", args.episodes)
        return config

    try:
        return configure(args.algo, args.approx, args.tuning, overrides)
    except cfg.ConfigError:
        raise
    except ValueError as e:  # the environment cannot be built: one line, exit status 2
        raise UsageError(str(e)) from None


def _slug(env: str) -> str:
    """A folder name for an environment name."""
    from pathlib import Path

    from envs import registry

    parsed = registry.parse(env)
    if parsed.source == "mjcf":
        return Path(parsed.path).stem
    prefix = "dm_control-" if parsed.source == "dm_control" else ""
    return f"{prefix}{parsed.domain}-{parsed.task}"


def _check_workers(workers: int | None) -> None:
    if workers is not None and workers < 1:
        raise UsageError(f"--workers must be >= 1, got {workers}")


def _assignments(items: Sequence[str] | None) -> list[tuple[str, object]]:
    """The (dotted name, value) pairs of ``--set NAME=VALUE`` options (values read as TOML)."""
    pairs = []
    for item in items or []:
        name, equals, value = item.partition("=")
        if not equals:
            raise UsageError(f"--set expects NAME=VALUE, got {item!r}")
        pairs.append((name, toml_value(value)))
    return pairs


def toml_value(text: str) -> object:
    """The value of ``--set NAME=VALUE``: VALUE read as TOML, or as the plain string."""
    from mlac.config import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _reproduce(args: argparse.Namespace) -> int:
    """Runs (or resumes) the paper's studies, then writes figures, metrics and the report."""
    from pathlib import Path

    from mlac import config as cfg
    from mlac.app.report import load_reference_runs, write_report
    from mlac.app.reproduce import StudyError, consolidate, run_study

    tunings = ["quick", "best"] if args.tuning == "both" else [args.tuning]
    _check_workers(args.workers)
    out = Path(args.out)
    try:
        result = run_study(
            out,
            tunings,
            args.experiments,
            args.episodes,
            args.workers,
            args.force,
            not args.quiet,
            overrides=_assignments(args.set),
            scheduler=args.scheduler,
        )
    except cfg.ConfigError:  # main prints it
        raise
    except (StudyError, ValueError) as e:
        raise UsageError(str(e)) from None
    diverged = [(n, e) for n, seeds in result.errors.items() for e in seeds.values()]
    for name, error in diverged:
        print(f"mlac: {name}: {error} (counted in the report)", file=sys.stderr)
    if result.returns:
        consolidate(out, result.returns)
        reference = load_reference_runs(Path(args.reference)) if args.reference else None
        report = write_report(out, result.returns, reference, errors=result.errors)
        print(
            f"{result.ran} experiment(s) run in {result.wall_time / 60:.1f} min; "
            f"{len(result.returns)} configuration(s) complete, {len(diverged)} experiment(s) "
            f"diverged; report: {report}"
        )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    """Runs (or resumes) a grid sweep, then ranks its points; ``--plot A B``: a heat-map."""
    from pathlib import Path

    from mlac.app import ranking
    from mlac.app import sweep as sw

    if args.grid is None and args.out is None:
        raise UsageError("give --grid FILE.toml (a sweep to run) or --out DIR (one to plot)")
    try:
        if args.grid is not None:
            grid = sw.load_grid(args.grid)
            out = Path(args.out or f"runs/sweeps/{Path(args.grid).stem}")
        else:  # the results on disk, nothing run
            out = Path(args.out)
            grid, _ = sw.load_sweep(out)
        if grid.kind != "grid":
            raise UsageError(f"{out} holds a sensitivity study, not a grid sweep")
        if args.plot:
            ranking.check_heatmap(grid, *args.plot, args.criterion)
        if args.grid is not None:
            result = _run_points(args, grid, out, args.experiments, args.episodes)
        else:
            result = sw.read_sweep(out)
        _report_divergences(result)
        table = ranking.write_ranking(result, out)
        print(f"ranking: {table}; best points: {out}/best-first50.toml, {out}/best-last50.toml")
        if args.plot:
            print(f"heat-map: {ranking.heatmap(result, *args.plot, out, args.criterion)}")
    except ValueError as e:  # SweepError, SchedulerUnreachable, a bad --plot
        raise UsageError(str(e)) from None
    return 0


def _run_points(args, sweep, out, experiments, episodes):
    from mlac.app.sweep import run_sweep

    _check_workers(args.workers)
    result = run_sweep(
        sweep,
        out,
        experiments,
        episodes,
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


def _sensitivity(args: argparse.Namespace) -> int:
    """One-at-a-time deviations around a configuration: table and plot."""
    from pathlib import Path

    from mlac.app import ranking
    from mlac.app import sweep as sw

    try:
        fixed = sw.toml_overrides(args.config) if args.config else {}
        fixed |= dict(_assignments(args.set))
        base = sw.Sweep(args.algo, args.approx, args.tuning, fixed)
        config = sw.base_config(base, args.episodes)
        parameters = (
            tuple(p.strip() for p in args.params.split(",") if p.strip())
            if args.params
            else sw.default_parameters(config)
        )
        factors = tuple(_numbers(args.factors, "--factors"))
        if not factors or any(not (0 < f < float("inf")) or f == 1 for f in factors):
            raise UsageError(
                f"--factors must be finite positive numbers other than 1, got {args.factors}"
            )
        sweep = sw.Sweep(args.algo, args.approx, args.tuning, base.fixed, {}, parameters, factors)
        out = Path(args.out or f"runs/sensitivity/{args.algo}-{args.approx}-{args.tuning}")
        result = _run_points(args, sweep, out, args.experiments, args.episodes)
        _report_divergences(result)
        table, plot = ranking.write_sensitivity(result, out)
        print(f"table: {table}; plot: {plot}")
    except ValueError as e:  # SweepError, ConfigError, SchedulerUnreachable
        raise UsageError(str(e)) from None
    return 0


def _numbers(text: str, option: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{option} must be numbers separated by commas, got {text!r}") from None


def _parse_size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--size must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}") from None
    return width, height


def _render(args: argparse.Namespace) -> int:
    """Replays a greedy episode of a saved agent offscreen and writes MP4 or GIF."""
    from mlac.app.experiment import agent_file, read_agent_file
    from render import render_agent

    try:
        saved = read_agent_file(agent_file(args.agent))
        final = saved.episode is not None and saved.config.agent.greedy_final_episode
        what = "the final greedy episode" if final else "a greedy episode (not the training's)"
        path, trajectory = render_agent(
            args.agent, args.out, args.camera, _parse_size(args.size), args.fps, args.slow_motion
        )
    except ValueError as e:  # RenderError is a ValueError
        raise UsageError(str(e)) from None
    duration = trajectory.duration
    print(f"wrote {path}: {what}, return {trajectory.episode_return!r} over {duration:.2f} s")
    return 0


def _bench(args: argparse.Namespace) -> int:
    """Prints microseconds per approximator call and per control step."""
    from mlac.app.bench import run

    try:
        run(json_output=args.json, quick=args.quick, env=args.env)
    except ValueError as e:  # an environment that cannot be built
        raise UsageError(str(e)) from None
    return 0


def _optimum(args: argparse.Namespace) -> int:
    """Prints the task's optimal return (the committed cache, or computed anew)."""
    from mlac.app.optimum import compute_optimum, load_optimum, write_cache

    try:
        found = compute_optimum(args.env) if args.compute else load_optimum(args.env)
    except ValueError as e:  # an environment without an optimum
        raise UsageError(str(e)) from None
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


def _executor_options(parser: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--scheduler``: where the experiments run (``mlac.app.execute``)."""
    parser.add_argument(
        "--workers",
        type=int,
        help="worker processes of the local Dask cluster (default: all cores); 1 runs the "
        "experiments in this process",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster of this scheduler (e.g. tcp://HOST:8786) instead",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mlac`` command."""
    parser = argparse.ArgumentParser(
        prog="mlac", description="Model-learning actor-critic RL on MuJoCo plants."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    train = sub.add_parser("train", help="run learning experiments (Table I presets)")
    train.add_argument("--algo", required=True, choices=["sac", "mlac", "rmac"])
    train.add_argument("--approx", required=True, choices=["rbf", "llr"])
    train.add_argument("--tuning", default="quick", choices=["quick", "best"])
    train.add_argument("--config", help="TOML file overriding any configuration field")
    train.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="set a field by its dotted name"
    )
    train.add_argument("--episodes", type=int, help="episodes per experiment (default 600)")
    seeds = train.add_mutually_exclusive_group()
    seeds.add_argument("--seeds", type=int, help="run seeds 0 .. N-1 (default 10)")
    seeds.add_argument("--seed", type=int, help="run this one seed")
    where = train.add_mutually_exclusive_group()
    where.add_argument(
        "--env",
        help="environment: DOMAIN/TASK (pendulum/swingup, the default; cartpole/swingup), "
        "dm_control:DOMAIN/TASK (any dm-control suite task) or mjcf:FILE.xml",
    )
    where.add_argument("--model", metavar="FILE.xml", help="an MJCF plant (the generic task)")
    train.add_argument("--out", help="output folder (default runs/train/ENV/ALGO-APPROX-TUNING)")
    train.add_argument("--force", action="store_true", help="replace an earlier run in --out")
    _executor_options(train)
    train.add_argument("--quiet", action="store_true", help="no progress line")
    train.add_argument(
        "--video", action="store_true", help="render the first seed's final greedy episode"
    )
    train.set_defaults(func=_train)

    rep = sub.add_parser("reproduce", help="the paper's Table I studies, figures and report")
    rep.add_argument("--tuning", default="both", choices=["quick", "best", "both"])
    rep.add_argument("--experiments", type=int, default=30, help="per configuration (30)")
    rep.add_argument("--episodes", type=int, default=600, help="per experiment (600)")
    rep.add_argument("--out", default="runs/paper", help="output folder (runs/paper)")
    rep.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="set a field, by its dotted name, in every configuration that has it",
    )
    _executor_options(rep)
    rep.add_argument("--force", action="store_true", help="discard results of other configs")
    rep.add_argument(
        "--reference",
        default="runs/libacrl",
        help="folder of the reference-code runs to compare with (runs/libacrl; '' for none)",
    )
    rep.add_argument("--quiet", action="store_true", help="no progress line")
    rep.set_defaults(func=_reproduce)

    swp = sub.add_parser("sweep", help="learning experiments over a grid of parameters")
    swp.add_argument("--grid", metavar="FILE.toml", help="the grid file (algo, approx, [grid])")
    swp.add_argument("--experiments", type=int, default=30, help="per grid point (30)")
    swp.add_argument("--episodes", type=int, default=600, help="per experiment (600)")
    swp.add_argument("--out", help="output folder (default runs/sweeps/GRID-FILE-NAME)")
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
    sen.add_argument("--algo", required=True, choices=["sac", "mlac", "rmac"])
    sen.add_argument("--approx", required=True, choices=["rbf", "llr"])
    sen.add_argument("--tuning", default="best", choices=["quick", "best"])
    sen.add_argument(
        "--params",
        help="dotted names, comma-separated (default: the learning rates, LLR neighbours and "
        "critic.lam)",
    )
    sen.add_argument("--factors", default="0.5,0.7,1.4,2", help="multiples (0.5,0.7,1.4,2)")
    sen.add_argument(
        "--config", help="a TOML file of fields fixed at every point (e.g. a sweep's best point)"
    )
    sen.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="fix a field at every point"
    )
    sen.add_argument("--experiments", type=int, default=30, help="per point (30)")
    sen.add_argument("--episodes", type=int, default=600, help="per experiment (600)")
    sen.add_argument("--out", help="output folder (default runs/sensitivity/ALGO-APPROX-TUNING)")
    sen.add_argument("--force", action="store_true", help="discard another study's results")
    _executor_options(sen)
    sen.add_argument("--quiet", action="store_true", help="no progress bar")
    sen.set_defaults(func=_sensitivity)

    ren = sub.add_parser("render", help="video of a greedy episode of a saved agent")
    ren.add_argument("--agent", required=True, help="agent-seed<S>.npz, or a run folder")
    ren.add_argument("--out", default="swingup.mp4", help="output .mp4 or .gif (swingup.mp4)")
    ren.add_argument(
        "--camera", help="camera name (default: 'fixed', else the model's first, else free)"
    )
    ren.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (640x480)")
    ren.add_argument("--fps", type=float, default=30.0, help="frames per second of video (30)")
    ren.add_argument(
        "--slow-motion", type=float, default=1.0, help="simulated time slowed by this factor"
    )
    ren.set_defaults(func=_render)

    bench = sub.add_parser("bench", help="print microseconds per call and per control step")
    bench.add_argument("--json", action="store_true", help="one JSON object: name -> us")
    bench.add_argument("--quick", action="store_true", help="shorter runs, fewer sizes")
    bench.add_argument(
        "--env", help="also time the agents' steps on this environment (as train --env)"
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


def _terminate(signum, frame) -> None:
    """SIGTERM ends the command as Ctrl-C does: the executor's workers are closed and the
    results written so far stay."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mlac`` console script."""
    args = build_parser().parse_args(argv)
    from mlac.config import ConfigError
    from mlac.errors import WorkersLost

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        return args.func(args)
    except (UsageError, ConfigError) as e:
        print(f"mlac: error: {e}", file=sys.stderr)
        return 2
    except WorkersLost as e:
        print(f"mlac: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("mlac: interrupted", file=sys.stderr)
        return 130
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
