"""The study against the authors' code: our runs of their example configurations next to the
numbers their code gave (``runs/libacrl``), and the schedules those runs ran under."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from mlac.app import analysis
from mlac.app.paper.study import ALGORITHMS

#: The schedule fields of a run's configuration that the authors'-code comparison needs to
#: match the library's defaults: field -> (algorithms it exists for, its value in a
#: configuration saved before it was an option).
SCHEDULE_FIELDS = {
    "greedy_learning": (ALGORITHMS, "models"),
    "exploration_steps": (("rmac",), "aligned"),
}
REFERENCE_EPISODES = (50, 200)  # the authors' per-episode numbers

_GREEDY_LEARNING = {
    "code": "what the authors' code learns (SAC: critic and actor; MLAC: all but the actor; "
    "RMAC: nothing)",
    "all": "everything, as in a learning episode",
    "models": "the critic and the process model, not the actor or the reference model",
    "none": "nothing",
}


def schedule_text(manifest: dict) -> list[str]:
    """The exploration schedule and the greedy episode's learning rule the study ran under."""
    configs = [c.get("config", {}) for c in manifest.get("configs", {}).values()]
    agents = [c.get("agent", {}) for c in configs]
    if not agents or not all("exploration" in a for a in agents):
        return []

    def one(values: set) -> str:
        return str(next(iter(values))) if len(values) == 1 else "(differs by configuration)"

    interval = one({a["exploration"]["interval"] for a in agents})
    sigma = one({a["exploration"]["sigma"] for a in agents})
    rmac = {schedule_value(c, "exploration_steps") for c in configs if c.get("algo") == "rmac"}
    rmac_text = {
        "code": "the authors' RMAC schedule, the step after each (1, 4, ... at interval 3), and "
        "u_0 only in the first episode",
        "aligned": "the same steps as SAC and MLAC",
    }.get(one(rmac), "differs by configuration")
    learning = {schedule_value(c, "greedy_learning") for c in configs}
    greedy = _GREEDY_LEARNING.get(one(learning), "differs by configuration")
    return [
        f"Schedule: a fresh exploration draw N(0, {sigma}²) every {interval} step(s) of a "
        f"learning episode, zero in between (SAC and MLAC: from step 0; RMAC: {rmac_text}); "
        f"in the greedy final episode learns {greedy}."
    ]


def _display(folder: Path) -> str:
    """A folder's name as the report prints it: relative to the working directory (the
    repository's root when run there), never a path outside it."""
    try:
        shown = Path(os.path.relpath(folder.resolve(), Path.cwd())).as_posix()
    except ValueError:  # another drive
        return folder.name
    return folder.name if shown.startswith("..") else shown


