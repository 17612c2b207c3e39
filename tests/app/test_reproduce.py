"""``mlac reproduce``: a tiny study end to end, resumption, the manifest (the statistics and
the findings' verdicts: ``test_analysis.py``)."""

import io
import json

import numpy as np
import pytest

from mlac.app.cli import main
from mlac.app.reproduce import StudyError, collect, run_study, study_configs


def tiny(out, **kwargs):
    return run_study(
        out, tunings=["quick"], experiments=2, episodes=5, workers=1, progress=False, **kwargs
    )


@pytest.mark.dask
def test_tiny_study_through_the_cli(tmp_path, monkeypatch):
    import mlac.app.reproduce as reproduce

    # Two configurations x 2 experiments x 5 episodes.
    monkeypatch.setattr(reproduce, "COMBINATIONS", [("sac", "rbf"), ("mlac", "llr")])
    out = tmp_path / "paper"
    argv = ["reproduce", "--tuning", "quick", "--experiments", "2", "--episodes", "5"]
    assert main([*argv, "--out", str(out), "--workers", "2", "--quiet", "--reference", ""]) == 0
    with np.load(out / "returns.npz") as data:
        assert sorted(data.files) == ["quick_mlac_llr", "quick_sac_rbf"]
        assert data["quick_mlac_llr"].shape == (2, 5)
    # one results file: the per-seed files were a working format, consolidated and removed
    assert not (out / "quick_sac_rbf").exists() and not list(out.glob("*/seed-*.npz"))
    results = json.loads((out / "study.json").read_text())["results"]
    assert results["quick_sac_rbf"]["experiments"] == 2 and results["quick_sac_rbf"]["hash"]
    report = (out / "REPORT.md").read_text()
    assert "quick_mlac_llr" in report and "need both tunings" in report
    assert "2 experiments × 5 episodes" in report and "600 episodes on" not in report
    header = (out / "metrics.csv").read_text().splitlines()[0].split(",")
    assert header[:6] == [
        "configuration",
        "experiments",
        "finished",
        "diverged",
        "failures",
        "below_-1500",
    ]
    assert "first50_median" in header and "diverged_seeds" in header


@pytest.mark.slow
def test_resume_gives_the_same_results_as_one_run(tmp_path, monkeypatch):
    import mlac.app.reproduce as reproduce

    monkeypatch.setattr(reproduce, "COMBINATIONS", [("sac", "llr"), ("rmac", "rbf")])
    whole = tiny(tmp_path / "whole").returns
    # An interrupted study: only some experiment files were written, one is truncated, and
    # a temporary file of a killed writer is left behind.
    part = tmp_path / "part"
    tiny(part)
    (part / "quick_sac_llr" / "seed-01.npz").unlink()
    corrupt = part / "quick_rmac_rbf" / "seed-00.npz"
    corrupt.write_bytes(corrupt.read_bytes()[:100])
    (part / "quick_rmac_rbf" / ".seed-01.123.tmp.npz").write_bytes(b"partial")
    result = tiny(part)
    assert result.ran == 2
    assert not list(part.glob("*/.*.tmp.npz"))
    for name in whole:
        np.testing.assert_array_equal(result.returns[name], whole[name])
    assert tiny(part).ran == 0  # nothing left to do


