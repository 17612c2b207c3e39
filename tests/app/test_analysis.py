"""The study's statistics, the findings' verdicts (``mlac.app.paper``) and the report, on
constructed data."""

import csv
import io
import json
import sys

import numpy as np
import pytest
from scipy import stats

from mlac import config as cfg
from mlac.app import analysis, paper
from mlac.app import stats as st
from mlac.app import yardsticks as ys
from mlac.app.analysis import Estimate
from mlac.app.paper import CONTRADICTED, HOLDS, MUCH, NOT_CONFIRMED
from mlac.app.report import load_reference_runs, metrics_table, write_report
from mlac.app.stats import bootstrap_ci, bootstrap_interval, iqm, mean_ci

# ------------------------------------------------------------------ statistics


def test_statistics_agree_with_scipy():
    rng = np.random.default_rng(3)
    x = rng.normal(-1000, 200, size=30)
    _, low, high = mean_ci(x[:, None])
    ref = stats.t.interval(0.95, 29, loc=x.mean(), scale=stats.sem(x))
    assert (low[0], high[0]) == pytest.approx(ref)
    assert iqm(x) == pytest.approx(stats.trim_mean(x, 0.25))
    assert iqm(np.arange(8.0)) == pytest.approx(np.mean([2, 3, 4, 5]))
    for method in ("BCa", "percentile"):
        lo, hi = bootstrap_ci(x, seed=0, method=method)
        ref = stats.bootstrap(
            (x,), np.mean, n_resamples=10_000, method=method, rng=np.random.default_rng(0)
        )
        assert (lo, hi) == pytest.approx(
            (ref.confidence_interval.low, ref.confidence_interval.high), rel=1e-12
        )
    e = analysis.estimate(x, "median")
    ref = stats.bootstrap((x,), np.median, n_resamples=10_000, rng=np.random.default_rng(0))
    assert e.value == np.median(x) and e.method == "BCa"
    assert (e.low, e.high) == pytest.approx(
        (ref.confidence_interval.low, ref.confidence_interval.high), rel=1e-12
    )


def test_the_interval_of_a_difference_is_scipys_two_sample_bootstrap():
    rng = np.random.default_rng(5)
    a, b = rng.normal(-900, 50, 30), rng.normal(-1100, 300, 25)
    d = analysis.difference(a, b)

    def statistic(x, y, axis=-1):
        return x.mean(axis=axis) - y.mean(axis=axis)

    ref = stats.bootstrap(
        (a, b),
        statistic,
        n_resamples=10_000,
        paired=False,
        vectorized=True,
        method="BCa",
        rng=np.random.default_rng(0),
    )
    assert d.value == pytest.approx(a.mean() - b.mean())
    assert (d.low, d.high) == pytest.approx(
        (ref.confidence_interval.low, ref.confidence_interval.high), rel=1e-12
    )
    assert d.method == analysis.METHOD == "BCa" and analysis.RESAMPLES == 10_000


def test_degenerate_samples_fall_back():
    value, ci = bootstrap_interval(np.full(5, -1000.0))
    assert value == -1000 and (ci.low, ci.high, ci.method) == (-1000, -1000, "no spread")
    value, ci = bootstrap_interval([-800.0])
    assert value == -800 and np.isnan(ci.low) and ci.method == "n < 2"
    value, ci = bootstrap_interval([np.nan, np.nan])
    assert np.isnan(value) and ci.method == "n < 2"
    d = analysis.difference(np.full(4, 10.0), np.full(6, 3.0))
    assert (d.value, d.low, d.high) == (7, 7, 7)
    # A median of mostly tied values: BCa undefined, the percentile interval instead.
    e = analysis.estimate(np.r_[np.ones(29), 2.0], "median")
    assert e.has_interval and e.method == "percentile"
    # No interval: no verdict.
    assert paper.verdict("better", analysis.difference([5.0], [1.0, 2.0])) == NOT_CONFIRMED


# ------------------------------------------------------------------ windows


