"""``mlac tune`` on real Optuna: the space checked against the schema, a small tuning of
the pendulum (20 episodes) with its report, best.toml and confirmation, the same trials
twice, resumed after SIGKILL without repeating finished trials and without orphans, one
process at a time on an SQLite study, the bad inputs (one message, exit 2, nothing
written), and the execution layer's ``Stream`` on real Dask on loopback (cancellation)."""

from __future__ import annotations

import contextlib
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import optuna
import psutil
import pytest
from optuna.trial import TrialState

from mlac import config as cfg
from mlac.app import execute
from mlac.app.cli import main
from mlac.app.tasks import configure
from mlac.app.tune import search, space

SPACE = """
"critic.learning_rate" = { low = 0.05, high = 1.0, log = true }
critic.lam = { low = 0.5, high = 0.95 }
"agent.exploration.kind" = ["white", "colored"]
"""
TUNE = ["tune", "--algo", "mlac", "--approx", "llr", "--episodes", "20", "--experiments", "2"]


@pytest.fixture(scope="module")
def base() -> cfg.ExperimentConfig:
    return configure("mlac", "llr", "quick", lambda c: cfg.set_field(c, "episodes", 20))


def _space(tmp_path: Path, text: str = SPACE) -> Path:
    path = tmp_path / "space.toml"
    path.write_text(text)
    return path


def _study(out: Path) -> optuna.Study:
    return optuna.load_study(study_name="mlac-tune", storage=f"sqlite:///{out / 'tuning.db'}")


# ----------------------------------------------------------------------------- the space


def test_a_space_gives_optuna_distributions_and_configuration_values(tmp_path, base):
    text = SPACE + '"critic.distance_weights" = { each = { low = 0.01, high = 1.0, log = true } }\n'
    text += '"critic.neighbours" = { low = 5, high = 30, int = true }\n'
    found = space.load(_space(tmp_path, text), base)
    distributions = found.distributions()
    assert list(distributions) == [
        "critic.learning_rate", "critic.lam", "agent.exploration.kind",
        "critic.distance_weights[0]", "critic.distance_weights[1]", "critic.neighbours",
    ]  # fmt: skip
    assert distributions["critic.learning_rate"].log
    assert isinstance(distributions["critic.neighbours"], optuna.distributions.IntDistribution)
    params = {"critic.learning_rate": 0.2, "critic.lam": 0.7, "agent.exploration.kind": "colored",
              "critic.distance_weights[0]": 0.5, "critic.distance_weights[1]": 0.05,
              "critic.neighbours": 12}  # fmt: skip
    values = found.values(params)
    assert values["critic.distance_weights"] == [0.5, 0.05]
    config = cfg.from_dict({"critic": {"distance_weights": values["critic.distance_weights"]}},
                           base)  # fmt: skip
    assert config.critic.distance_weights == (0.5, 0.05)
    # the starting configuration's values inside the space (its lam 0.65 is; the rest too)
    start = found.params_of(base)
    assert start["critic.lam"] == base.critic.lam and start["agent.exploration.kind"] == "white"


def test_a_space_fixes_components_and_ties_one_field_to_another(tmp_path, base):
    text = '"critic.distance_weights" = { each = [{ low = 0.01, high = 1.0, log = true }, 1.0] }\n'
    text += '"actor.distance_weights" = { like = "critic.distance_weights" }\n'
    text += '"actor.memory_size" = { low = 1000, high = 8000, int = true }\n'
    text += '"critic.memory_size" = { like = "actor.memory_size" }\n'
    found = space.load(_space(tmp_path, text), base)
    # one Optuna parameter for the drawn component, one for the memories: the rest follow
    assert list(found.distributions()) == ["critic.distance_weights[0]", "actor.memory_size"]
    values = found.values({"critic.distance_weights[0]": 0.05, "actor.memory_size": 4000})
    assert values == {"critic.distance_weights": [0.05, 1.0], "actor.distance_weights": [0.05, 1.0],
                      "actor.memory_size": 4000, "critic.memory_size": 4000}  # fmt: skip
    # the starting weights (1.0, 0.1) do not lie in the space (its second is held at 1.0),
    # weights (0.5, 1.0) do
    assert base.critic.distance_weights == (1.0, 0.1)
    assert found.params_of(base) == {"actor.memory_size": 2000}
    other = cfg.set_field(base, "critic.distance_weights", [0.5, 1.0])
    assert found.params_of(other) == {"critic.distance_weights[0]": 0.5, "actor.memory_size": 2000}
    # the manifest's JSON gives the same space back (the report reads it so)
    assert space.Space.from_json(json.loads(json.dumps(found.to_json()))) == found
    # a space with a tie is another space than one without (a study cannot be resumed across)
    plain = space.load(_space(tmp_path, text.split("\n")[0] + "\n"), base)
    assert plain.identity() != found.identity()


