"""A task's yardsticks (``mlac.app.yardsticks``): the swing-up keeps the paper's levels, a
suite task gets its own, measured on the run's seeds and cached; a sweep counts failures and
``train`` draws its curve by them; the paper's study is its own object (``mlac.app.paper``)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from mlac import config as cfg
from mlac import registry
from mlac.app import curve, paper, ranking, reproduce
from mlac.app import sweep as sw
from mlac.app import yardsticks as ys
from mlac.app.tasks import configure

BALANCE = "dm_control:cartpole/balance"


def test_the_swing_up_keeps_the_papers_levels_and_units():
    sticks = ys.measure(ys.Task(paper.ENV), range(3))
    assert sticks.failure == paper.FAIL_LEVEL == -1500.0  # exactly: the study is unchanged
    assert sticks.success == paper.SWUNG_UP == -1000.0
    assert sticks.rule == "the level the task states"
    np.testing.assert_allclose(sticks.nothing, 100 * -5 * math.pi**2, rtol=1e-9)
    assert sticks.nothing_mean < sticks.random_mean < sticks.optimum  # random swings a little
    assert sticks.optimum == sticks.best and sticks.optimum < -700
    assert ys.episode_seconds(ys.Task(paper.ENV)) / 60 == pytest.approx(paper.EPISODE_MINUTES)
    # the stated level holds for the task as its domain defines it, not for a longer episode
    longer = ys.measure(ys.Task(paper.ENV, {"time_limit": 6.0}), range(2))
    assert longer.optimum is None and longer.success is None
    assert longer.failure == max(longer.nothing_mean, longer.random_mean)
    assert "no best known return" in longer.rule


@pytest.mark.parametrize(
    ("nothing", "random", "best", "stated", "level"),
    [
        (-4934.8, -4500.0, -748.0, -1500.0, -1500.0),  # stated by the task
        (756.0, 300.0, 1000.0, None, 878.0),  # halfway from learning nothing to the best
        (0.0, 30.0, 1000.0, None, 515.0),  # random actions are the better baseline
        (-3500.0, -3700.0, None, None, -3500.0),  # no best known: learning nothing
        (900.0, 100.0, 850.0, None, 900.0),  # a "best" below the baseline is no best
    ],
)
def test_the_failure_rule(nothing, random, best, stated, level):
    assert ys.failure_level(nothing, random, best, stated)[0] == pytest.approx(level)


@pytest.mark.slow
def test_a_suite_tasks_yardsticks_are_its_own_and_cached(monkeypatch):
    task = ys.Task(BALANCE, action_repeat=3)
    sticks = ys.measure(task, [0, 1])
    assert 650 < sticks.nothing_mean < 850 and sticks.random_mean < sticks.nothing_mean
    assert sticks.best == 1000.0 and sticks.optimum is None and sticks.success is None
    assert sticks.failure == pytest.approx((sticks.nothing_mean + 1000.0) / 2)
    assert "halfway" in sticks.rule
    # on disk, keyed by the task: a fresh process (memory cleared) measures nothing again
    stored = json.loads((ys.cache_dir() / f"{task.key()}.json").read_text())
    assert stored["zero"]["0"] == sticks.nothing[0] and set(stored["random"]) == {"0", "1"}
    ys.clear_memory()

    def measured(*args, **kwargs):
        raise AssertionError("measured again instead of read from the cache")

    monkeypatch.setattr("mlac.app.baselines.baseline_returns", measured)
    again = ys.measure(task, [1, 0])
    np.testing.assert_array_equal(again.nothing, sticks.nothing[::-1])
    assert ys.Task(BALANCE, {"time_limit": 2.0}, action_repeat=3).key() != task.key()
    assert ys.Task(BALANCE, action_repeat=2).key() != task.key()


def test_the_cache_folder_is_overridable(monkeypatch, tmp_path):
    monkeypatch.setenv(ys.CACHE_ENV, str(tmp_path))
    assert ys.cache_dir() == tmp_path / "yardsticks"
    monkeypatch.delenv(ys.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert ys.cache_dir() == tmp_path / "xdg" / "mlac" / "yardsticks"


def _balance(episodes: int, **fields) -> cfg.ExperimentConfig:
    def apply(config):
        return cfg.from_dict({"env": BALANCE, "episodes": episodes, **fields}, config)

    return configure("sac", "llr", "quick", apply)


@pytest.mark.slow
def test_a_sweep_on_a_suite_task_counts_failures_by_its_yardsticks(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(
        'algo = "sac"\napprox = "llr"\n[set]\nenv = "dm_control:cartpole/balance"\n'
        '"ranges.warmup_episodes" = 1\n[grid]\n"critic.learning_rate" = [0.3]\n'
    )
    out = tmp_path / "out"
    result = sw.run_sweep(sw.load_grid(grid), out, 2, 3, workers=1, progress=False)
    (scores,) = ranking.scores(result)
    sticks = scores.yardsticks
    assert sticks.task.env == BALANCE and sticks.seeds == (0, 1)
    assert sticks.failure == pytest.approx(ys.measure(result.points[0][1], [0, 1]).failure)
    assert 800 < sticks.failure < 950  # not the pendulum's -1500
    last = scores.samples["last50"]
    assert scores.failures.below == tuple(int(i) for i in np.flatnonzero(last < sticks.failure))
    assert scores.failures.count == 2  # 3 episodes do not balance the pole
    text = ranking.write_ranking(result, out).read_text()
    assert f"last-50 mean below {sticks.failure:.0f} (the task's failure level: halfway" in text
    assert "-1500" not in text
    assert "fewer than 5: the intervals below mean little" in text
    assert "**Warning: only 2 learning episodes" in text  # 3 episodes, the last one greedy
    assert "| 2/2 |" in text  # the failures column


@pytest.mark.slow
def test_train_on_a_suite_task_draws_its_own_yardsticks(tmp_path, monkeypatch):
    from mlac.app.train import train

    drawn = {}
    real = curve.learning_curve

    def recorded(curves, path, **kwargs):
        drawn.update(kwargs)
        return real(curves, path, **kwargs)

    monkeypatch.setattr(curve, "learning_curve", recorded)
    config = _balance(2, ranges={"warmup_episodes": 1})
    train(config, [0, 1], tmp_path, workers=1, progress=False)
    assert (tmp_path / "curve.png").is_file()
    lines = drawn["yardsticks"]
    # the same through the command line: mlac train --env dm_control:cartpole/balance
    from mlac.app.cli import main

    argv = ["train", "--algo", "sac", "--approx", "llr", "--env", BALANCE, "--episodes", "2"]
    argv += ["--seeds", "2", "--workers", "1", "--set", "ranges.warmup_episodes=1"]
    drawn.clear()
    assert main([*argv, "--out", str(tmp_path / "cli"), "--quiet"]) == 0
    assert drawn["yardsticks"] == lines
    nothing = ys.baseline(config, "zero", [0, 1]).mean()
    random = ys.baseline(config, "random", [0, 1]).mean()
    assert lines == {
        f"doing nothing ({nothing:.1f})": (nothing, ys.STYLES["nothing"]),
        f"random actions ({random:.1f})": (random, ys.STYLES["random"]),
    }
    assert 650 < nothing < 850 and all(v > 0 for v, _ in lines.values())  # not -4934.8
    assert drawn["x_scale"] == 1.0 and drawn["x_label"] == "episode"
    # the paper's unit: minutes of simulated time, an episode's length times the step
    assert curve.x_axis(config, "minutes") == (pytest.approx(10.0 / 60), "simulated time (minutes)")
    curve.write_curve(tmp_path / "minutes.png", config, {0: np.zeros(2)}, "minutes")
    assert drawn["x_scale"] == pytest.approx(10.0 / 60)
    with pytest.raises(ValueError, match="allowed: episode, minutes"):
        curve.x_axis(config, "hours")


def test_every_yardstick_has_a_line_style_of_its_own():
    from mlac.app import plots

    styles = [ys.STYLES[k] for k in ("nothing", "random", "optimum")]
    assert len({(s["color"], str(s["ls"])) for s in styles}) == 3
    given = [plots._yardstick(i, float(i))[1] for i in range(3)]  # values without a style
    assert len({str(s["ls"]) for s in given}) == 3


def test_the_paper_study_is_its_own_object():
    with registry.restored():
        _the_paper_study_is_its_own_object()
    assert registry.algorithm_names() == ("sac", "mlac", "rmac", "switch")  # restored
    assert registry.algorithm("sac").colour == "tab:blue"


def _the_paper_study_is_its_own_object():
    # a newly registered algorithm does not silently enter the paper's study
    toy = dataclasses.replace(registry.algorithm("sac"), name="toy", label="TOY")
    registry.register_algorithm(toy)
    assert "toy" in registry.algorithm_names()
    names = reproduce.study_configs(["quick", "best"], 5)
    assert list(names) == list(paper.CONFIGURATIONS) == paper.names()
    assert len(paper.CONFIGURATIONS) == 12
    # the figures' styles come from the registry
    from mlac.app import report

    recoloured = dataclasses.replace(registry.algorithm("sac"), colour="tab:olive")
    registry.register_algorithm(recoloured)
    assert report.style("sac", "rbf") == {"color": "tab:olive", "ls": "--"}
    assert paper.label_of("best_rmac_llr") == "RMAC-LLR"


@pytest.mark.parametrize("curves", [1, 2])
def test_the_legends_band_swatch_has_the_bands_colour(tmp_path, monkeypatch, curves):
    """One curve: the "95 % band" swatch is its band's colour (it was grey beside a blue
    band); several: one grey swatch that says the bands take their curves' colours."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.colors import to_rgba
    from matplotlib.figure import Figure

    from mlac.app import plots

    figures, save = [], Figure.savefig

    def saved(self, *args, **kwargs):
        figures.append(self)
        return save(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", saved)
    rng = np.random.default_rng(0)
    data = {f"curve {i}": rng.normal(size=(5, 20)) for i in range(curves)}
    plots.learning_curve(data, tmp_path / "c.png", title="t")
    legend = figures[0].axes[0].get_legend()
    texts = [t.get_text() for t in legend.get_texts()]
    entries = dict(zip(texts, legend.legend_handles, strict=True))
    lines = {line.get_label(): line.get_color() for line in figures[0].axes[0].get_lines()}
    if curves == 1:
        swatch = entries["95 % band"].get_facecolor()
        assert to_rgba(swatch)[:3] == to_rgba(lines["curve 0 (n=5)"])[:3]
    else:
        swatch = entries["95 % bands (in each curve's colour)"].get_facecolor()
        assert to_rgba(swatch)[:3] == to_rgba("0.5")[:3]


def test_the_curves_title_names_a_model_file_by_its_name():
    from mlac import config as cfg

    plant = "mjcf:/somewhere/deep/plant.xml"
    config = cfg.set_field(cfg.preset("sac", "rbf", "quick"), "env", plant)
    assert curve.title(config) == "SAC-RBF on mjcf:plant.xml"
    assert curve.title(cfg.preset("mlac", "llr", "quick")) == "MLAC-LLR on pendulum/swingup"