def test_windows_with_and_without_a_greedy_final_episode():
    w = analysis.windows(600, greedy_final=True)
    assert (w.learning, w.first50, w.last50, w.first10, w.final) == (
        599,
        slice(0, 50),
        slice(549, 599),
        slice(0, 10),
        599,
    )
    assert w.describe("last50") == "learning episodes 550-599" and not w.short
    assert w.describe("final") == "episode 600"
    w = analysis.windows(600, greedy_final=False)
    assert (w.learning, w.last50, w.final) == (600, slice(550, 600), None)
    r = np.arange(2 * 600, dtype=float).reshape(2, 600)
    np.testing.assert_array_equal(analysis.window(r, "last50"), r[:, -51:-1].mean(axis=1))
    np.testing.assert_array_equal(analysis.window(r, "last50", False), r[:, -50:].mean(axis=1))
    np.testing.assert_array_equal(analysis.window(r, "final"), r[:, -1])
    assert np.isnan(analysis.window(r, "final", False)).all()


def test_short_studies_shrink_the_windows():
    w = analysis.windows(20)
    assert w.learning == 19 and w.short
    assert (w.first50, w.last50, w.first10) == (slice(0, 19), slice(0, 19), slice(0, 10))
    w = analysis.windows(80)
    assert (w.first50, w.last50) == (slice(0, 50), slice(29, 79))
    w = analysis.windows(1)
    r = np.array([[-3000.0], [-2000.0]])
    assert np.isnan(analysis.window(r, "first50")).all()
    np.testing.assert_array_equal(analysis.window(r, "final"), [-3000, -2000])
    m = analysis.metrics(r, reach=-1000.0)
    assert np.isnan(m["first50_mean"].value) and m["final_mean"].value == -2500
    assert m["episode_at_level"] is None


# ------------------------------------------------------------------ diverged experiments


def test_a_diverged_experiment_is_counted_and_left_out_of_the_means():
    rng = np.random.default_rng(0)
    r = rng.normal(-900, 10, (5, 60))
    r[3, :] -= 1000  # finished, but below the failure level in the last 50
    r[2, 30:] = np.nan  # diverged after 30 episodes
    m = analysis.metrics(r, failure=-1500.0)
    assert (m["experiments"], m["finished"], m["diverged"]) == (5, 4, 1)
    f = m["failures"]
    assert f.diverged == (2,) and f.below == (3,) and f.count == 2
    done = r[[0, 1, 3, 4]]
    assert m["first50_mean"].value == pytest.approx(done[:, :50].mean())
    assert m["last50_median"].value == pytest.approx(np.median(done[:, -51:-1].mean(axis=1)))
    assert m["final_iqm"].value == pytest.approx(iqm(done[:, -1]))
    assert np.isfinite(m["last50_mean"].low)
    assert analysis.first_episode_reaching(r, -1000.0) is None  # the mean: below (row 3)
    assert analysis.first_episode_reaching(np.delete(r, 3, axis=0), -1000.0) == 1
    assert analysis.failures(r, None).below == ()  # no level: only the diverged fail
    assert analysis.failures(r, -500.0).below == (0, 1, 3, 4)


def test_the_gap_to_the_optimum(monkeypatch):
    r = np.full((3, 10), -900.0)
    r[:, -1] = [-825.0, -800.0, -775.0]
    m = analysis.metrics(r, optimum=-750.0)
    assert m["final_gap_percent"].value == pytest.approx(50 / 750 * 100)
    assert m["final_gap_percent"].low <= m["final_gap_percent"].value
    assert analysis.metrics(r)["final_gap_percent"] is None
    assert ys.optimum_of(ys.Task("pendulum/swingup")) < -700
    assert ys.optimum_of(ys.Task("pendulum/swingup", {"time_limit": 6.0})) is None
    monkeypatch.setitem(sys.modules, "mlac.app.optimum", None)  # the module is missing
    assert ys.optimum_of(ys.Task("pendulum/swingup")) is None


# ------------------------------------------------------------------ verdicts

E = Estimate