@pytest.mark.parametrize(
    "text, message",
    [
        ('"critic.nope" = { low = 0.1, high = 0.2 }', "unknown field 'critic.nope'"),
        ('"critic.distance_weights" = { each = [1.0] }', "lists 1 component(s)"),
        ('"critic.distance_weights" = { each = [1.0, 0.5] }', "fixes every component"),
        ('"critic.distance_weights" = { each = [{ low = 0.1 }, 1.0] }', "needs both low and high"),
        ('"critic.distance_weights" = { each = [{ low = 0.1, high = 0.5 }, -1.0] }', "not allowed"),
        ('"actor.memory_size" = { like = "critic.memory_size" }', "must name another field"),
        ('"critic.lam" = { like = "critic.lam" }', "ties the field to itself"),
        ('"critic.lam" = { like = "critic.lam", low = 0.1 }', "a tie is"),
        (
            '"critic.lam" = { low = 0.1, high = 0.9 }\n"critic.distance_weights" = { like = '
            '"critic.lam" }',
            "ties fields of one shape",
        ),
        (
            '"actor.learning_rate" = { low = 0.5, high = 1.5 }\n"critic.lam" = { like = '
            '"actor.learning_rate" }',
            "is not allowed",
        ),
        ('"critic.lam" = { low = 0.5, high = 1.3 }', "the value 1.3 is not allowed"),
        ('"critic.lam" = { low = 0.5, ', "not valid TOML"),
        ('"critic.lam" = { low = 0.9, high = 0.5 }', "low must be below high"),
        ('"critic.lam" = { low = 0.0, high = 0.5, log = true }', "a log range needs low > 0"),
        ('"critic.lam" = { low = 0.1 }', "needs both low and high"),
        ('"critic.lam" = { low = 0.1, high = 0.5, by = 2 }', "unknown key(s) by"),
        ('"critic.lam" = 0.5', "must be a range"),
        ('"agent.exploration.kind" = ["white", "pink"]', "the value 'pink' is not allowed"),
        ('"agent.exploration.kind" = []', "must not be empty"),
        ('"critic.lam" = { each = { low = 0.1, high = 0.5 } }', "draws the components of a list"),
        ('"critic.neighbours" = { low = 2.5, high = 9, int = true }', "needs whole ends"),
        ("", "names no field"),
        (
            '"critic.translation_weight" = { low = 0.05, high = 0.5 }\n"critic.distance_weights"'
            " = { each = { low = 0.1, high = 1.0 } }",
            "changes nothing",
        ),
    ],
)
def test_a_bad_space_is_one_message_naming_what_is_wrong(tmp_path, base, text, message):
    with pytest.raises(space.SpaceError) as e:
        space.load(_space(tmp_path, text), base)
    assert message in str(e.value)


def test_a_diverged_experiment_is_worth_the_failure_level():
    returns = np.array([-3000.0, -2000.0, -1000.0])
    fine = search.Outcome(returns, None, None)
    diverged = search.Outcome(returns[:2], None, "physics diverged")
    assert search.value_of("final", fine, -1500.0) == -1000.0
    assert search.value_of("last50", fine, -1500.0) == -2500.0  # the final episode is greedy
    assert search.value_of("final", diverged, -1500.0) == -1500.0
    assert search.value_of("evaluation", search.Outcome(returns, np.array([1.0, 3.0]), None),
                           0.0) == 2.0  # fmt: skip


# ----------------------------------------------------------------------------- tuning


def _tune(tmp_path: Path, out: Path, *extra: str) -> int:
    return main([*TUNE, "--space", str(_space(tmp_path)), "--out", str(out), "--quiet",
                 "--workers", "1", *extra])  # fmt: skip


@pytest.fixture(scope="module")
def tuned(tmp_path_factory) -> Path:
    """A small tuning: 3 trials of 2 experiments, confirmed on 2 fresh seeds."""
    root = tmp_path_factory.mktemp("tuned")
    assert _tune(root, root / "out", "--trials", "3", "--confirm", "2") == 0
    return root / "out"


