"""The report's section on the paper's future work (Section VI): findings F1 and F2, when
the switching agents switched, the optimum gap, and Fig. 3."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mlac import config as cfg
from mlac.agents.switch.rule import switching_episode
from mlac.app import analysis
from mlac.app.paper.findings import (
    CORRECTION,
    Finding,
    Part,
    combine,
    f1_parts,
    f2_parts,
    tally_line,
)
from mlac.app.paper.study import (
    END_MARGIN,
    FUTURE_CONFIGURATIONS,
    FUTURE_FIGURES,
    SWITCH_FINAL_AIM,
    TUNED,
    label_of,
    parse,
)
from mlac.app.paper.text import verdict_table

#: The optimum gap's target and moonshot (issue 23): the best mean final greedy return of
#: any configuration within this share of J*.
GAP_TARGET, GAP_MOONSHOT = 8.0, 5.0


def switching_episodes(returns: np.ndarray, agent: Mapping) -> np.ndarray:
    """Per experiment, the episode its switching agent switched at (-1: never), replayed by
    the rule (``switching_episode``) on its learning returns (all but a greedy final)."""
    settings = cfg.from_dict({"algo": "switch", "agent": dict(agent)}).agent
    greedy = bool(agent.get("greedy_final_episode", True))
    rows = np.atleast_2d(returns)
    learning = rows[:, :-1] if greedy else rows
    episodes = []
    for row in learning:
        finite = np.isfinite(row)
        done = row if finite.all() else row[: np.argmax(~finite)]  # up to a divergence
        found = switching_episode(settings, done.tolist())
        # a diverged experiment: only a switch within its finished episodes counts
        episodes.append(found if finite.all() or found < done.size else -1)
    return np.array(episodes)


def _switching_lines(returns, manifest: Mapping) -> list[str]:
    configs = manifest.get("configs", {})
    lines = []
    for name in FUTURE_CONFIGURATIONS:
        if parse(name)[1] != "switch" or name not in configs:
            continue
        agent = configs[name]["config"]["agent"]
        episodes = switching_episodes(returns[name], agent)
        rule = (
            f"plateau: the slope of the last {agent['switch_horizon']} learning returns not "
            f"above 0 at level {agent['switch_alpha']:g}, at the latest at episode "
            f"{agent['switch_episode']}"
            if agent["switch_rule"] == "plateau"
            else f"a fixed episode, {agent['switch_episode']}"
        )
        switched = episodes[episodes >= 0]
        at = (
            f"median {np.median(switched):.0f}, range {switched.min()}-{switched.max()}"
            if switched.size
            else "none switched"
        )
        lines.append(
            f"- {label_of(name)} ({parse(name)[0]}; actor start: {agent['actor_start']}; "
            f"rule: {rule}): switched at episode {at} ({switched.size} of {episodes.size})."
        )
    return lines


def _optimum_gap_lines(table: Mapping[str, Mapping], optimum: float | None) -> list[str]:
    finals = {n: m["final_mean"] for n, m in table.items() if m.get("final_mean") is not None}
    finals = {n: e for n, e in finals.items() if np.isfinite(e.value)}
    if optimum is None or not finals:
        return []
    best = max(finals, key=lambda n: finals[n].value)
    e = finals[best]
    gap = analysis.gap_percent(e.value, optimum)
    target = optimum * (1 + GAP_TARGET / 100)
    moon = optimum * (1 + GAP_MOONSHOT / 100)
    verdict = (
        "the moonshot is reached"
        if e.value >= moon
        else ("the target is reached" if e.value >= target else "the target is not reached")
    )
    return [
        f"**The optimum gap.** The best mean final greedy return of any configuration of "
        f"this study is {label_of(best)}'s ({parse(best)[0]}): {e} over "
        f"{table[best]['finished']} experiments, {gap:.1f} % from J* = {optimum:.2f}; the "
        f"target is {GAP_TARGET:g} % (>= {target:.1f}), the moonshot {GAP_MOONSHOT:g} % "
        f"(>= {moon:.1f}): {verdict} (judged on the mean, its interval beside it)."
        + _tuned_note(best),
    ]


def _tuned_note(name: str) -> str:
    base, _, variant = name.partition("@")
    if variant != "tuned":
        return ""
    return (
        f"  It is a tuned configuration, searched on a few of these seeds: its confirmation "
        f"on 30 fresh seeds is in `runs/tuning/{TUNED[base][0]}/tuning.md`."
    )


def _parts_text(parts: list[Part]) -> str:
    return "; ".join(f"{p.label}: {p.estimate} ({p.verdict})" for p in parts)


def _tuned_lines(
    returns: Mapping[str, np.ndarray],
    greedy_final: bool | Mapping[str, bool],
    table: Mapping[str, Mapping],
) -> list[str]:
    """The configurations tuned by ``mlac tune`` (``TUNED``) beside their presets; F1 on the
    carried-over mix; F2's rule and the aim on switching to the tuned MLAC-LLR."""
    shown = [n for base in TUNED for n in (base, f"{base}@tuned") if n in table]
    if not shown:
        return []
    lines = [
        "**The tuned configurations** (`mlac tune`, `mlac.app.paper.TUNED`), each beside its "
        "preset: means over the experiments with 95 % intervals.  Each tuning searched on "
        "the first few of these 30 seeds (0-4, or 0-2: its `tuning.md` says), so its mean "
        "here leans its way; the figure to quote is its confirmation on 30 fresh seeds, in "
        "`runs/tuning/<folder>/tuning.md`.",
        "",
        "| configuration | tuning folder | first 50 | last 50 | final greedy |",
        "|---|---|---:|---:|---:|",
    ]
    for name in shown:
        m = table[name]
        base, _, variant = name.partition("@")
        folder = f"`{TUNED[base][0]}`" if variant else "(preset)"
        cells = [str(m[f"{w}_mean"]) if m.get(f"{w}_mean") is not None else "-"
                 for w in ("first50", "last50", "final")]  # fmt: skip
        lines.append(f"| {label_of(name)} ({parse(name)[0]}) | {folder} | {' | '.join(cells)} |")
    lines.append("")
    mix_parts = ("rbf+llr", "rbf", "llr")
    if all(f"{t}_mlac_{x}" in returns for t in ("quick", "best") for x in mix_parts):
        parts = f1_parts(dict(returns), greedy_final, tuned=False)
        lines += [
            f"F1 on the carried-over mix (each role its own Table I row; F1 judges the tuned "
            f"one): {combine(p.verdict for p in parts)} ({_parts_text(parts)}).",
            "",
        ]
    switch = "best_switch_llr@tuned"
    if switch in returns and "quick_rmac_llr" in returns and "best_mlac_llr" in returns:
        parts = f2_parts(dict(returns), greedy_final, switch)
        lines += [
            f"F2's rule on {label_of(switch)} (switching to the tuned MLAC-LLR, chosen after "
            f"F2 was judged): {combine(p.verdict for p in parts)} ({_parts_text(parts)}).",
            "",
        ]
        if "best_mlac_llr@tuned" in returns:
            end = f2_parts(dict(returns), greedy_final, switch, "best_mlac_llr@tuned")[1]
            lines += [
                f"Against the tuned MLAC-LLR it switches to (its own MLAC part): "
                f"{_parts_text([end])}.",
                "",
            ]
        final = table.get(switch, {}).get("final_mean")
        if final is not None:
            reached = "reached" if final.value >= SWITCH_FINAL_AIM else "not reached"
            lines += [
                f"Its mean final greedy return: {final}, against the aim >= "
                f"{SWITCH_FINAL_AIM:.0f}: {reached} (on the mean).",
                "",
            ]
    return lines