@pytest.mark.slow
def test_a_consolidated_study_resumes_and_grows_without_losing_experiments(tmp_path, monkeypatch):
    import mlac.app.reproduce as reproduce

    monkeypatch.setattr(reproduce, "COMBINATIONS", [("sac", "rbf")])
    whole = run_study(tmp_path / "whole", ["quick"], 3, 4, workers=1, progress=False).returns
    out = tmp_path / "grown"
    run_study(out, ["quick"], 2, 4, workers=1, progress=False)
    reproduce.consolidate(out)
    assert not list(out.glob("*/seed-*.npz"))
    again = run_study(out, ["quick"], 2, 4, workers=1, progress=False)
    assert again.ran == 0  # read from returns.npz
    np.testing.assert_array_equal(again.returns["quick_sac_rbf"], whole["quick_sac_rbf"][:2])
    grown = run_study(out, ["quick"], 3, 4, workers=1, progress=False)
    assert grown.ran == 1  # only seed 2
    np.testing.assert_array_equal(grown.returns["quick_sac_rbf"], whole["quick_sac_rbf"])
    reproduce.consolidate(out, grown.returns)
    fewer = run_study(out, ["quick"], 1, 4, workers=1, progress=False)
    reproduce.consolidate(out, fewer.returns)  # asks for 1, keeps the 3 on disk
    with np.load(out / "returns.npz") as data:
        np.testing.assert_array_equal(data["quick_sac_rbf"], whole["quick_sac_rbf"])
    assert not list(out.glob("*/seed-*.npz"))
    # a configuration that changes (--force) does not read the old one's consolidated rows
    changed = run_study(out, ["quick"], 1, 5, workers=1, progress=False, force=True)
    assert changed.ran == 1 and changed.returns["quick_sac_rbf"].shape == (1, 5)
    reproduce.consolidate(out)
    # a corrupt results file is reported and its experiments run again
    (out / "returns.npz").write_bytes(b"not a zip file")
    stream = io.StringIO()
    rerun = run_study(out, ["quick"], 1, 5, workers=1, progress=False, stream=stream)
    assert rerun.ran == 1 and "returns.npz is unreadable" in stream.getvalue()
    np.testing.assert_array_equal(rerun.returns["quick_sac_rbf"], changed.returns["quick_sac_rbf"])


def test_a_folder_of_another_configuration_is_refused(tmp_path, monkeypatch):
    import mlac.app.reproduce as reproduce

    monkeypatch.setattr(reproduce, "COMBINATIONS", [("sac", "rbf")])
    tiny(tmp_path)
    with pytest.raises(StudyError, match="different configurations for quick_sac_rbf"):
        run_study(tmp_path, ["quick"], 2, 6, workers=1, progress=False)  # other episodes
    result = run_study(tmp_path, ["quick"], 2, 6, workers=1, progress=False, force=True)
    assert result.returns["quick_sac_rbf"].shape == (2, 6)
    manifest = json.loads((tmp_path / "study.json").read_text())
    assert manifest["configs"]["quick_sac_rbf"]["config"]["episodes"] == 6


def test_study_has_the_twelve_table_i_configurations():
    configs = study_configs(["quick", "best"], 600)
    assert len(configs) == 12
    assert configs["quick_mlac_llr"].actor.learning_rate == 0.18
    assert configs["best_sac_rbf"].actor.isect == 0.9
    assert configs["best_rmac_llr"].reference.neighbours == 15
    assert collect(__import__("pathlib").Path("/nonexistent"), configs, 1) == ({}, {})


def test_the_manifest_keeps_the_last_run(tmp_path, monkeypatch):
    import mlac.app.reproduce as reproduce

    monkeypatch.setattr(reproduce, "COMBINATIONS", [("sac", "rbf")])
    tiny(tmp_path)
    tiny(tmp_path)  # runs nothing, must not forget the last run's wall time
    last = json.loads((tmp_path / "study.json").read_text())["last_run"]
    assert last["experiments"] == 2 and last["wall_time_s"] > 0


@pytest.mark.slow
def test_set_changes_every_configuration_of_the_study(tmp_path, monkeypatch, capsys):
    import mlac.app.reproduce as reproduce

    configs = study_configs(["quick", "best"], 600, [("agent.exploration.interval", 1)])
    assert {c.agent.exploration.interval for c in configs.values()} == {1}
    assert configs["best_sac_rbf"].actor.isect == 0.9  # the rest is Table I
    monkeypatch.setattr(reproduce, "COMBINATIONS", [("sac", "rbf")])
    argv = ["reproduce", "--tuning", "quick", "--experiments", "1", "--episodes", "3", "--quiet"]
    out = ["--out", str(tmp_path), "--reference", ""]
    assert main([*argv, *out, "--set", "agent.exploration.interval=1"]) == 0
    manifest = json.loads((tmp_path / "study.json").read_text())
    assert manifest["configs"]["quick_sac_rbf"]["config"]["agent"]["exploration"]["interval"] == 1
    assert main([*argv, *out, "--set", "agent.no_such_field=1"]) == 2
    assert "no_such_field" in capsys.readouterr().err