@pytest.mark.slow
def test_a_small_tuning_writes_its_study_report_best_toml_and_confirmation(tuned, base):
    study = _study(tuned)
    trials = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(trials) == 3
    assert trials[0].user_attrs.get("start")  # the starting configuration is trial 0
    assert trials[0].params["critic.lam"] == base.critic.lam
    for t in trials:
        assert len(t.user_attrs["values"]) == 2 and t.value == np.mean(t.user_attrs["values"])
    for name in ("tuning.md", "best.toml", "tune.json", "history.png", "slices.png"):
        assert (tuned / name).is_file(), name
    report = (tuned / "tuning.md").read_text()
    assert "Confirmed on 2 fresh seeds (1000-1001): quote these" in report
    assert "best - start (paired)" in report
    assert "Verdict on the fresh seeds: " in report
    confirmation = json.loads((tuned / "tune.json").read_text())["confirmation"]
    assert confirmation["seeds"] == [1000, 1001]
    assert confirmation["trial"] == study.best_trial.number
    # best.toml is the best trial's configuration, for mlac train --config
    config = cfg.load_toml(tuned / "best.toml", cfg.preset("mlac", "llr"))
    best = study.best_trial.params
    assert config.episodes == 20
    assert config.critic.lam == pytest.approx(best["critic.lam"])
    assert config.agent.exploration.kind == best["agent.exploration.kind"]
    # every experiment is one file, named by its configuration's digest
    files = list((tuned / "experiments").glob("*/seed-*.npz"))
    digests = {t.user_attrs["config_hash"] for t in trials}
    assert len(files) == 2 * len(digests) + 2 * 2 - (2 if study.best_trial.number == 0 else 0)


@pytest.mark.slow
@pytest.mark.dask
def test_the_same_request_gives_the_same_trials_on_dask_with_a_worker_lost_mid_trial(
    tmp_path, tuned, kill_a_busy_worker
):
    """The request of ``tuned`` (in-process) again, on a local Dask cluster of two workers,
    one of them SIGKILLed while it runs an experiment: its job is retried (as in ``sweep``)
    and every trial gets the parameters and value it got in-process."""
    from distributed import Client, LocalCluster

    killed: list[int] = []
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        client = Client(cluster)
        killer = kill_a_busy_worker(client, killed, delay=0.1)  # 20 episodes: about 1 s
        status = main([*TUNE, "--space", str(_space(tmp_path)), "--out", str(tmp_path / "again"),
                       "--quiet", "--trials", "3", "--confirm", "0",
                       "--scheduler", cluster.scheduler_address])  # fmt: skip
        killer.join()
        client.close()
    assert status == 0
    assert killed and not psutil.pid_exists(killed[0])
    first = [(t.params, t.value) for t in _study(tuned).trials]
    again = [(t.params, t.value) for t in _study(tmp_path / "again").trials]
    assert first == again


@pytest.mark.slow
def test_a_tuning_killed_mid_trial_resumes_without_repeating_finished_trials(tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "mlac.app.cli", *TUNE, "--space", str(_space(tmp_path))]
    command += ["--trials", "3", "--confirm", "0", "--workers", "2", "--quiet", "--out", str(out)]
    log = (tmp_path / "stderr.txt").open("w")
    client = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=log)
    parent = psutil.Process(client.pid)
    deadline, done, everyone = time.time() + 180, [], []
    while time.time() < deadline and not done and client.poll() is None:
        everyone = parent.children(recursive=True) or everyone
        if (out / "tune.json").is_file():  # the database is made (read it, not create it)
            try:
                done = _study(out).get_trials(states=(TrialState.COMPLETE,))
            except Exception:  # the database is being created
                done = []
        time.sleep(0.2)
    assert done, f"no trial finished: {(tmp_path / 'stderr.txt').read_text()[-2000:]}"
    client.send_signal(signal.SIGKILL)
    assert client.wait(timeout=60) == -signal.SIGKILL  # killed, not finished
    _, alive = psutil.wait_procs(everyone, timeout=30)
    assert not alive, f"left running: {[p.cmdline() for p in alive]}"
    before = {t.number: (t.params, t.value) for t in done}
    # ... and resumed: the finished trials stay as they were, the rest are run
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    study = _study(out)
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == 3
    assert {t.number: (t.params, t.value) for t in complete if t.number in before} == before
    assert all(t.state != TrialState.RUNNING for t in study.trials)
    # left running: asked again -- run by a later trial, or still waiting where more were in
    # flight at the kill than the trials the resumed call still needed
    waiting = [w.system_attrs.get("fixed_params") for w in study.get_trials(
        states=(TrialState.WAITING,))]  # fmt: skip
    for t in study.get_trials(states=(TrialState.FAIL,)):
        values = {**t.system_attrs.get("fixed_params", {}), **t.params}
        if not values:  # killed inside ask, neither sampled nor enqueued: nothing to repeat
            continue
        rerun = any(c.params == values for c in complete if c.number > t.number)
        assert rerun or values in waiting, t.number