@pytest.mark.parametrize(
    ("rule", "interval", "expected"),
    [
        ("better", (10, 50), HOLDS),
        ("better", (-50, -10), CONTRADICTED),
        ("better", (-10, 50), NOT_CONFIRMED),
        ("much better", (MUCH + 1, 900), HOLDS),
        ("much better", (50, MUCH - 1), CONTRADICTED),
        ("much better", (150, 300), NOT_CONFIRMED),
        ("not better", (-90, 0), HOLDS),
        ("not better", (1, 90), CONTRADICTED),
        ("not better", (-90, 10), NOT_CONFIRMED),
        ("slightly worse", (-MUCH + 1, -5), HOLDS),
        ("slightly worse", (-900, -MUCH - 1), CONTRADICTED),
        ("slightly worse", (5, 40), CONTRADICTED),
        ("slightly worse", (-300, -100), NOT_CONFIRMED),
        ("slightly worse", (-100, 30), NOT_CONFIRMED),
        ("not much better", (50, MUCH - 1), HOLDS),
        ("not much better", (MUCH + 1, 900), CONTRADICTED),
        ("not much better", (150, 300), NOT_CONFIRMED),
    ],
)
def test_each_rule_gives_each_verdict(rule, interval, expected):
    low, high = interval
    assert paper.verdict(rule, E((low + high) / 2, low, high)) == expected


@pytest.mark.parametrize(
    ("shift", "noise", "rule", "expected"),
    [
        (300, 20, "better", HOLDS),
        (-300, 20, "better", CONTRADICTED),
        (5, 200, "better", NOT_CONFIRMED),
        (600, 20, "much better", HOLDS),
        (100, 20, "much better", CONTRADICTED),
        (-100, 20, "not better", HOLDS),
        (100, 20, "not better", CONTRADICTED),
        (-100, 20, "slightly worse", HOLDS),
        (-500, 20, "slightly worse", CONTRADICTED),
        (-200, 100, "slightly worse", NOT_CONFIRMED),
        (600, 20, "not much better", CONTRADICTED),
    ],
)
def test_verdicts_come_from_the_interval_of_measured_data(shift, noise, rule, expected):
    rng = np.random.default_rng(1)
    b = rng.normal(-1500, noise, 30)
    a = rng.normal(-1500 + shift, noise, 30)
    d = analysis.difference(a, b)
    assert paper.verdict(rule, d) == expected, d


def test_a_point_estimate_alone_decides_nothing():
    # A mean difference of 250 (> MUCH) whose interval reaches below MUCH: not confirmed.
    d = E(250, 150, 350)
    assert paper.verdict("much better", d) == NOT_CONFIRMED
    parts = [HOLDS, NOT_CONFIRMED, HOLDS]
    assert paper.combine(parts) == NOT_CONFIRMED
    assert paper.combine([*parts, CONTRADICTED]) == CONTRADICTED
    assert paper.combine([HOLDS, HOLDS]) == HOLDS


# ------------------------------------------------------------------ findings C1-C8


def synthetic(first, last, n=30, episodes=600, noise=20.0, seed=0):
    """Returns whose first 50 and last 50 learning episodes average ``first`` and ``last``."""
    rng = np.random.default_rng(seed)
    curve = np.linspace(first, last, episodes)
    curve[:50], curve[-51:] = first, last
    return curve + rng.normal(0, noise, (n, episodes))


def paper_like():
    """A study in which every finding of the paper holds."""
    q = {  # (first 50, last 50) per configuration, quick tuning
        "sac_rbf": (-3500, -1300),
        "sac_llr": (-2500, -900),
        "mlac_rbf": (-3550, -1250),
        "mlac_llr": (-1900, -870),
        "rmac_rbf": (-3520, -1280),
        "rmac_llr": (-1800, -1000),
    }
    b = {
        "sac_rbf": (-4000, -1100),
        "sac_llr": (-2600, -880),
        "mlac_rbf": (-4100, -1150),
        "mlac_llr": (-2000, -860),
        "rmac_rbf": (-4100, -1160),
        "rmac_llr": (-1750, -1300),  # quick: -1680 with its steep start
    }
    out = {}
    for i, (k, v) in enumerate(q.items()):
        out[f"quick_{k}"] = synthetic(*v, seed=i)
    for i, (k, v) in enumerate(b.items()):
        out[f"best_{k}"] = synthetic(*v, seed=10 + i)
    # RMAC-LLR's steepest start: its first 10 episodes are the best.
    out["quick_rmac_llr"][:, :10] += 600
    return out


