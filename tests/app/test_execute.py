"""The execution layer on real Dask, on loopback: the same results, bit for bit, in this
process, on a local cluster and on a scheduler given by address; a worker killed mid-sweep;
an interrupted sweep resumed; a killed client leaves no worker process behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
from distributed import Client, LocalCluster

from mlac.app import execute
from mlac.app import sweep as sw
from mlac.app.reproduce import run_study
from mlac.app.train import train
from mlac.config import preset, set_field

pytestmark = pytest.mark.dask

TINY = sw.Sweep("sac", "rbf", "quick", {}, {"critic.learning_rate": [0.2, 0.4]})


def _files(out: Path) -> dict[str, tuple[np.ndarray, str]]:
    """Every result file of a sweep or study folder: name -> (returns, error)."""
    found = {}
    for path in sorted(out.glob("*/seed-*.npz")):
        with np.load(path) as data:
            found[f"{path.parent.name}/{path.name}"] = (data["returns"], str(data["error"]))
    return found


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys() and a
    for key in a:
        np.testing.assert_array_equal(a[key][0], b[key][0], err_msg=key)  # bit for bit
        assert a[key][1] == b[key][1]


@pytest.fixture(scope="module")
def in_process(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("in-process")
    sw.run_sweep(TINY, out, 3, 4, workers=1, progress=False)
    return _files(out)


@pytest.fixture(scope="module")
def scheduler():
    """A scheduler with two worker processes, reached by its address."""
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        yield cluster.scheduler_address


def test_a_local_cluster_of_two_workers_gives_the_in_process_results(tmp_path, in_process):
    result = sw.run_sweep(TINY, tmp_path, 3, 4, workers=2, progress=False)
    assert result.ran == 6
    _same(_files(tmp_path), in_process)


def test_a_worker_killed_mid_sweep_still_gives_the_complete_identical_results(
    tmp_path, kill_a_busy_worker
):
    sweep = sw.Sweep("sac", "rbf", "quick", {}, {"critic.learning_rate": [0.2, 0.4]})
    reference = tmp_path / "reference"
    sw.run_sweep(sweep, reference, 2, 60, workers=1, progress=False)
    killed: list[int] = []
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        client = Client(cluster)
        killer = kill_a_busy_worker(client, killed)
        result = sw.run_sweep(
            sweep, tmp_path / "out", 2, 60, scheduler=cluster.scheduler_address, progress=False
        )
        killer.join()
        client.close()
    assert killed and not psutil.pid_exists(killed[0])
    assert result.ran == 4 and len(result.returns) == 2
    _same(_files(tmp_path / "out"), _files(reference))


def test_an_interrupted_sweep_resumed_skips_what_was_finished(tmp_path, in_process, monkeypatch):
    real, written = sw.write_result, []

    def write_then_stop(path, contents):
        if len(written) == 2:
            raise KeyboardInterrupt
        real(path, contents)
        written.append(path)

    monkeypatch.setattr(sw, "write_result", write_then_stop)
    with pytest.raises(KeyboardInterrupt):
        sw.run_sweep(TINY, tmp_path, 3, 4, workers=1, progress=False)
    monkeypatch.undo()
    before = {p: p.stat().st_mtime_ns for p in written}
    again = sw.run_sweep(TINY, tmp_path, 3, 4, workers=1, progress=False)
    assert again.ran == 4  # the two finished experiments were skipped, and kept as they were
    assert {p: p.stat().st_mtime_ns for p in written} == before
    _same(_files(tmp_path), in_process)


_GRID = """
algo = "sac"
approx = "rbf"
[grid]
"critic.learning_rate" = [0.2, 0.4]
"""


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_killed_client_leaves_no_worker_process_behind(tmp_path, how):
    grid = tmp_path / "grid.toml"
    grid.write_text(_GRID)
    command = [sys.executable, "-m", "mlac.app.cli", "sweep", "--grid", str(grid)]
    command += ["--episodes", "3000", "--experiments", "2", "--workers", "2", "--quiet"]
    command += ["--out", str(tmp_path / "out")]
    client = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(client.pid)
    deadline, workers = time.time() + 120, []
    while time.time() < deadline and len(workers) < 2:
        workers = [
            p for p in parent.children(recursive=True) if "spawn_main" in " ".join(p.cmdline())
        ]
        time.sleep(0.2)
    assert len(workers) == 2, "the local cluster's workers did not start"
    time.sleep(1.0)
    everyone = parent.children(recursive=True)
    client.send_signal(how)
    client.wait(timeout=60)
    _, alive = psutil.wait_procs(everyone, timeout=30)
    assert not alive, f"left running: {[p.cmdline() for p in alive]}"


def test_train_gives_identical_results_through_every_executor(tmp_path, scheduler):
    config = set_field(preset("sac", "llr"), "episodes", 3)
    outs = {}
    for name, options in {
        "in-process": {"workers": 1},
        "local": {"workers": 2},
        "scheduler": {"scheduler": scheduler},
    }.items():
        outs[name] = tmp_path / name
        train(config, [0, 1, 2], outs[name], progress=False, **options)
    reference = outs.pop("in-process")
    for out in outs.values():
        assert (out / "returns.csv").read_text() == (reference / "returns.csv").read_text()
        for seed in (0, 1, 2):
            name = f"agent-seed{seed}.npz"
            with np.load(out / name) as a, np.load(reference / name) as b:
                assert a.files == b.files
                for key in a.files:
                    np.testing.assert_array_equal(a[key], b[key])


def test_reproduce_gives_identical_results_through_every_executor(tmp_path, scheduler):
    runs = {
        "in-process": {"workers": 1},
        "local": {"workers": 2},
        "scheduler": {"scheduler": scheduler},
    }
    results = {}
    for name, options in runs.items():
        out = tmp_path / name
        run_study(out, ["quick"], 2, 3, progress=False, **options)
        results[name] = _files(out)
    _same(results["local"], results["in-process"])
    _same(results["scheduler"], results["in-process"])


def test_an_unreachable_scheduler_is_one_clear_message_within_seconds(
    tmp_path, capsys, monkeypatch
):
    """... and before anything on disk changes: ``--force`` would discard another sweep."""
    from mlac.app.cli import main

    monkeypatch.setattr(execute, "CONNECT_TIMEOUT_S", 2.0)  # three tries below, 5 s each else

    grid = tmp_path / "grid.toml"
    grid.write_text(_GRID)
    other = tmp_path / "other"
    (other / "point-000").mkdir(parents=True)
    (other / "sweep.json").write_text('{"identity": "another", "sweep": {}}')
    (other / "point-000" / "seed-00.npz").write_bytes(b"another sweep's result")
    argv = ["sweep", "--grid", str(grid), "--scheduler", "tcp://127.0.0.1:9"]
    start = time.perf_counter()
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert time.perf_counter() - start < 15
    err = capsys.readouterr().err
    assert "cannot reach a Dask scheduler at 'tcp://127.0.0.1:9' within 2 s" in err
    assert not (tmp_path / "o").exists()
    assert main([*argv, "--out", str(other), "--force"]) == 2
    assert (other / "point-000" / "seed-00.npz").read_bytes() == b"another sweep's result"
    run = tmp_path / "run"
    run.mkdir()
    (run / "returns.csv").write_text("an earlier run's returns")
    train = ["train", "--algo", "sac", "--approx", "rbf", *argv[3:], "--out", str(run)]
    assert main([*train, "--force"]) == 2
    assert "cannot reach a Dask scheduler" in capsys.readouterr().err
    assert (run / "returns.csv").read_text() == "an earlier run's returns"


def test_a_worker_lost_more_often_than_retried_is_one_clear_error(tmp_path, kill_a_busy_worker):
    import dask

    from mlac.app.execute import WorkersLost

    sweep = sw.Sweep("sac", "rbf", "quick", {}, {"critic.learning_rate": [0.2]})
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster:
            client = Client(cluster)
            killer = kill_a_busy_worker(client, [])
            with pytest.raises(WorkersLost, match="died, time after time"):
                sw.run_sweep(
                    sweep, tmp_path, 1, 300, scheduler=cluster.scheduler_address, progress=False
                )
            killer.join()
            client.close()


def test_a_job_runs_its_resolved_configuration_without_resolving_it_again(monkeypatch):
    """Resolution is one pass: a job (a resolved configuration's dict) builds the environment
    only to run; ``run_experiment`` resolves only what is not ``Resolved``."""
    from mlac import config as cfg
    from mlac.app import execute, experiment, tasks

    config = tasks.resolve_config(cfg.set_field(cfg.preset("sac", "llr"), "episodes", 2))
    calls = []
    real = tasks.resolve_config
    monkeypatch.setattr(tasks, "resolve_config", lambda c: calls.append(c) or real(c))
    direct = execute.run_job(cfg.to_dict(config), 3)
    assert calls == []
    again = experiment.run_experiment(config, 3)  # an ExperimentConfig: resolved first
    assert len(calls) == 1
    assert direct.returns.tolist() == again.returns.tolist()