def _stderr_until(client: subprocess.Popen, text: str, timeout: float) -> str:
    """``client``'s stderr, read line by line until a line holds ``text`` (or it ends)."""
    seen, deadline = [], time.time() + timeout
    while time.time() < deadline:
        line = client.stderr.readline()
        if not line:
            break
        seen.append(line)
        if text in line:
            break
    return "".join(seen)


@pytest.mark.slow
@pytest.mark.parametrize(
    "workers, how",
    [
        (1, "ctrl-c"),
        (1, "ctrl-c twice"),
        (1, "sigterm"),
        pytest.param(2, "ctrl-c", marks=pytest.mark.dask),
        pytest.param(2, "ctrl-c twice", marks=pytest.mark.dask),
        pytest.param(2, "sigterm", marks=pytest.mark.dask),
    ],
)
def test_an_interrupted_tuning_ends_with_one_line_and_its_status_and_resumes_saying_so(
    tmp_path, workers, how
):
    """Ctrl-C reaches the terminal's whole process group (the client and a local cluster's
    worker processes), SIGTERM the client: either ends ``mlac tune`` with 130 or 143, one
    line saying what was kept and the command that resumes -- no traceback, no crash (the
    in-process run once died of a segmentation fault, its job thread still in a kernel) --
    and the resumed call says how many trials were failed and are asked again."""
    import os

    out = tmp_path / "out"
    argv = [*TUNE[:-4], "--episodes", "300", "--experiments", "2", "--space"]
    argv += [str(_space(tmp_path)), "--trials", "4", "--confirm", "0", "--workers", str(workers)]
    argv += ["--quiet", "--out", str(out)]
    command = [sys.executable, "-m", "mlac.app.cli", *argv]
    client = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True, start_new_session=True)  # fmt: skip
    deadline, running = time.time() + 180, []
    while time.time() < deadline and not running and client.poll() is None:
        time.sleep(0.2)
        if (out / "tune.json").is_file():  # the database is made (read it, not create it)
            try:
                running = _study(out).get_trials(states=(TrialState.RUNNING,))
            except Exception:  # being created
                running = []
    assert running, client.communicate()[1]
    time.sleep(1.0)  # its experiments are running
    if how == "sigterm":
        client.send_signal(signal.SIGTERM)
    else:
        os.killpg(client.pid, signal.SIGINT)
        if how == "ctrl-c twice":
            time.sleep(0.2)
            with contextlib.suppress(ProcessLookupError):
                os.killpg(client.pid, signal.SIGINT)
    _, err = client.communicate(timeout=180)
    # a second Ctrl-C in the interpreter's last moments ends it by SIGINT itself (a shell
    # reports 130 for both)
    expected = {143} if how == "sigterm" else {130, -signal.SIGINT}
    assert client.returncode in expected, err
    assert "Traceback" not in err and "Segmentation" not in err and "rror" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    name = "SIGTERM" if how == "sigterm" else "Ctrl-C"
    study = _study(out)
    finished = len(study.get_trials(states=(TrialState.COMPLETE,)))
    assert lines[0].startswith(
        f"mlac: interrupted by {name}; the study ({finished} finished trial(s)) and its "
        "experiments ("
    )
    assert f"are kept in {out}; the same command resumes: mlac tune --algo mlac" in lines[0]
    stopped = study.get_trials(states=(TrialState.FAIL,))
    assert stopped and not study.get_trials(states=(TrialState.RUNNING,))
    again = [
        t for t in study.get_trials(states=(TrialState.WAITING,)) if "retry_of" in t.user_attrs
    ]
    assert len(again) == len(stopped)  # each asked again with its values
    if how != "ctrl-c":
        return
    resumed = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)  # fmt: skip
    seen = _stderr_until(resumed, "resuming the study", 120)
    resumed.send_signal(signal.SIGTERM)
    rest = resumed.communicate(timeout=180)[1]
    assert resumed.returncode == 143, seen + rest
    assert (
        f"mlac: resuming the study: {finished} finished trial(s) kept; {len(stopped)} failed "
        "(stopped "
        f"before their end), {len(again)} waiting to be asked again with their values"
    ) in seen