def reference_markdown(reference: dict[str, dict]) -> list[str]:
    """The report's section "Against the authors' code" (``load_reference_runs``'s rows)."""
    folder = next(iter(reference.values())).get("folder", "runs/libacrl")
    lines = [
        "## Against the authors' code",
        "",
        f"Our runs of the authors' example configurations (`{folder}/<name>/config.json`, "
        "run by `mlac train`) against the numbers their code gave for the same "
        f"configurations (`{folder}/reference.json`).  A row is comparable only where our "
        "run's schedule (what learns in the greedy final episode, RMAC's exploration steps) "
        "is the library's current default and the run has the episodes compared; else it "
        "is marked not comparable, with why.",
        "",
        "| configuration | our run: schedule | runs | final episode, ours [95 % CI] "
        "| authors' code | ep. 50 ours | ep. 50 authors | ep. 200 ours | ep. 200 authors |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in reference.items():
        authors = (r["paper_final"], r["paper_ep50"], r["paper_ep200"])
        if r.get("comparable") is None:
            ours = (str(r["final"]), f"{r['ep50']:.0f}", f"{r['ep200']:.0f}")
        else:
            ours = (f"not comparable ({r['comparable']})", "—", "—")
        lines.append(
            f"| {name} | {r.get('schedule', '')} | {r['runs']} | {ours[0]} | {authors[0]} | "
            f"{ours[1]} | {authors[1]} | {ours[2]} | {authors[2]} |"
        )
    return [*lines, ""]


def _library_default(algo: str, field: str, fallback: str = "code") -> str:
    try:
        from mlac import config as cfg

        return getattr(cfg.preset(algo, "llr").agent, field, fallback)
    except Exception:  # a preset that cannot be built: the documented default
        return fallback


def schedule_value(config: dict, field: str) -> str:
    """A schedule field of a saved configuration; absent, the rule it ran under before the
    field was an option (``SCHEDULE_FIELDS``)."""
    return config.get("agent", {}).get(field, SCHEDULE_FIELDS[field][1])


def _schedule(config: dict) -> tuple[str, str | None]:
    """A run's schedule as text, and why it is not comparable (None: it is)."""
    algo = config.get("algo", ALGORITHMS[0])
    agent = config.get("agent", {})
    text, why = [], []
    for field, (algos, _) in SCHEDULE_FIELDS.items():
        if algo not in algos:
            continue
        value = schedule_value(config, field)
        default = _library_default(algo, field)
        text.append(f'{field} "{value}"' + ("" if field in agent else " (saved before the option)"))
        if value != default:
            why.append(f'{field} "{value}", the library\'s default is "{default}"')
    exploration = agent.get("exploration", {})
    text.append(
        f"{config.get('episodes', '?')} episodes, exploration every "
        f"{exploration.get('interval', '?')} steps, "
        + ("greedy final episode" if agent.get("greedy_final_episode", True) else "no greedy final")
    )
    return ", ".join(text), ("; ".join(why) or None)


def load_reference_runs(folder: Path) -> dict[str, dict]:
    """Summaries of ``<folder>/<name>/returns.csv`` runs (our runs of the authors' example
    configurations, ``config.json`` beside) next to the numbers the authors' code gave for
    the same configurations (``<folder>/reference.json``).

    Each row holds "runs", "final" (``Estimate`` of the final episode over the finished
    runs), "ep50", "ep200", the authors' "paper_final", "paper_ep50", "paper_ep200",
    "schedule" (text), "comparable" (None, or why the run is not comparable: a schedule
    other than the library's defaults, or too few episodes) and "folder".
    """
    folder = Path(folder)
    paper = (
        json.loads((folder / "reference.json").read_text())
        if (folder / "reference.json").is_file()
        else {}
    )
    found = {}
    for name, numbers in paper.items():
        csv_path = folder / name / "returns.csv"
        if not csv_path.is_file():
            continue
        config_path = folder / name / "config.json"
        config = (
            json.loads(config_path.read_text()).get("config", {}) if config_path.is_file() else {}
        )
        with open(csv_path) as f:
            rows = list(csv.DictReader(f))
        seeds = sorted({int(r["seed"]) for r in rows})
        per_seed = [[float(x["return"]) for x in rows if int(x["seed"]) == s] for s in seeds]
        episodes = int(config.get("episodes", max(map(len, per_seed))))
        r = np.full((len(seeds), episodes), np.nan)
        for i, values in enumerate(per_seed):
            r[i, : min(len(values), episodes)] = values[:episodes]
        done = r[analysis.finished(r)]
        schedule, why = (
            _schedule(config) if config else ("unknown (no config.json)", "no config.json")
        )
        if episodes < max(REFERENCE_EPISODES):
            why = f"{episodes} episodes, fewer than the {max(REFERENCE_EPISODES)} compared"
        found[name] = {
            "runs": f"{done.shape[0]} of {len(seeds)}"
            if done.shape[0] < len(seeds)
            else len(seeds),
            "final": analysis.estimate(done[:, -1]) if episodes else None,
            "ep50": done[:, 49].mean() if episodes >= 50 and done.size else float("nan"),
            "ep200": done[:, 199].mean() if episodes >= 200 and done.size else float("nan"),
            "paper_final": numbers["final"],
            "paper_ep50": numbers["ep50"],
            "paper_ep200": numbers["ep200"],
            "schedule": schedule,
            "comparable": why,
            "folder": _display(folder),
        }
    return found