def test_every_finding_holds_on_a_paper_like_study():
    findings = paper.check_findings(paper_like())
    assert [f.key for f in findings] == [f"C{i}" for i in range(1, 9)]
    assert all(f.verdict == HOLDS for f in findings), [
        (f.key, f.evidence) for f in findings if not f.holds
    ]
    assert all(p.verdict == HOLDS for f in findings for p in f.parts)
    assert paper.tally_line(findings) == ("8 of 8 findings hold, 0 contradicted, 0 not confirmed")
    c8 = findings[-1]
    assert [p.rule for p in c8.parts] == ["much better"] * 3 + ["not much better"] * 3


def test_c8s_second_reading_compares_llr_with_rbf_within_the_best_tuning():
    returns = paper_like()
    second = paper.c8_second_reading(returns)
    assert second.verdict == HOLDS and len(second.parts) == 3
    returns["best_sac_rbf"][:, :50] += 3000  # best-tuned SAC-RBF now starts far better
    assert paper.c8_second_reading(returns).parts[0].verdict == CONTRADICTED
    # one family under Holm: the 26 parts of C1-C8 and the 3 of the second reading
    corrected = paper.holm([*paper.check_findings(paper_like()), second])
    assert sum(len(f.parts) for f in corrected) == 29


def test_a_p_value_is_the_smallest_alpha_whose_interval_supports_the_claim():
    from mlac.app.stats import P_FLOOR, p_value

    assert p_value(lambda alpha: alpha >= 0.0123) == pytest.approx(0.0123, rel=5e-3)
    assert p_value(lambda alpha: False) == 1.0 and p_value(lambda alpha: True) == P_FLOOR
    # a part's verdict: held by the (1 - p) interval, not by a slightly wider one
    rng = np.random.default_rng(4)
    a, b = rng.normal(75.0, 100.0, 30), rng.normal(0.0, 100.0, 30)
    e = analysis.difference(a, b)
    part = paper.Part("A - B", "better", e, paper.verdict("better", e), a, b)
    assert part.verdict == HOLDS
    p = part.verdict_p_value()
    assert P_FLOOR < p < 0.05

    def judged(level):
        value, ci = st.bootstrap_difference(a, b, st.mean, level)
        return paper.verdict("better", Estimate(value, ci.low, ci.high))

    assert judged(1 - p * 1.01) == HOLDS and judged(1 - p * 0.99) == NOT_CONFIRMED


def test_holm_keeps_the_smallest_p_values_while_they_pass_their_thresholds(monkeypatch):
    """m = 4 parts, p = 0.001, 0.02, 0.03 and a part not confirmed: the thresholds are
    0.05 / 4, / 3, / 2, / 1; 0.001 passes, 0.02 > 0.0167 stops the procedure."""
    p_of = {"a": 0.001, "b": 0.02, "c": 0.03, "d": 1.0}
    monkeypatch.setattr(paper.Part, "verdict_p_value", lambda self: p_of[self.label])
    e = Estimate(1.0, 0.5, 1.5)

    def part(label, verdict):
        return paper.Part(label, "better", e, verdict)

    findings = [
        paper.Finding("C1", "one", HOLDS, (part("a", HOLDS), part("b", HOLDS))),
        paper.Finding("C2", "two", CONTRADICTED, (part("c", CONTRADICTED),)),
        paper.Finding("C3", "three", NOT_CONFIRMED, (part("d", NOT_CONFIRMED),)),
    ]
    corrected = paper.holm(findings)
    assert [[q.verdict for q in f.parts] for f in corrected] == [
        [HOLDS, NOT_CONFIRMED], [NOT_CONFIRMED], [NOT_CONFIRMED]
    ]  # fmt: skip
    assert [f.verdict for f in corrected] == [NOT_CONFIRMED] * 3
    assert [q.p_value for f in corrected for q in f.parts] == [0.001, 0.02, 0.03, 1.0]
    p_of["b"] = 0.0125  # now within 0.05 / 3: b passes, and c (0.03 > 0.025) stops it
    assert [f.verdict for f in paper.holm(findings)] == [HOLDS, NOT_CONFIRMED, NOT_CONFIRMED]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("change", "broken"),
    [
        (("quick_sac_rbf", 0, 2000), "C1"),  # SAC-RBF's start better than SAC-LLR's
        (("quick_mlac_llr", 0, -700), "C2"),  # MLAC-LLR's start worse than SAC-LLR's
        (("quick_mlac_rbf", 0, 1500), "C3"),  # MLAC-RBF's start better than SAC-RBF's
        (("quick_sac_rbf", 1, 390), "C4"),  # SAC-LLR only slightly better at the end
        (("quick_rmac_llr", 1, 200), "C5"),  # RMAC-LLR reaches the best final return
        (("best_rmac_llr", 1, 500), "C6"),  # RMAC-LLR better than RMAC-RBF
        (("best_mlac_rbf", 1, -400), "C7"),  # MLAC-RBF much worse than SAC-RBF
        (("best_sac_rbf", 0, 600), "C8"),  # best-tuned SAC-RBF starts as quickly
        (("best_mlac_llr", 0, -600), "C8"),  # best-tuned MLAC-LLR starts much slower
    ],
)
def test_each_finding_can_be_contradicted(change, broken):
    data = paper_like()
    name, which, shift = change
    block = slice(0, 50) if which == 0 else slice(-51, -1)
    data[name][:, block] += shift
    findings = {f.key: f for f in paper.check_findings(data)}
    assert findings[broken].verdict == CONTRADICTED, findings[broken].evidence
    assert sum(f.verdict == CONTRADICTED for f in findings.values()) == 1