def test_resume_asks_again_a_trial_left_running_with_its_values_and_drops_one_never_sampled(
    tmp_path,
):
    """A kill can land inside Optuna's ask, before the values are suggested: an enqueued
    trial (the start) is asked again with its enqueued values and keeps its start mark; one
    neither sampled nor enqueued is failed and nothing is enqueued for it; a sampled one is
    enqueued with its values."""
    import io

    url = f"sqlite:///{tmp_path / 'tuning.db'}"
    study = optuna.create_study(storage=url, study_name="s", direction="maximize")
    study.enqueue_trial({"alpha": 0.5}, user_attrs={"start": True})
    study._pop_waiting_trial_id()  # the start, killed inside ask
    sampled = study.ask()
    sampled.suggest_float("alpha", 0.1, 1.0)
    study.ask()  # killed before sampling
    stream = io.StringIO()
    search._resume(study, study._storage, url, stream)
    assert [t.state for t in study.get_trials()][:3] == [TrialState.FAIL] * 3
    waiting = study.get_trials(states=(TrialState.WAITING,))
    assert [w.system_attrs["fixed_params"] for w in waiting] == [{"alpha": 0.5}, sampled.params]
    assert waiting[0].user_attrs == {"retry_of": 0, "start": True}
    assert stream.getvalue() == (
        "mlac: resuming the study: 0 finished trial(s) kept; 3 failed (stopped before their "
        "end), 2 waiting to be asked again with their values (their finished experiments are "
        "kept)\n"
    )


@pytest.mark.parametrize(
    "shift, words",
    [(+50.0, "use best.toml"), (-50.0, "keep the start"), (0.0, "includes 0")],
)
def test_the_verdict_follows_the_paired_interval_of_the_confirmation(shift, words):
    from mlac.app.tune import report

    rng = np.random.default_rng(0)
    start = rng.normal(-900.0, 30.0, 10)
    noise = rng.normal(0.0, 10.0, 10)
    best = start + shift + (noise - noise.mean())
    c = search.Confirmation(0, {}, tuple(range(1000, 1010)), best, start, best, start, -800.0)
    assert words in report.verdict(c)
    one = search.Confirmation(0, {}, (1000,), best[:1], start[:1], best[:1], start[:1], -800.0)
    assert "no verdict" in report.verdict(one)


@pytest.mark.slow
def test_pruning_stops_trials_only_after_their_first_experiment_and_cancels_the_rest(tmp_path):
    """10 trials of 2 experiments of 10 episodes (blocks of 1 episode, B = 10 steps per
    experiment), in-process: trials below the median are pruned, never before step B (their
    first experiment whole), and a pruned trial's second experiment leaves no file."""
    out = tmp_path / "out"
    argv = [*TUNE, "--space", str(_space(tmp_path)), "--out", str(out), "--quiet"]
    argv += ["--workers", "1", "--trials", "10", "--confirm", "0", "--prune", "--episodes", "10"]
    assert main(argv) == 0
    pruned = _study(out).get_trials(states=(TrialState.PRUNED,))
    assert pruned, "no trial was pruned"
    assert all(min(t.intermediate_values) == 0 for t in pruned)
    assert all(t.last_step >= 10 for t in pruned)  # pruned at step B or later
    digests = {d.name: len(list(d.glob("seed-*.npz"))) for d in (out / "experiments").iterdir()}
    assert sorted(digests.values())[0] == 1  # a pruned trial: seed 0 only, seed 1 cancelled
    report = (out / "tuning.md").read_text()
    assert f"{len(pruned)} pruned" in report


def test_a_second_tuning_on_one_sqlite_study_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    with search.exclusive(search.default_storage(out)):
        status = _tune(tmp_path, out, "--trials", "1", "--confirm", "0")
    assert status == 2
    assert "another mlac tune" in capsys.readouterr().err
    assert not (out / "tuning.db").exists()


# ----------------------------------------------------------------------------- bad input


def _listing(folder: Path) -> dict[str, int]:
    return {str(p): p.stat().st_mtime_ns for p in folder.rglob("*")} if folder.exists() else {}


