"""``mlac reproduce``: a tiny study end to end, resumption, the manifest (the statistics and
the findings' verdicts: ``test_analysis.py``)."""

import json

import numpy as np
import pytest

from mlac.app.cli import main
from mlac.app.reproduce import StudyError, collect, run_study, study_configs


def tiny(out, **kwargs):
    return run_study(
        out, tunings=["quick"], experiments=2, episodes=5, workers=1, progress=False, **kwargs
    )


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
    assert sorted(p.name for p in (out / "quick_sac_rbf").iterdir()) == [
        "seed-00.npz",
        "seed-01.npz",
    ]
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

    from mlac.app.results import config_hash

    manifest = Path(__file__).parent.parent / "runs" / "paper" / "study.json"
    saved = json.loads(manifest.read_text())["configs"]
    configs = study_configs(["quick", "best"], 600)
    assert sorted(saved) == sorted(configs)
    for name, config in configs.items():
        assert saved[name]["hash"] == config_hash(config), name