def test_c8_llr_half_measures_the_degradation():
    data = paper_like()
    data["best_sac_llr"][:, :50] -= 180  # quick - best: 100 + 180, clearly above MUCH
    c8 = paper.check_findings(data)[-1]
    sac_llr = next(p for p in c8.parts if p.label.startswith("SAC-LLR"))
    assert sac_llr.estimate.value == pytest.approx(280, abs=5)
    assert sac_llr.verdict == CONTRADICTED and c8.verdict == CONTRADICTED
    data["best_sac_llr"][:, :50] += 180
    data["best_sac_llr"][:20, :50] -= 150  # quick - best: about 200, spread out
    c8 = paper.check_findings(data)[-1]
    sac_llr = next(p for p in c8.parts if p.label.startswith("SAC-LLR"))
    assert sac_llr.estimate.low < MUCH < sac_llr.estimate.high
    assert sac_llr.verdict == NOT_CONFIRMED and c8.verdict == NOT_CONFIRMED


def test_findings_are_measured_over_the_finished_experiments():
    data = paper_like()
    data["quick_sac_llr"][5, 40:] = np.nan  # diverged: left out
    data["quick_sac_llr"][6, 300:] = np.nan
    findings = paper.check_findings(data)
    assert all(f.verdict == HOLDS for f in findings)
    c2 = findings[1].parts[0]
    a = analysis.window(data["quick_mlac_llr"], "first50")
    b = analysis.window(np.delete(data["quick_sac_llr"], [5, 6], axis=0), "first50")
    assert c2.estimate.value == pytest.approx(a.mean() - b.mean())


# ------------------------------------------------------------------ the report


def small_study(experiments=3, episodes=20):
    rng = np.random.default_rng(0)
    names = [f"quick_{a}_{x}" for a in ("sac", "mlac", "rmac") for x in ("rbf", "llr")]
    returns = {n: rng.normal(-3000, 300, (experiments, episodes)) for n in names}
    returns["quick_sac_rbf"][1, 7:] = np.nan  # seed 1 diverged after 7 episodes
    return returns