def future_markdown(
    future: list[Finding],
    corrected: list[Finding],
    family: int,
    returns: Mapping[str, np.ndarray],
    table: Mapping[str, Mapping],
    manifest: Mapping,
    sticks,
    greedy_final: bool | Mapping[str, bool] = True,
) -> list[str]:
    """The section: F1 and F2 part by part (each at 95 % on its own and under the report's
    one correction), the switching episodes, switching's final return against its aim, the
    tuned configurations beside their presets, the optimum gap and Fig. 3."""
    lines = [
        "## The paper's future work (Section VI)",
        "",
        "Two experiments the paper's conclusion leaves undone, run by the same protocol: the "
        "mixed approximators (the critic and the actor, or RMAC's reference model, of one "
        "kind and the process model of the other, each role with its own row of Table I: "
        "`rbf+llr` is the paper's suggestion, `llr+rbf` the control; the mixes also tuned, as "
        "Table I's configurations were, by `mlac tune` for a tuning's criterion, marked "
        "(tuned): `runs/tuning/pendulum-<algo>-<mix>-<tuning>/`; F1 judges the tuned mix), "
        "and RMAC→MLAC "
        "switching (`mlac.agents.switch`: quick RMAC-LLR's critic, reference and process "
        "models act first; MLAC's actor of the tuning acts from the switch on; the critic "
        "and the process model carry over).  F1 and F2 were stated before they were "
        "measured.",
        "",
        f"**{tally_line(future)}** (each part at 95 % on its own); **under the {CORRECTION} "
        f"correction over the report's {family} parts: {tally_line(corrected)}.**",
        "",
        *verdict_table(future, corrected),
        "",
        "F1's parts are differences of independent samples, as C1-C8's; F2's are paired by "
        "seed (the mean of the per-seed differences, BCa), because switching shares its "
        "parts' seeds and, until it switches, runs quick RMAC-LLR's episodes exactly.",
        "",
        "When the switching agents switched (replayed by their rule on each experiment's "
        "learning returns):",
        "",
        *_switching_lines(returns, manifest),
        "",
    ]
    end = future[-1].parts[-1]  # F2's last-50 part
    if end.estimate.has_interval:
        met = "met" if end.estimate.high > -END_MARGIN else "not met"
        lines += [
            f"Issue 23's weaker target for that part, the interval's high end above "
            f"-{END_MARGIN:.0f} (a shortfall of {END_MARGIN:.0f} or more not shown), is {met}: "
            f"{end.estimate}.",
            "",
        ]
    switch = table.get("best_switch_llr")
    if switch is not None and switch.get("final_mean") is not None:
        e = switch["final_mean"]
        reached = "reached" if e.value >= SWITCH_FINAL_AIM else "not reached"
        lines += [
            f"Switching's mean final greedy return (best tuning): {e}, against the aim "
            f">= {SWITCH_FINAL_AIM:.0f}: {reached} (on the mean).",
            "",
        ]
    lines += _tuned_lines(returns, greedy_final, table)
    lines += [*_optimum_gap_lines(table, sticks.optimum), ""]
    for fig, (title, names) in FUTURE_FIGURES.items():
        shown = ", ".join(f"{label_of(n)} ({parse(n)[0]})" for n in names)
        lines += [f"{fig}: {title}: {shown}.", "", f"![{fig}]({fig}.png)", ""]
    return lines
