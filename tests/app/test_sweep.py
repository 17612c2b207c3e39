"""``mlac sweep`` and ``mlac sensitivity``: grid files, bad input refused before anything
runs, the results store, ranking with intervals, the best point as a ``--config`` file, the
heat-map and the sensitivity table and plot."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mlac import config as cfg
from mlac import toml
from mlac.app import ranking
from mlac.app import sweep as sw
from mlac.app.cli import main

EXAMPLE = """
algo = "mlac"
approx = "llr"
tuning = "best"
[set]                      # optional fixed overrides
"process.memory_size" = 100
[grid]
"actor.learning_rate" = [0.06, 0.12, 0.24]
"critic.neighbours" = [10, 15, 20]
"""


def _grid(tmp_path, text: str):
    path = tmp_path / "grid.toml"
    path.write_text(text)
    return path


def test_the_issues_example_grid_file_works_as_it_stands(tmp_path):
    sweep = sw.load_grid(_grid(tmp_path, EXAMPLE))
    found = sw.points(sweep, 600)
    assert len(found) == 9
    values = [(c.actor.learning_rate, c.critic.neighbours) for _, c in found]
    assert values[0] == (0.06, 10) and values[-1] == (0.24, 20) and len(set(values)) == 9
    base = cfg.preset("mlac", "llr", "best")
    for _, config in found:
        assert config.process.memory_size == 100 and config.episodes == 600
        assert config.critic.learning_rate == base.critic.learning_rate  # the rest: Table I


@pytest.mark.parametrize(
    "grid, named",
    [
        ('"critic.neighbors" = [10, 15]', "critic.neighbors"),  # no such field
        ('"critic.neighbours" = ["ten"]', "critic.neighbours must be an integer"),  # a type
        ('"critic.lam" = [0.5, 1.5]', "critic.lam must be in [0, 1]"),  # out of range
        ('"reference.learning_rate" = [0.1]', "MLAC has no reference"),  # not its role
        ('"critic.learning_rate" = []', "non-empty list"),
        ('"critic.learning_rate" = 0.3', "non-empty list"),
    ],
)
def test_a_bad_grid_is_refused_before_anything_runs_naming_the_field(tmp_path, capsys, grid, named):
    path = _grid(tmp_path, f'algo = "mlac"\napprox = "llr"\n[grid]\n{grid}\n')
    out = tmp_path / "out"
    assert main(["sweep", "--grid", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err
    assert not out.exists()  # nothing ran, nothing was written


def test_a_bad_base_is_refused_naming_what_is_allowed(tmp_path, capsys):
    path = _grid(tmp_path, 'algo = "mlac"\napprox = "lqr"\n[grid]\n"critic.lam" = [0.5]\n')
    assert main(["sweep", "--grid", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "approx must be one of rbf, llr, rbf+llr, llr+rbf, got 'lqr'" in capsys.readouterr().err
    path = _grid(
        tmp_path, 'algo = "sac"\napprox = "rbf"\nsteps = 3\n[grid]\n"critic.lam" = [0.5]\n'
    )
    assert main(["sweep", "--grid", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "unknown key(s) 'steps'" in capsys.readouterr().err
    path = _grid(tmp_path, 'algo = "sac"\napprox = "rbf"\n[set]\n"critic.lamda" = 0.5\n[grid]\n')
    assert main(["sweep", "--grid", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "[grid] table" in capsys.readouterr().err


TINY = """
algo = "sac"
approx = "rbf"
[grid]
"critic.learning_rate" = [0.2, 0.4]
"actor.learning_rate" = [0.05, 0.1]
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A finished 2 x 2 grid of 3 experiments of 4 episodes, run in this process."""
    folder = tmp_path_factory.mktemp("tiny")
    path = folder / "grid.toml"
    path.write_text(TINY)
    out = folder / "out"
    argv = ["sweep", "--grid", str(path), "--out", str(out), "--experiments", "3"]
    argv += ["--episodes", "4", "--workers", "1", "--quiet"]
    assert main(argv) == 0
    return path, out


@pytest.mark.slow
def test_a_sweep_writes_one_result_file_per_point_and_seed_and_ranks_the_points(tiny):
    _, out = tiny
    manifest = json.loads((out / "sweep.json").read_text())
    assert [p["label"] for p in manifest["points"]] == [
        "critic.learning_rate=0.2, actor.learning_rate=0.05",
        "critic.learning_rate=0.2, actor.learning_rate=0.1",
        "critic.learning_rate=0.4, actor.learning_rate=0.05",
        "critic.learning_rate=0.4, actor.learning_rate=0.1",
    ]
    files = sorted(f"{p.parent.name}/{p.name}" for p in out.glob("point-*/seed-*.npz"))
    assert files == [f"point-{i:03d}/seed-{s:02d}.npz" for i in range(4) for s in range(3)]
    text = (out / "ranking.md").read_text()
    assert "## By the mean return of the first 50" in text and "[95 % CI]" in text
    assert "With 3 experiments per point the intervals are wide" in text
    assert "**Warning: 3 experiments per point, fewer than 5: the intervals below" in text
    assert "(from 3 experiments per point: an interval that means little)" in text
    assert "below -1500 (the task's failure level: the level the task states)" in text
    rows = (out / "ranking.csv").read_text().splitlines()
    assert len(rows) == 5 and "last50_low" in rows[0]
    # the ranking is by the mean: rank 1 has the highest mean of the criterion
    sweep, episodes = sw.load_sweep(out)
    result = sw.run_sweep(sweep, out, 3, episodes, workers=1, progress=False)
    assert result.ran == 0  # all on disk
    means = {s.point.label: s.estimates["last50"].value for s in ranking.scores(result)}
    best = max(means, key=means.get)
    assert f"Best: {best}" in text.split("## By the mean return of the last 50")[1]


def test_the_best_point_is_a_file_mlac_train_config_accepts(tiny):
    """``mlac train`` with the file (and the command its header gives) runs exactly the
    configuration the sweep ran at that point: the same results digest."""
    import shlex

    from mlac.app.cli import _configure, build_parser
    from mlac.app.results import config_hash

    _, out = tiny
    text = (out / "best-last50.toml").read_text()
    command = next(line[2:] for line in text.splitlines() if line.startswith("# mlac train"))
    assert "--algo sac --approx rbf --tuning quick --episodes 4 --config" in command
    config = _configure(build_parser().parse_args(shlex.split(command)[1:]))
    sweep, episodes = sw.load_sweep(out)
    result = sw.run_sweep(sweep, out, 3, episodes, workers=1, progress=False)
    best = max(ranking.scores(result), key=lambda s: s.estimates["last50"].value)
    point = {p.name: c for p, c in result.points}[best.point.name]
    assert config_hash(config) == config_hash(point)
    assert config.critic.learning_rate == best.point.values["critic.learning_rate"]


def test_the_heat_map_over_two_grid_parameters(tiny, capsys):
    _, out = tiny
    argv = ["sweep", "--out", str(out), "--plot", "critic.learning_rate", "actor.learning_rate"]
    assert main([*argv, "--quiet"]) == 0
    assert (out / "heatmap-last50-critic.learning_rate-actor.learning_rate.png").stat().st_size
    bad = ["sweep", "--out", str(out), "--plot", "critic.lam", "actor.learning_rate", "--quiet"]
    assert main(bad) == 2
    assert "'critic.lam' is not a parameter of this grid" in capsys.readouterr().err


@pytest.mark.slow
def test_an_output_folder_of_another_sweep_is_refused_unless_forced(tiny, tmp_path, capsys):
    _, out = tiny
    other = _grid(tmp_path, TINY.replace("0.4", "0.8"))
    argv = ["sweep", "--grid", str(other), "--out", str(out), "--experiments", "1"]
    argv += ["--episodes", "4", "--workers", "1", "--quiet"]
    assert main(argv) == 2
    assert "holds the results of another sweep" in capsys.readouterr().err
    copy = tmp_path / "copy"
    import shutil

    shutil.copytree(out, copy)
    argv[argv.index(str(out))] = str(copy)
    assert main([*argv, "--force"]) == 0
    labels = [p["label"] for p in json.loads((copy / "sweep.json").read_text())["points"]]
    assert "critic.learning_rate=0.8, actor.learning_rate=0.05" in labels
    assert len(list(copy.glob("point-*/seed-*.npz"))) == 4  # the other sweep's are gone
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "notes.txt").write_text("mine")
    argv[argv.index(str(copy))] = str(tmp_path / "plain")
    assert main(argv) == 2
    assert "not a sweep's" in capsys.readouterr().err


def test_sensitivity_deviates_one_parameter_at_a_time(tmp_path):
    sweep = sw.Sweep(
        "mlac", "llr", "best", {}, {}, ("critic.neighbours", "critic.lam"), (0.5, 0.7, 1.4, 2.0)
    )
    found = sw.points(sweep, 600)
    labels = [p.label for p, _ in found]
    assert labels[0] == "base"
    assert [c.critic.neighbours for p, c in found if p.parameter == "critic.neighbours"] == [
        8,  # round(15 x 0.5)
        10,
        21,
        30,
    ]
    lams = [c.critic.lam for p, c in found if p.parameter == "critic.lam"]
    assert lams == pytest.approx([0.325, 0.455, 0.91])  # x2 = 1.3 is not allowed: left out
    for p, c in found[1:]:  # the others stay at the base values
        other = "critic.lam" if p.parameter == "critic.neighbours" else "critic.neighbours"
        assert cfg.get_field(c, other) == cfg.get_field(found[0][1], other)
    defaults = sw.default_parameters(found[0][1])
    assert defaults == (
        "critic.learning_rate",
        "critic.neighbours",
        "actor.learning_rate",
        "actor.neighbours",
        "process.neighbours",
        "critic.lam",
    )
    with pytest.raises(sw.SweepError, match=r"unknown parameter 'critic\.lamda'"):
        sw.points(sw.Sweep("sac", "rbf", "quick", {}, {}, ("critic.lamda",), (2.0,)), 10)


@pytest.mark.slow
def test_the_sensitivity_table_and_plot(tmp_path, capsys):
    out = tmp_path / "sens"
    argv = ["sensitivity", "--algo", "sac", "--approx", "rbf", "--tuning", "quick"]
    argv += ["--params", "critic.learning_rate,actor.learning_rate", "--factors", "0.5,2"]
    argv += ["--experiments", "3", "--episodes", "4", "--workers", "1", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    text = (out / "sensitivity.md").read_text()
    rows = [r for r in text.splitlines() if r.startswith("| critic") or r.startswith("| actor")]
    assert len(rows) == 4 and "| base | 1 |" in text
    assert "3 experiments per point decide only large effects" in text
    assert (out / "sensitivity.png").stat().st_size > 0
    bad = ["sensitivity", "--algo", "sac", "--approx", "rbf", "--factors", "0.5,x"]
    assert main([*bad, "--out", str(tmp_path / "b")]) == 2
    assert "argument --factors: must be numbers" in capsys.readouterr().err


def test_collect_leaves_out_a_point_that_is_not_finished(tiny):
    _, out = tiny
    sweep, episodes = sw.load_sweep(out)
    found = sw.points(sweep, episodes)
    returns, _ = sw.collect(out, found, 4)  # a fourth experiment is nowhere on disk
    assert returns == {}
    returns, _ = sw.collect(out, found, 3)
    assert len(returns) == 4 and all(np.isfinite(r).all() for r in returns.values())


def test_sensitivity_around_a_sweeps_best_point(tiny, tmp_path, capsys):
    _, out = tiny
    fixed = sw.toml_overrides(out / "best-last50.toml")
    assert set(fixed) == {"critic.learning_rate", "actor.learning_rate"}
    sweep = sw.Sweep("sac", "rbf", "quick", fixed, {}, ("critic.lam",), (0.5,))
    (_, config), (_, moved) = sw.points(sweep, 4)
    assert config.critic.learning_rate == fixed["critic.learning_rate"]
    assert moved.critic.learning_rate == fixed["critic.learning_rate"]  # fixed at every point
    assert moved.critic.lam == config.critic.lam * 0.5
    argv = ["sensitivity", "--algo", "sac", "--approx", "rbf", "--config", str(tmp_path / "no")]
    assert main(argv) == 2
    assert "cannot read configuration file" in capsys.readouterr().err


def test_grid_names_may_be_bare_dotted_keys_and_toml_round_trips(tmp_path):
    path = _grid(
        tmp_path, 'algo = "sac"\napprox = "rbf"\n[grid]\nactor.learning_rate = [0.1, 0.2]\n'
    )
    assert sw.load_grid(path).grid == {"actor.learning_rate": [0.1, 0.2]}
    values = {
        "critic.centres": (10, 5),
        "critic.learning_rate": 0.1,
        "agent.gradient_at": "current",
        "agent.greedy_final_episode": True,
        "episodes": np.int64(7),
    }
    back = toml.flat(toml.loads(toml.dumps(values, ["a header"])))
    assert back == {**values, "critic.centres": [10, 5], "episodes": 7}
    assert toml.format_value(np.float64(0.1)) == "0.1"  # not numpy 2's "np.float64(0.1)"


def test_integer_deviations_that_round_alike_run_once(capsys):
    sweep = sw.Sweep("sac", "rbf", "quick", {}, {}, ("agent.exploration.interval",), (0.5, 0.7))
    found = sw.points(sweep, 4)
    assert [c.agent.exploration.interval for _, c in found] == [3, 2]  # x0.7 is also 2
    assert "rounds to 2, a value already run" in capsys.readouterr().err