@pytest.mark.slow
def test_the_report_of_a_small_study_says_what_it_holds(tmp_path, monkeypatch):
    monkeypatch.setattr(ys, "optimum_of", lambda task: -750.0)
    (tmp_path / "fig2a.png").write_bytes(b"stale: a tuning that was not run")
    (tmp_path / "fig2b.png").write_bytes(b"stale")
    manifest = {
        "configs": {
            n: {"config": {"episodes": 20, "agent": {"greedy_final_episode": True}}}
            for n in small_study()
        },
        "last_run": {"experiments": 18, "workers": 1, "wall_time_s": 12.0},
    }
    (tmp_path / "study.json").write_text(json.dumps(manifest))
    errors = {"quick_sac_rbf": {1: "simulation diverged at episode 8"}}
    report = write_report(tmp_path, small_study(), errors=errors).read_text()
    assert "6 configurations (quick tuning of Table I) × 3 experiments × 20 episodes" in report
    assert "**Warning: only 19 learning episodes" in report
    assert "**Warning: 3 experiments per configuration, fewer than 5" in report
    assert "first 50 = learning episodes 1-19" in report and "episode 20" in report
    assert "BCa" in report and "10,000 resamples" in report and "MUCH = 200" in report
    assert "-4934.8" in report and "J* = -750.0" in report
    random = ys.measure(ys.Task(), range(3)).random_mean  # the task's, on the study's seeds
    assert f"random actions (uniform in the action box at every step) score {random:.1f}" in report
    assert "below -1500" in report and "swung up: -1000" in report
    assert "seed 1 (simulation diverged at episode 8)" in report
    assert "| quick_sac_rbf | 2 of 3 |" in report
    assert "need both tunings" in report and "quick_sac_rbf" in report
    assert not (tmp_path / "fig2a.png").exists() and not (tmp_path / "fig2b.png").exists()
    assert (tmp_path / "fig1a.png").is_file() and (tmp_path / "fig1b.png").is_file()
    assert "fig2a" not in report and "![fig1a](fig1a.png)" in report
    assert "../" not in report and "shared" not in report
    assert "Notes (written by hand" not in report
    (tmp_path / "NOTES.md").write_text("## Why seed 1 diverged\n\nIts critic blew up.\n")
    report = write_report(tmp_path, small_study(), errors=errors).read_text()
    assert "## Notes (written by hand in `NOTES.md`, not generated)" in report
    assert "Its critic blew up." in report


def test_metrics_csv_has_the_median_failure_and_gap_columns():
    returns = small_study()
    sticks = ys.measure(ys.Task(), range(3))  # the pendulum swing-up's
    text, table = metrics_table(
        returns, {"quick_sac_rbf": {1: "simulation diverged"}}, True, sticks
    )
    rows = {r["configuration"]: r for r in csv.DictReader(io.StringIO(text))}
    for column in (
        "finished",
        "diverged",
        "failures",
        "first50_median",
        "last50_median_ci_low",
        "final_iqm_ci_high",
        "final_gap_percent",
        "episode_at_-1000",
        "below_-1500",
        "below_-1500_seeds",
        "diverged_seeds",
    ):
        assert column in rows["quick_sac_rbf"], column
    row = rows["quick_sac_rbf"]
    assert (row["experiments"], row["finished"], row["diverged"]) == ("3", "2", "1")
    assert int(row["failures"]) == 1 + len(table["quick_sac_rbf"]["failures"].below)
    assert row["diverged_seeds"] == "1: simulation diverged"
    assert (row["first50_episodes"], row["last50_episodes"], row["final_episode"]) == (
        "1-19",
        "1-19",
        "20",
    )
    assert float(row["final_gap_percent"]) > 0


@pytest.mark.slow
def test_a_reference_run_of_another_schedule_is_not_comparable(tmp_path):
    (tmp_path / "reference.json").write_text(
        json.dumps(
            {
                name: {"final": "-840 [-861, -821] (10 runs)", "ep50": -1112, "ep200": -908}
                for name in ("old", "new", "short")
            }
        )
    )
    rng = np.random.default_rng(0)
    for name, agent, episodes in (
        ("old", {"greedy_final_episode": True}, 600),
        ("new", {"greedy_final_episode": True, "greedy_learning": "code"}, 600),
        ("short", {"greedy_final_episode": True, "greedy_learning": "code"}, 100),
    ):
        (tmp_path / name).mkdir()
        (tmp_path / name / "config.json").write_text(
            json.dumps({"config": {"algo": "sac", "episodes": episodes, "agent": agent}})
        )
        lines = ["seed,episode,return"] + [
            f"{s},{e},{v}" for s in range(3) for e, v in enumerate(rng.normal(-1000, 50, episodes))
        ]
        (tmp_path / name / "returns.csv").write_text("\n".join(lines) + "\n")
    found = load_reference_runs(tmp_path)
    assert "greedy_learning" in found["old"]["comparable"]
    assert found["new"]["comparable"] is None and found["new"]["runs"] == 3
    assert "100 episodes" in found["short"]["comparable"]
    out = tmp_path / "study"
    report = write_report(out, small_study(), reference=found).read_text()
    assert "reference.json" in report and "not comparable (greedy_learning" in report