def test_speed_only_fields_do_not_change_the_results_digest():
    from mlac import config as cfg
    from mlac.app.results import config_hash

    base = cfg.preset("mlac", "llr", "quick")
    assert config_hash(cfg.set_field(base, "critic.cache_size", 0)) == config_hash(base)
    assert config_hash(cfg.set_field(base, "critic.rcond", 1e-4)) != config_hash(base)


def test_the_committed_study_belongs_to_the_current_configurations():
    """``mlac reproduce`` resumes the committed study instead of refusing or recomputing it."""
    from pathlib import Path

    from mlac.app import store
    from mlac.app.results import config_hash

    study = Path(__file__).resolve().parents[2] / "runs" / "paper"
    saved = json.loads((study / "study.json").read_text())["configs"]
    configs = study_configs(["quick", "best"], 600, future_work=True)  # and Section VI's
    assert sorted(saved) == sorted(configs)
    for name, config in configs.items():
        assert saved[name]["hash"] == config_hash(config), name
    # its one results file holds every experiment: nothing to run, no per-seed files
    stored = store.read_consolidated(study)
    assert all(stored[name].holds(config) == 30 for name, config in configs.items())
    assert not list(study.glob("*/seed-*.npz"))
    jobs, _ = store.pending(study, configs, 30, stored=stored)
    assert jobs == []


@pytest.mark.slow
def test_the_future_work_joins_the_study_with_its_variants(tmp_path, monkeypatch):
    import mlac.app.reproduce as reproduce
    from mlac.app import paper

    monkeypatch.setattr(reproduce, "COMBINATIONS", [("rmac", "llr")])
    monkeypatch.setattr(
        paper, "FUTURE_CONFIGURATIONS", ("quick_switch_llr", "best_switch_llr@fixed50")
    )
    names = reproduce.study_names(["quick"], future_work=True)
    assert names == ["quick_rmac_llr", "quick_switch_llr"]  # a variant of best: not in quick
    result = run_study(tmp_path, ["quick", "best"], 2, 5, workers=1, progress=False,
                       future_work=True)  # fmt: skip
    assert sorted(result.returns) == sorted(
        ["quick_rmac_llr", "best_rmac_llr", "quick_switch_llr", "best_switch_llr@fixed50"]
    )
    configs = json.loads((tmp_path / "study.json").read_text())["configs"]
    agent = configs["best_switch_llr@fixed50"]["config"]["agent"]
    assert (agent["switch_rule"], agent["switch_episode"]) == ("episode", 50)
    assert configs["quick_switch_llr"]["config"]["agent"]["switch_rule"] == "plateau"
    assert paper.label_of("best_switch_llr@fixed50") == "RMAC→MLAC-LLR (switch at episode 50)"


def test_the_tuned_configurations_are_the_committed_tunings_best_trials():
    """Each ``@tuned`` configuration of the study is its preset with the best trial's values
    of its committed ``mlac tune`` run (``runs/tuning/<folder>/best.toml``), the tuning's
    episodes aside: the study runs the paper's 600."""
    from pathlib import Path

    from mlac import config as cfg
    from mlac.app import paper
    from mlac.app.tasks import resolve

    assert {"quick_mlac_rbf+llr", "best_mlac_rbf+llr"} <= set(paper.TUNED)
    runs = Path(__file__).resolve().parents[2] / "runs" / "tuning"
    configs = study_configs(["quick", "best"], 600, future_work=True)
    for base, (folder, _) in paper.TUNED.items():
        tuning, algo, approx = paper.parse(base)
        best = runs / folder / "best.toml"
        assert "search value" in best.read_text()  # written by mlac tune
        expected = cfg.set_field(cfg.load_toml(best, cfg.preset(algo, approx, tuning)),
                                 "episodes", 600)  # fmt: skip
        assert configs[f"{base}@tuned"] == resolve(expected).config, base
        assert configs[f"{base}@tuned"] != configs[base]
        assert paper.label_of(f"{base}@tuned").endswith("(tuned)")