@pytest.mark.parametrize(
    "space_text, extra, message",
    [
        ('"critic.nope" = { low = 0.1, high = 0.2 }', [], "unknown field"),
        ('"critic.lam" = { low = 0.5, high = 1.3 }', [], "is not allowed"),
        ('"critic.lam" = [0.5', [], "not valid TOML"),
        (SPACE, ["--trials", "0"], "--trials: must be an integer >= 1"),
        (SPACE, ["--storage", "sqlite:////nonexistent/folder/x.db"], "cannot open the study"),
        (SPACE, ["--storage", "nosuchdb://host/x"], "cannot open the study"),
    ],
)
def test_bad_input_is_one_message_exit_2_and_nothing_written(
    tmp_path, capsys, space_text, extra, message
):
    out = tmp_path / "out"
    status = main([*TUNE, "--space", str(_space(tmp_path, space_text)), "--out", str(out),
                   "--quiet", *extra])  # fmt: skip
    assert status == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_a_study_that_exists_with_another_space_is_refused_and_left_alone(tuned, tmp_path, capsys):
    before = _listing(tuned)
    other = _space(tmp_path, '"critic.lam" = { low = 0.5, high = 0.9 }\n')
    status = main([*TUNE, "--space", str(other), "--out", str(tuned), "--quiet", "--trials", "3"])
    assert status == 2
    assert "exists in this storage with another space" in capsys.readouterr().err
    assert _listing(tuned) == before


# ----------------------------------------------------------------------------- the stream


def _jobs(base: cfg.ExperimentConfig) -> list[execute.Job]:
    """Job 0: 40 episodes; job 1: 600, cancelled after its first block of 10."""
    return [
        execute.Job(f"job-{seed}", cfg.to_dict(cfg.set_field(base, "episodes", n)), seed, block=10)
        for seed, n in ((0, 40), (1, 600))
    ]


@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=pytest.mark.dask)])
def test_a_stream_reports_blocks_and_a_cancelled_job_ends_early(base, workers):
    with execute.stream(workers, progress=False) as s:
        for job in _jobs(base):
            s.submit(job)
        blocks: dict[str, list[int]] = {"job-0": [], "job-1": []}
        ended: dict[str, execute.Done] = {}
        while s.pending:
            event = s.get(timeout=120)
            assert event is not None, "no event within two minutes"
            if isinstance(event, execute.Block):
                blocks[event.key].append(event.done)
                assert len(event.returns) == 10
                if event.key == "job-1" and event.done == 10:
                    s.cancel(["job-1"])
            elif isinstance(event, execute.Done):
                ended[event.job.key] = event
        assert blocks["job-0"] == [10, 20, 30, 40]
        assert ended["job-0"].output is not None and ended["job-0"].output.returns.size == 40
        assert ended["job-1"].output is None  # cancelled after its first block
        assert len(blocks["job-1"]) < 60
        if isinstance(s, execute._DaskStream):  # and its worker stops running it
            deadline = time.time() + 30
            while time.time() < deadline and sum(s.client.run(_executing).values()):
                time.sleep(0.2)
            assert not sum(s.client.run(_executing).values()), "the worker kept running it"

        # a cancelled key asked for again runs again, its blocks those of the new run
        s.submit(execute.Job("job-1", _jobs(base)[0].config, 1, block=10))
        again = []
        while s.pending:
            event = s.get(timeout=120)
            assert event is not None, "no event within two minutes"
            if isinstance(event, execute.Block):
                again.append(event.done)
            elif isinstance(event, execute.Done):
                assert event.output is not None and event.output.returns.size == 40
        assert again == [10, 20, 30, 40]


def _executing(dask_worker) -> int:
    return dask_worker.state.executing_count


@pytest.mark.slow
def test_a_stopped_tuning_counts_the_experiments_it_ran(tmp_path, monkeypatch):
    """A call stopped before its end (Ctrl-C, SIGTERM: KeyboardInterrupt) still enters the
    manifest's runs with the experiments it ran, marked stopped, and the report counts it."""

    def stop(*args, **kwargs):
        raise KeyboardInterrupt

    out = tmp_path / "out"
    monkeypatch.setattr(search, "_confirm", stop)  # the search ran; stopped at confirming
    assert _tune(tmp_path, out, "--trials", "1", "--confirm", "2") == 130
    runs = json.loads((out / "tune.json").read_text())["runs"]
    assert runs == [{**runs[0], "experiments": 2, "stopped": True}]
    monkeypatch.undo()
    assert _tune(tmp_path, out, "--trials", "1", "--confirm", "2") == 0
    report = (out / "tuning.md").read_text()
    # 2 searched (stopped), then 2 confirming (the one trial is the start: its runs are one)
    assert "Experiments run: 4 in" in report and "2 call(s) (1 stopped before the end)" in report
