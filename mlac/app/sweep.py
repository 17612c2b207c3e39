"""``mlac sweep`` and ``mlac sensitivity``: learning experiments at many points around a
configuration, as the paper tuned every algorithm x approximator ("by iterating over a grid
of parameters", 30 experiments per point), with a results store that survives faults.

A sweep is a base (``algo``, ``approx``, ``tuning`` and fixed ``[set]`` overrides of Table I's
preset) and its points: the product of a ``[grid]`` table's values (``mlac sweep``), or the
base and one-at-a-time deviations of chosen parameters by factors (``mlac sensitivity``).
Every (point, seed) is one job of the execution layer (``mlac.app.execute``) and one result
file ``<out>/point-NNN/seed-SS.npz``, written atomically as it arrives: a rerun skips the
files on disk, and a killed run loses only the experiments that had not finished.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac import registry, toml
from mlac.app import store
from mlac.app.execute import DaskExecutor, Job, JobOutput, run_jobs
from mlac.app.results import (
    atomic_write_text,
    config_hash,
    write_result,
)
from mlac.app.tasks import configure
from mlac.config import ConfigError, ExperimentConfig

#: The tables and keys of a grid file.
GRID_KEYS = ("algo", "approx", "tuning", "set", "grid")
#: The paper's tuning criteria (``mlac.app.analysis.Windows``): the mean return of the first
#: and of the last 50 learning episodes.
CRITERIA = ("first50", "last50")
#: The deviations of ``mlac sensitivity`` (multiples of the base value).
FACTORS = (0.5, 0.7, 1.4, 2.0)


class SweepError(ValueError):
    """A bad grid file or sensitivity request, or an output folder of another sweep."""


@dataclass(frozen=True)
class Point:
    """One point of a sweep.

    Attributes:
      name: Its folder, ``point-NNN``.
      values: Dotted field name -> value, set on top of the base.
      parameter: The deviated parameter (sensitivity), else None.
      factor: Its factor (sensitivity; 1 for the base point), else None.
    """

    name: str
    values: dict[str, object]
    parameter: str | None = None
    factor: float | None = None

    @property
    def label(self) -> str:
        if self.parameter is not None:
            return "base" if self.factor == 1 else f"{self.parameter} x{self.factor:g}"
        return ", ".join(f"{k}={v}" for k, v in self.values.items()) or "base"


@dataclass
class Sweep:
    """A sweep's base and the recipe of its points.

    Attributes:
      algo, approx, tuning: The preset (Table I).
      fixed: Dotted name -> value, set at every point (a grid file's ``[set]``).
      grid: Dotted name -> values: the grid's axes (``mlac sweep``).
      parameters: The parameters deviated one at a time (``mlac sensitivity``).
      factors: Their factors (``mlac sensitivity``).
    """

    algo: str
    approx: str
    tuning: str = "quick"
    fixed: dict[str, object] = field(default_factory=dict)
    grid: dict[str, list] = field(default_factory=dict)
    parameters: tuple[str, ...] = ()
    factors: tuple[float, ...] = ()

    @property
    def kind(self) -> str:
        return "sensitivity" if self.parameters else "grid"

    def to_json(self) -> dict:
        data = {"algo": self.algo, "approx": self.approx, "tuning": self.tuning}
        data |= {"set": self.fixed, "grid": self.grid}
        data |= {"parameters": list(self.parameters), "factors": list(self.factors)}
        return json.loads(json.dumps(data))

    def identity(self, episodes: int) -> str:
        """What makes two sweeps the same (their experiments may differ in number)."""
        text = json.dumps({"sweep": self.to_json(), "episodes": episodes}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_grid(path: str | Path) -> Sweep:
    """Reads a grid file (TOML): ``algo``, ``approx``, optional ``tuning`` ("quick"), an
    optional ``[set]`` table of fixed overrides and a ``[grid]`` table of dotted names ->
    lists of values.  Only its form is checked here; ``points`` checks every value.

    Raises:
      ConfigError: For an unreadable file or malformed TOML.
      SweepError: For a file of the wrong form, naming what is wrong.
    """
    path = Path(path)
    data = toml.read(path, "grid file")
    unknown = [k for k in data if k not in GRID_KEYS]
    if unknown:
        raise SweepError(
            f"grid file {path}: unknown key(s) {', '.join(map(repr, unknown))}; allowed: "
            f"{', '.join(GRID_KEYS)}"
        )
    for key, allowed in (
        ("algo", registry.algorithm_names()),
        ("approx", registry.approx_names()),
    ):
        if data.get(key) not in allowed:
            raise SweepError(
                f"grid file {path}: {key} must be one of {', '.join(allowed)}, "
                f"got {data.get(key)!r}"
            )
    tuning = data.get("tuning", "quick")
    if tuning not in cfg.TUNINGS:
        raise SweepError(
            f"grid file {path}: tuning must be one of {', '.join(cfg.TUNINGS)}, got {tuning!r}"
        )
    fixed, grid = data.get("set", {}), data.get("grid")
    if not isinstance(fixed, dict):
        raise SweepError(f"grid file {path}: [set] must be a table of dotted names = values")
    if not isinstance(grid, dict) or not grid:
        raise SweepError(f"grid file {path}: needs a [grid] table of dotted names = [values]")
    grid = toml.flat(grid)  # actor.learning_rate = [...] unquoted is a nested table in TOML
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(
                f"grid file {path}: [grid] {name!r} must be a non-empty list of values, "
                f"got {values!r}"
            )
        if len({json.dumps(v, default=str) for v in values}) != len(values):
            raise SweepError(f"grid file {path}: [grid] {name!r} repeats a value: {values}")
    return Sweep(data["algo"], data["approx"], tuning, toml.flat(fixed), grid)


def toml_overrides(path: str | Path) -> dict[str, object]:
    """A configuration TOML file (``mlac train --config``'s, e.g. ``best-last50.toml``) as
    dotted name -> value.

    Raises:
      ConfigError: For an unreadable or malformed file.
    """
    return toml.flat(toml.read(path))


def base_config(sweep: Sweep, episodes: int) -> ExperimentConfig:
    """The resolved configuration of the sweep's base: the preset, ``episodes`` and the
    fixed overrides."""
    return point_config(sweep, Point("base", {}), episodes)


def point_config(sweep: Sweep, point: Point, episodes: int) -> ExperimentConfig:
    """The resolved configuration of one point.

    Raises:
      ConfigError: For a field that does not exist, a value of the wrong type or out of
        range, naming the field.
    """

    overrides = toml.nested({"episodes": episodes, **sweep.fixed, **point.values})
    return configure(
        sweep.algo, sweep.approx, sweep.tuning, lambda config: cfg.from_dict(overrides, config)
    )


def points(sweep: Sweep, episodes: int) -> list[tuple[Point, ExperimentConfig]]:
    """Every point of the sweep with its resolved configuration, all checked before anything
    runs.

    Raises:
      SweepError: For a field that does not exist, a value of the wrong type or out of
        range (naming the field and the point), or a sensitivity parameter that is not a
        number.
    """
    try:
        base = base_config(sweep, episodes)
    except ConfigError as e:
        raise SweepError(f"[set]: {e}") from None
    if sweep.kind == "grid":
        names = list(sweep.grid)
        found = []
        for i, combination in enumerate(itertools.product(*sweep.grid.values())):
            point = Point(f"point-{i:03d}", dict(zip(names, combination, strict=True)))
            try:
                found.append((point, point_config(sweep, point, episodes)))
            except ConfigError as e:
                raise SweepError(f"[grid] at {point.label}: {e}") from None
        return found
    return _deviations(sweep, base, episodes)


def _deviations(
    sweep: Sweep, base: ExperimentConfig, episodes: int
) -> list[tuple[Point, ExperimentConfig]]:
    """The base point, then each parameter times each factor (integers rounded; a value that
    rounds to the base's, or that the field does not allow, is left out)."""
    found = [(Point("point-000", {}, None, 1.0), base)]
    skipped = []
    names = cfg.field_names(base)
    for parameter in dict.fromkeys(sweep.parameters):
        if parameter not in names:
            raise SweepError(
                f"unknown parameter {parameter!r} of {sweep.algo.upper()}-"
                f"{sweep.approx.upper()}; its numeric fields: {', '.join(numeric_fields(base))}"
            )
        value = cfg.get_field(base, parameter)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SweepError(f"parameter {parameter!r} is not a number (it is {value!r})")
        taken = {value}
        for factor in sweep.factors:
            new = round(value * factor) if isinstance(value, int) else value * factor
            if new in taken:
                skipped.append(f"{parameter} x{factor:g} (rounds to {new}, a value already run)")
                continue
            taken.add(new)
            point = Point(f"point-{len(found):03d}", {parameter: new}, parameter, factor)
            try:
                found.append((point, point_config(sweep, point, episodes)))
            except ConfigError as e:
                skipped.append(f"{parameter} x{factor:g} ({e})")
    if skipped:
        print(f"mlac: sensitivity leaves out {'; '.join(skipped)}", file=sys.stderr)
    return found


def numeric_fields(config: ExperimentConfig) -> list[str]:
    """The dotted names of a configuration's numeric (int or float) fields."""
    values = {n: cfg.get_field(config, n) for n in cfg.field_names(config)}
    return [n for n, v in values.items() if isinstance(v, int | float) and not isinstance(v, bool)]


def default_parameters(config: ExperimentConfig) -> tuple[str, ...]:
    """The parameters ``mlac sensitivity`` deviates by default: each role's learning rate
    where it learns by one, the fields its kind tunes (``ApproximatorConfig.TUNED``: an
    LLR's number of neighbours), and the critic's trace decay (Table I's tuned quantities)."""
    found = []
    for role in config.roles:
        approximator = getattr(config, role)
        if approximator.learning_rate > 0:
            found.append(f"{role}.learning_rate")
        found.extend(f"{role}.{name}" for name in approximator.TUNED)
    return (*found, "critic.lam")


def sensitivity(
    algo: str,
    approx: str,
    tuning: str,
    fixed: dict[str, object],
    episodes: int,
    parameters: Sequence[str] = (),
    factors: Sequence[float] = FACTORS,
) -> Sweep:
    """The one-at-a-time study (``mlac sensitivity``) around the configuration of a preset
    with ``fixed`` overrides: each of ``parameters`` (default: ``default_parameters`` of
    that configuration) times each of ``factors``, the others at their values."""
    around = Sweep(algo, approx, tuning, fixed)
    parameters = tuple(parameters) or default_parameters(base_config(around, episodes))
    return Sweep(algo, approx, tuning, fixed, {}, parameters, tuple(factors))


# ----------------------------------------------------------------------------- running


@dataclass
class SweepResult:
    """The outcome of ``run_sweep``.

    Attributes:
      sweep: The sweep.
      points: Its points with their configurations.
      returns: Point name -> (experiments, episodes) returns, for the points whose
        experiments are all on disk (a diverged experiment's row ends in NaN).
      errors: Point name -> seed -> why that experiment diverged.
      ran: Experiments this call ran (the others were on disk).
      wall_time: Seconds this call spent running them.
    """

    sweep: Sweep
    points: list[tuple[Point, ExperimentConfig]]
    returns: dict[str, np.ndarray]
    errors: dict[str, dict[int, str]]
    ran: int
    wall_time: float


MANIFEST = "sweep.json"
#: The files a sweep's reports write (``mlac.app.ranking``); ``--force`` removes them too.
REPORTS = ("ranking.*", "best-*.toml", "heatmap-*.png", "sensitivity.*")


def _read_manifest(out: Path) -> dict:
    try:
        data = json.loads((out / MANIFEST).read_text())
        if not isinstance(data.get("sweep"), dict):
            raise ValueError("no sweep in it")
        return data
    except (OSError, ValueError) as e:
        raise SweepError(f"{out / MANIFEST} is not a readable sweep manifest ({e})") from None


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    experiments: int = 30,
    episodes: int = 600,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: bool = True,
    stream=None,
) -> SweepResult:
    """Runs every (point, seed) of the sweep that is not on disk, then reads them all.

    Raises:
      SweepError: For bad points (before anything runs), or when ``out`` holds another
        sweep's results and ``force`` is not set.
      SchedulerUnreachable: When ``scheduler`` does not answer.
    """
    if experiments < 1 or episodes < 1:
        raise SweepError(f"experiments and episodes must be >= 1, got {experiments}, {episodes}")
    stream = stream or sys.stderr
    out = Path(out)
    found = points(sweep, episodes)
    # A scheduler is reached before anything on disk changes (--force discards results).
    connected = DaskExecutor(scheduler) if scheduler is not None else None
    try:
        _claim(out, sweep, episodes, found, force)
        jobs, paths = store.pending(out, dict(_named(found)), experiments, stream)
    except BaseException:
        if connected is not None:
            connected.close()
        raise

    def write(job: Job, output: JobOutput) -> None:
        write_result(paths[job.key], output.result)

    start = time.perf_counter()
    used = run_jobs(jobs, write, workers, scheduler, progress, stream, connected)
    wall = time.perf_counter() - start
    if jobs:
        store.record_run(out / MANIFEST, len(jobs), used, wall)
    returns, errors = collect(out, found, experiments)
    return SweepResult(sweep, found, returns, errors, len(jobs), wall)


def _claim(
    out: Path,
    sweep: Sweep,
    episodes: int,
    found: list[tuple[Point, ExperimentConfig]],
    force: bool,
) -> None:
    """Writes the manifest; refuses a folder of another sweep (or of another kind of run)
    unless ``force``, which discards that sweep's results."""
    manifest = out / MANIFEST
    identity = sweep.identity(episodes)
    earlier = {}
    if manifest.is_file():
        earlier = _read_manifest(out)
        if earlier.get("identity") != identity:
            if not force:
                raise SweepError(
                    f"{out} holds the results of another sweep ({earlier.get('kind')} of "
                    f"{earlier.get('sweep', {}).get('algo', '?')}-"
                    f"{earlier.get('sweep', {}).get('approx', '?')}, "
                    f"{earlier.get('episodes')} episodes); use another --out, or --force "
                    f"to discard them"
                )
            for folder in out.glob("point-*"):
                shutil.rmtree(folder)
            for report in REPORTS:
                for path in out.glob(report):
                    path.unlink()
            earlier = {}
    elif out.is_dir() and any(out.iterdir()) and not force:
        raise SweepError(
            f"{out} holds files that are not a sweep's ({next(out.iterdir()).name}, ...); "
            f"use another --out, or --force to write there anyway"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SweepError(f"cannot create the output folder {out}: {e.strerror}") from None
    data = {
        "kind": sweep.kind,
        "identity": identity,
        "sweep": sweep.to_json(),
        "episodes": episodes,
        "points": [
            {
                "name": p.name,
                "label": p.label,
                "values": p.values,
                "parameter": p.parameter,
                "factor": p.factor,
                "hash": config_hash(c),
            }
            for p, c in found
        ],
    }
    if "last_run" in earlier:
        data["last_run"] = earlier["last_run"]
    atomic_write_text(manifest, json.dumps(data, indent=1) + "\n")


def collect(
    out: Path, found: Sequence[tuple[Point, ExperimentConfig]], experiments: int
) -> tuple[dict[str, np.ndarray], dict[str, dict[int, str]]]:
    """(returns, errors) of the points whose experiments 0..experiments-1 are all on disk
    (``store.collect``)."""
    return store.collect(out, dict(_named(found)), experiments)


def _named(found: Sequence[tuple[Point, ExperimentConfig]]):
    return ((point.name, config) for point, config in found)


def load_sweep(out: str | Path) -> tuple[Sweep, int]:
    """The sweep a folder holds and its episodes (``sweep.json``).

    Raises:
      SweepError: When the folder holds no sweep.
    """
    out = Path(out)
    if not (out / MANIFEST).is_file():
        raise SweepError(f"{out} holds no sweep ({MANIFEST} is missing)")
    data = _read_manifest(out)
    try:
        s = data["sweep"]
        sweep = Sweep(
            s["algo"],
            s["approx"],
            s["tuning"],
            s["set"],
            s["grid"],
            tuple(s["parameters"]),
            tuple(float(f) for f in s["factors"]),
        )
        return sweep, int(data["episodes"])
    except (KeyError, TypeError, ValueError) as e:
        raise SweepError(f"{out / MANIFEST} is not a readable sweep manifest ({e})") from None


def read_sweep(out: str | Path) -> SweepResult:
    """A sweep folder's results as they are on disk, nothing run: the points whose
    experiments 0..n-1 are all there, n the most that every point has.

    Raises:
      SweepError: When the folder holds no sweep, or no finished experiment at every point.
    """
    out = Path(out)
    sweep, episodes = load_sweep(out)
    found = points(sweep, episodes)
    experiments = experiments_on_disk(out)
    if experiments == 0:
        raise SweepError(f"{out} holds no finished experiments at every point")
    returns, errors = collect(out, found, experiments)
    return SweepResult(sweep, found, returns, errors, 0, 0.0)


def experiments_on_disk(out: str | Path) -> int:
    """The number of experiments per point that every point of the folder has (the largest
    seed count 0..n-1 on disk at all points)."""
    counts = []
    for folder in Path(out).glob("point-*"):
        n = 0
        while (folder / f"seed-{n:02d}.npz").is_file():
            n += 1
        counts.append(n)
    return min(counts) if counts else 0