@pytest.mark.slow
def test_the_future_work_has_its_findings_switching_episodes_gap_and_figure(tmp_path, monkeypatch):
    """The report of a study with the future work (synthetic returns): F1 and F2 in one
    family with C1-C8, the switching episodes replayed from the returns, the optimum gap,
    Fig. 3 -- and the paper's figures without the future work's curves' names."""
    monkeypatch.setattr(ys, "optimum_of", lambda task: -750.0)
    rng = np.random.default_rng(1)
    names = [*paper.CONFIGURATIONS, *paper.FUTURE_CONFIGURATIONS]
    returns = {n: rng.normal(-1500, 200, (6, 60)) for n in names}
    returns["best_switch_llr"][:, 20:] += 600  # a jump: the plateau rule switches before it
    returns["best_switch_llr"][:, :20] = -2000 + rng.normal(0, 1, (6, 20))
    agent = dict(cfg.to_dict(cfg.preset("switch", "llr", "best"))["agent"])
    agent.update(switch_horizon=10, switch_episode=40)
    manifest = {
        "configs": {
            n: {"config": {"episodes": 60, "agent": agent if "switch" in n else {}}} for n in names
        }
    }
    (tmp_path / "study.json").write_text(json.dumps(manifest))
    report = write_report(tmp_path, returns).read_text()
    assert "## The paper's future work (Section VI)" in report
    assert "| F1 |" in report and "| F2 |" in report and "paired" in report
    parts = sum(len(f.parts) for f in paper.check_findings(returns)) + 3 + 4 + 2
    assert f"correction over all {parts} parts of the report" in report
    assert f"over the table's own {parts - 6} parts (the study without the future work)" in report
    assert "Issue 23's weaker target for that part" in report
    assert "switched at episode median 10, range 10-10 (6 of 6)" in report
    assert "**The optimum gap.**" in report and "J* = -750.00" in report
    assert (tmp_path / "fig3a.png").is_file() and (tmp_path / "fig3b.png").is_file()
    assert "![fig3b](fig3b.png)" in report
    # F1 judges the tuned mix; the carried-over one and the tuned switch are reported beside
    assert "| quick, first 50: MLAC-RBF+LLR (tuned) - MLAC-RBF | better |" in report
    assert "F1 on the carried-over mix (each role its own Table I row" in report
    assert "**The tuned configurations**" in report
    assert "| MLAC-RBF+LLR (tuned) (best) | `pendulum-mlac-rbf+llr-best` |" in report
    assert "F2's rule on RMAC→MLAC-LLR (tuned) (switching to the tuned MLAC-LLR" in report
    assert "Against the tuned MLAC-LLR it switches to (its own MLAC part): " in report
    del returns["best_switch_llr@zero"]  # the future work incomplete: no section, no Fig. 3
    report = write_report(tmp_path, returns).read_text()
    assert "future work (Section VI)" not in report and not (tmp_path / "fig3b.png").exists()


def test_a_paired_difference_is_the_mean_of_per_seed_differences_where_both_finished():
    a = np.array([1.0, 2.0, np.nan, 4.0, 10.0])
    b = np.array([0.5, 1.0, 3.0, np.nan, 9.0])
    d = analysis.paired_difference(a, b)
    assert d.value == pytest.approx(np.mean([0.5, 1.0, 1.0]))
    shift = analysis.paired_difference(b + 3.0 + 1e-3 * np.arange(5), b)  # a constant-ish gap
    assert shift.low > 2.99 and shift.high < 3.01  # pairing removes the seeds' spread
    with pytest.raises(ValueError, match="one value per seed"):
        analysis.paired_difference(a, b[:3])
