"""One execution layer for every runner: learning experiments as jobs, run in this process,
on a local Dask cluster or on any Dask scheduler, their results streamed back as they finish.

The job entry point is ``run_job``: (resolved configuration as a dict, seed) -> the contents
of the experiment's result file.  A job is a pure function of its arguments, so the results
are the same, bit for bit, whatever executor runs them, on how many workers, in what order
(only the measured wall times differ), on machines of one CPU type with the same versions of
numpy, numba and MuJoCo (numba compiles for the CPU it runs on).  The runners (``mlac
train``, ``mlac reproduce``, ``mlac sweep``, ``mlac sensitivity``) build jobs, pick an
executor once (``executor``) and write each result on this machine as it arrives, so a
client killed mid-run loses only the unfinished jobs.

Executors:

- ``InProcess``: the jobs one after another in this process (``--workers 1``, or one job).
- ``DaskExecutor``: a Dask ``LocalCluster`` of single-threaded worker processes (the
  default: one per core, at most one per job), or the cluster of a running scheduler
  (``--scheduler ADDRESS``).  A worker lost mid-job has the job run again elsewhere (the
  scheduler's ``distributed.scheduler.allowed-failures`` retries, 3 by default); the local
  cluster's workers end with the process that started them, however it ends.

Workers compile the numba kernels once per machine into ``__pycache__`` folders next to
the sources; where those are not writable (a shared, read-only installation) point
``NUMBA_CACHE_DIR`` at a writable folder in the workers' environment.  A job tells the
progress bar when numba starts compiling (numba's ``numba:compile`` event, which fires on a
cache miss only), so the bar says "compiling" exactly when a worker compiles.
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from mlac.app.experiment import run_experiment
from mlac.app.results import config_hash, experiment_contents
from mlac.app.tasks import Resolved
from mlac.config import from_dict
from mlac.errors import WorkersLost

#: Seconds to wait for a scheduler given by address before saying it cannot be reached.
CONNECT_TIMEOUT_S = 5.0
#: A Dask worker reports a job's episodes at most this often (and its last one).
REPORT_INTERVAL_S = 0.5
#: The event topic on which workers report finished episodes.
_TOPIC = "mlac-episodes"


@dataclass(frozen=True)
class Job:
    """One learning experiment to run.

    Attributes:
      key: A name unique among the jobs of one run (e.g. ``best_mlac_llr/seed-03``).
      config: The resolved configuration (``mlac.config.to_dict``).
      seed: The experiment's seed.
      agent: Also return the agent file's contents (``mlac train``).
      cost: Relative expected run time: costlier jobs start first.
      evaluation: Evaluation episodes after learning (``mlac.app.experiment.evaluate``;
        ``mlac benchmark``: 10), whose returns the result file then holds.
      block: Report the returns of every ``block`` episodes as they finish (a ``Block``
        event of a ``Stream``: ``mlac tune``'s pruning); 0 reports none.
    """

    key: str
    config: dict = field(repr=False)
    seed: int
    agent: bool = False
    cost: float = 1.0
    evaluation: int = 0
    block: int = 0


@dataclass
class JobOutput:
    """What a job returns.

    Attributes:
      result: The arrays of its result file (``mlac.app.results.experiment_contents``:
        returns, seed, config_hash, wall_time, error).
      agent: The agent file's contents (``Job.agent``), else None; None for a diverged
        experiment, which leaves no agent to replay.
    """

    result: dict[str, np.ndarray]
    agent: bytes | None = None

    @property
    def returns(self) -> np.ndarray:
        return self.result["returns"]

    @property
    def error(self) -> str | None:
        return str(self.result["error"]) or None

    @property
    def wall_time(self) -> float:
        return float(self.result["wall_time"])


def run_job(
    config: dict,
    seed: int,
    agent: bool = False,
    report: Callable[[int, float], None] | None = None,
    compiling: Callable[[], None] | None = None,
    evaluation: int = 0,
    block: int = 0,
    on_block: Callable[[int, tuple[float, ...]], None] | None = None,
) -> JobOutput:
    """Runs one learning experiment: the public job entry point of every executor.

    Args:
      config: The resolved configuration as a dict (``to_dict``; as in ``config.json``),
        which runs as it is (``mlac.app.tasks.Resolved``: no environment built to resolve
        it again).
      seed: The experiment's seed.
      agent: Also return the agent file's contents (the agent at the start of its final
        episode), unless the experiment diverged.
      report: Called with (episodes done, latest return) after every episode.
      compiling: Called once when numba starts compiling a kernel (not when it loads one
        from its cache).
      evaluation: Evaluation episodes after learning (their returns join the result).
      block, on_block: Called with (episodes done, the returns of the last ``block``
        episodes) after every ``block`` episodes and after the last (fewer returns then).
        An exception it raises ends the experiment (``Stream.cancel``).

    Returns:
      The result file's contents, and the agent file's when asked for.  A diverged
      experiment is a result too: its episodes so far and why it stopped.
    """
    experiment = from_dict(config)  # resolved by the caller: run as it is (no second pass)
    count, recent = [0], []

    def on_episode(episode) -> None:
        count[0] += 1
        if report is not None:
            report(count[0], float(episode.episode_return))
        if on_block is not None and block > 0:
            recent.append(float(episode.episode_return))
            if len(recent) == block or count[0] == experiment.episodes:
                on_block(count[0], tuple(recent))
                recent.clear()

    with compile_notice(compiling):
        outcome = run_experiment(Resolved(experiment), seed, on_episode, evaluation)
    contents = experiment_contents(
        outcome.returns,
        seed,
        config_hash(experiment),
        outcome.wall_time,
        outcome.error,
        outcome.evaluation if evaluation else None,
        outcome.cpu_time,
    )
    saved = outcome.agent_file_bytes() if agent and outcome.error is None else None
    return JobOutput(contents, saved)


@contextlib.contextmanager
def compile_notice(callback: Callable[[], None] | None) -> Iterator[None]:
    """Calls ``callback`` once, when numba first starts compiling a function in this block
    (its ``numba:compile`` event: a cache miss; a kernel loaded from numba's cache is no
    compilation)."""
    if callback is None:
        yield
        return
    from numba.core import event

    class Listener(event.Listener):
        told = False

        def on_start(self, _event) -> None:
            if not self.told:
                self.told = True
                callback()

        def on_end(self, _event) -> None:
            pass

    with event.install_listener("numba:compile", Listener()):
        yield


class Progress:
    """One progress bar (``tqdm``, on stderr) over the episodes of all jobs, with the latest
    return.  Until the first episode finishes it says that it is starting, and that it is
    compiling the numba kernels when a job says so (``compile_notice``: only where numba's
    cache does not hold them, e.g. the first run on a machine).  A job run again after its
    worker was lost counts only the episodes beyond those it had reported."""

    STARTING = "starting"
    COMPILING = "compiling the kernels (once per machine: about a minute)"

    def __init__(self, total: int, stream=None, enabled: bool = True) -> None:
        self.total = total
        self._done: dict[str, int] = {}
        self._lock = threading.Lock()
        self._bar = tqdm(
            total=total,
            desc=self.STARTING,
            unit="episode",
            file=stream or sys.stderr,
            disable=not enabled,
            smoothing=0.05,
            dynamic_ncols=True,
        )

    @property
    def done(self) -> int:
        """Episodes reported so far."""
        with self._lock:
            return sum(self._done.values())

    def compiling(self) -> None:
        """A job has started compiling kernels (said until the first episode finishes)."""
        with self._lock:
            if not self._done:
                self._bar.set_description(self.COMPILING)

    def update(self, key: str, episodes: int, latest: float) -> None:
        """Job ``key`` has finished ``episodes`` episodes, the last one scoring ``latest``."""
        with self._lock:
            new = episodes - self._done.get(key, 0)
            if new <= 0:  # a job run again repeats its episodes
                return
            if not self._done:
                self._bar.set_description("episodes", refresh=False)
            self._done[key] = episodes
            self._bar.set_postfix_str(f"latest return {latest:.1f}", refresh=False)
            self._bar.update(new)

    def close(self) -> None:
        with self._lock:
            self._bar.close()


class Executor:
    """Runs jobs; ``map`` yields (job, output) as each finishes, in any order."""

    workers: int = 1
    name: str = ""

    def map(self, jobs: Sequence[Job], progress: Progress) -> Iterator[tuple[Job, JobOutput]]:
        raise NotImplementedError

    def close(self) -> None:
        """Releases the executor's processes."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class InProcess(Executor):
    """The jobs one after another in this process, in order."""

    name = "in-process"

    def map(self, jobs: Sequence[Job], progress: Progress) -> Iterator[tuple[Job, JobOutput]]:
        for job in jobs:

            def report(done: int, latest: float, key: str = job.key) -> None:
                progress.update(key, done, latest)

            yield (
                job,
                run_job(
                    job.config, job.seed, job.agent, report, progress.compiling, job.evaluation
                ),
            )


class SchedulerUnreachable(ValueError):
    """The Dask scheduler at the given address did not answer."""


class DaskExecutor(Executor):
    """The jobs as Dask tasks: on a ``LocalCluster`` of ``workers`` single-threaded worker
    processes started here (``scheduler`` None), or on the cluster of the scheduler at
    ``scheduler``, whose workers must have ``mlac`` installed.

    Raises:
      SchedulerUnreachable: When the scheduler does not answer within ``connect_timeout``
        seconds (``CONNECT_TIMEOUT_S`` by default).
    """

    def __init__(
        self,
        scheduler: str | None = None,
        workers: int | None = None,
        connect_timeout: float | None = None,
    ) -> None:
        quiet()
        if connect_timeout is None:  # read here, so that a test may shorten it
            connect_timeout = CONNECT_TIMEOUT_S
        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler is None:
            self.workers = workers or os.cpu_count() or 1
            with _spawning_without_interrupts():
                self.cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                )
            try:
                self.client = Client(self.cluster)
                from mlac.app.dask_worker import IgnoreInterrupts

                self.client.register_plugin(IgnoreInterrupts())
            except BaseException:
                self.cluster.close()
                raise
            self.name = f"a local Dask cluster of {self.workers} worker processes"
        else:
            try:
                self.client = Client(scheduler, timeout=f"{connect_timeout}s")
            except Exception as e:  # unreachable (OSError, TimeoutError) or malformed
                raise SchedulerUnreachable(
                    f"cannot reach a Dask scheduler at {scheduler!r} within "
                    f"{connect_timeout:g} s ({type(e).__name__}: {e}); start one with "
                    f"'dask scheduler' and give its address, e.g. tcp://HOST:8786"
                ) from None
            self.workers = len(self.client.scheduler_info().get("workers", {}))
            self.name = f"the Dask scheduler at {scheduler} ({self.workers} workers now)"
            if self.workers == 0:
                print(
                    f"mlac: the Dask scheduler at {scheduler} has no workers yet; the "
                    f"experiments wait for them (start some with 'dask worker {scheduler}')",
                    file=sys.stderr,
                )

    def map(self, jobs: Sequence[Job], progress: Progress) -> Iterator[tuple[Job, JobOutput]]:
        from distributed import KilledWorker, as_completed

        topic = f"{_TOPIC}-{uuid.uuid4().hex}"
        self.client.subscribe_topic(topic, lambda event: _show(progress, event[1]))
        by_key = {}
        for job in jobs:
            future = self.client.submit(
                _dask_job,
                job.config,
                job.seed,
                job.agent,
                job.key,
                topic,
                job.evaluation,
                key=f"mlac-{job.key}-{uuid.uuid4().hex[:8]}",
                pure=False,
                priority=job.cost,
            )
            by_key[future.key] = (job, future)
        futures = [f for _, f in by_key.values()]
        try:
            for future in as_completed(futures):
                job, _ = by_key[future.key]
                try:
                    output = future.result()
                except KilledWorker as e:
                    raise WorkersLost(
                        f"the workers running experiment {job.key} died, time after time "
                        f"(out of memory?); the experiments finished before are kept, and a "
                        f"rerun resumes from them ({e})"
                    ) from None
                yield job, output
                future.release()
        finally:  # an error or an interruption: nothing else starts
            self.client.cancel([f for f in futures if not f.done()])
            self.client.unsubscribe_topic(topic)

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


@contextlib.contextmanager
def _spawning_without_interrupts() -> Iterator[None]:
    """SIGINT ignored while a local cluster starts its worker processes, which inherit that
    (``mlac.app.dask_worker``: Ctrl-C signals the terminal's whole process group, and a
    worker would print its own traceback; a worker the nanny restarts later ignores it from
    its plugin).  A Ctrl-C in these seconds is lost: the next one stops the command."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def quiet() -> None:
    """Dask logs errors only, here and in the worker processes started from here (they
    inherit the environment); the runners report what matters."""
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "error")
    logging.getLogger("distributed").setLevel(logging.ERROR)


def _show(progress: Progress, message: tuple) -> None:
    """A worker's message: ("compiling",) or (key, episodes done, latest return)."""
    if message[0] == "compiling" and len(message) == 1:
        progress.compiling()
    else:
        progress.update(*message)


def _dask_job(
    config: dict,
    seed: int,
    agent: bool,
    key: str,
    topic: str,
    evaluation: int = 0,
    block: int = 0,
) -> JobOutput:
    """``run_job`` on a Dask worker, its episodes reported to the client as events (every
    ``REPORT_INTERVAL_S`` seconds: the client's process also runs the local scheduler).  A
    job whose future was cancelled (``Stream.cancel``) ends at its next report: Dask does
    not stop a running task, so the job asks its worker whether its task is still wanted."""
    from distributed import get_worker
    from distributed.worker import thread_state

    worker, last = get_worker(), [0.0]
    episodes, task = config["episodes"], getattr(thread_state, "key", None)

    def report(done: int, latest: float) -> None:
        now = time.monotonic()
        if now - last[0] >= REPORT_INTERVAL_S or done == episodes:
            last[0] = now
            if block and _cancelled(worker, task):
                raise Cancelled(key)
            worker.log_event(topic, (key, done, latest))

    def on_block(done: int, returns: tuple) -> None:
        worker.log_event(topic, ("block", key, done, returns))

    compiling = lambda: worker.log_event(topic, ("compiling",))  # noqa: E731
    return run_job(config, seed, agent, report, compiling, evaluation, block, on_block)


def _cancelled(worker, task) -> bool:
    """Whether the worker's task ``task`` was cancelled (released by the client)."""
    state = getattr(worker, "state", None)
    if task is None or state is None:
        return False
    found = state.tasks.get(task)
    return found is None or found.state in ("cancelled", "released", "forgotten")


def executor(jobs: int, workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor of a run of ``jobs`` jobs: the scheduler at ``scheduler`` if given; else
    a local Dask cluster of ``workers`` processes (default: one per core), at most one per
    job; in this process when that is one.

    Raises:
      ValueError: For ``workers`` < 1.
      SchedulerUnreachable: When the scheduler does not answer.
    """
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if scheduler is not None:
        return DaskExecutor(scheduler)
    workers = max(1, min(workers or os.cpu_count() or 1, jobs))
    return InProcess() if workers == 1 else DaskExecutor(workers=workers)


def run_jobs(
    jobs: Sequence[Job],
    on_result: Callable[[Job, JobOutput], None],
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    stream=None,
    connected: Executor | None = None,
) -> Executor:
    """Runs ``jobs`` (costlier first) on the executor ``executor`` picks (or ``connected``,
    one opened before) and hands each output to ``on_result`` (in this process) as it
    arrives; returns the executor used (closed).  An error in a job stops the run with that
    error; the outputs handed over before it stay handed over (an interruption carries their
    number as ``finished``)."""
    jobs = sorted(jobs, key=lambda job: -job.cost)
    total = sum(job.config["episodes"] for job in jobs)
    bar = Progress(total, stream, enabled=progress and bool(jobs))
    finished = 0
    try:
        with connected or executor(len(jobs), workers, scheduler) as chosen:
            for job, output in chosen.map(jobs, bar):
                on_result(job, output)
                finished += 1
    except KeyboardInterrupt as e:  # the command says what it kept (``mlac.errors``)
        e.finished = finished
        raise
    finally:
        bar.close()
    return chosen


# ----------------------------------------------------------------------------- streams


@dataclass(frozen=True)
class Block:
    """A job's returns of its latest ``Job.block`` episodes (a ``Stream``'s event).

    Attributes:
      key: The job's key.
      done: Its episodes done.
      returns: The returns of the episodes since its previous block.
    """

    key: str
    done: int
    returns: tuple[float, ...]


@dataclass(frozen=True)
class Done:
    """A job that ended (a ``Stream``'s event): its output, or None when it was cancelled."""

    job: Job
    output: JobOutput | None


class Cancelled(Exception):
    """Raised in a job's report when the job was cancelled: the experiment ends there."""


class Stream:
    """Jobs submitted one at a time while earlier ones run, and their events (``Block``,
    ``Done``) as they come: the interface of a runner that chooses what to run next from what
    has finished (``mlac tune``).  Opened by ``stream``; ``close`` cancels what is left.

    Attributes:
      workers: The jobs that run at once.
      pending: Submitted jobs whose ``Done`` has not been taken yet.
    """

    workers: int = 1

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.pending = 0
        self._events: queue.Queue = queue.Queue()

    def submit(self, job: Job) -> None:
        raise NotImplementedError

    def cancel(self, keys: Sequence[str]) -> None:
        """Cancels the jobs ``keys`` (a running one ends at its next episode); each still
        gives its ``Done``, with output None unless it had finished."""
        raise NotImplementedError

    def get(self, timeout: float | None = None) -> Block | Done | None:
        """The next event (None after ``timeout`` seconds without one).

        Raises:
          WorkersLost: When the workers of a job died time after time.
          Exception: The error of a job that failed (not a divergence: that is a result).
        """
        try:
            event = self._events.get(timeout=timeout)
        except queue.Empty:
            return None
        event = self._take(event)
        if isinstance(event, Done):
            self.pending -= 1
        return event

    def _take(self, event):
        if isinstance(event, BaseException):
            raise event
        return event

    def close(self) -> None:
        """Cancels the jobs left and releases the processes."""

    def __enter__(self) -> Stream:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _ThreadStream(Stream):
    """The jobs one after another in a thread of this process (``InProcess``)."""

    def __init__(self, progress: Progress) -> None:
        super().__init__(progress)
        self._jobs: queue.Queue = queue.Queue()
        self._cancelled: set[str] = set()
        self._closing = False
        self._thread = threading.Thread(target=self._work, daemon=True, name="mlac-jobs")
        self._thread.start()

    def submit(self, job: Job) -> None:
        self.pending += 1
        self._cancelled.discard(job.key)  # a key cancelled before, asked for again
        self._jobs.put(job)

    def cancel(self, keys: Sequence[str]) -> None:
        self._cancelled.update(keys)

    def _stopped(self, key: str) -> bool:
        return self._closing or key in self._cancelled

    def _work(self) -> None:
        while (job := self._jobs.get()) is not None:
            if self._stopped(job.key):
                self._events.put(Done(job, None))
                continue

            def report(done: int, latest: float, key: str = job.key) -> None:
                if self._stopped(key):
                    raise Cancelled(key)
                self.progress.update(key, done, latest)

            def on_block(done: int, returns: tuple, key: str = job.key) -> None:
                self._events.put(Block(key, done, returns))

            try:
                output = run_job(
                    job.config, job.seed, job.agent, report, self.progress.compiling,
                    job.evaluation, job.block, on_block,
                )  # fmt: skip
            except Cancelled:
                output = None
            except BaseException as e:  # handed to the consumer, which raises it
                self._events.put(e)
                continue
            self._events.put(Done(job, output))

    def close(self) -> None:
        """Stops the running job at the end of its episode and waits for the thread: an
        interpreter that exits while the thread is inside MuJoCo or a numba kernel can crash
        (a segmentation fault), so the thread never outlives the stream."""
        self._closing = True
        self._jobs.put(None)
        while self._thread.is_alive():
            with contextlib.suppress(KeyboardInterrupt):  # stopping already: wait
                self._thread.join()


class _DaskStream(Stream):
    """The jobs as Dask tasks of a client (``DaskExecutor``)."""

    def __init__(self, client, progress: Progress) -> None:
        super().__init__(progress)
        self.client = client
        self._topic = f"{_TOPIC}-{uuid.uuid4().hex}"
        self._futures: dict[str, tuple[Job, object]] = {}
        self._runs: dict[str, str] = {}  # job key -> its current submission's tag
        self._counted = (0.0, 1)
        client.subscribe_topic(self._topic, self._on_event)

    @property
    def workers(self) -> int:  # type: ignore[override]
        """The threads of the cluster's workers now (read again every 10 s: workers come
        and go)."""
        when, count = self._counted
        if time.monotonic() - when > 10:
            count = max(1, sum(self.client.nthreads().values()))
            self._counted = (time.monotonic(), count)
        return count

    def _on_event(self, event) -> None:
        message = event[1]
        if message[0] == "block" and len(message) == 4:
            key, _, tag = message[1].rpartition("#")
            if self._runs.get(key) == tag:  # not a block of a cancelled earlier run
                self._events.put(Block(key, *message[2:]))
        else:
            if len(message) == 3:
                message = (message[0].rpartition("#")[0], *message[1:])
            _show(self.progress, message)

    def submit(self, job: Job) -> None:
        tag = uuid.uuid4().hex[:8]
        future = self.client.submit(
            _dask_job, job.config, job.seed, job.agent, f"{job.key}#{tag}", self._topic,
            job.evaluation, job.block, key=f"mlac-{job.key}-{tag}", pure=False,
            priority=job.cost,
        )  # fmt: skip
        self._futures[job.key] = (job, future)
        self._runs[job.key] = tag
        self.pending += 1
        future.add_done_callback(lambda _, key=job.key: self._events.put(key))

    def cancel(self, keys: Sequence[str]) -> None:
        futures = [self._futures[k][1] for k in keys if k in self._futures]
        futures = [f for f in futures if not f.done()]  # a finished one keeps its result
        if futures:
            self.client.cancel(futures)

    def _take(self, event):
        if not isinstance(event, str):
            return super()._take(event)
        from distributed import KilledWorker

        job, future = self._futures.pop(event)
        if future.cancelled():
            return Done(job, None)
        try:
            output = future.result()
        except KilledWorker as e:
            raise WorkersLost(
                f"the workers running experiment {job.key} died, time after time (out of "
                f"memory?); the experiments finished before are kept, and a rerun resumes "
                f"from them ({e})"
            ) from None
        future.release()
        return Done(job, output)

    def close(self) -> None:
        self.cancel(list(self._futures))
        self.client.unsubscribe_topic(self._topic)


@contextlib.contextmanager
def stream(
    workers: int | None = None,
    scheduler: str | None = None,
    total: int = 0,
    progress: bool = True,
    out=None,
    connected: Executor | None = None,
) -> Iterator[Stream]:
    """A ``Stream`` on the executor ``executor`` picks for ``workers`` (default: one per
    core) or ``scheduler`` (or ``connected``, one opened before), with a progress bar over
    ``total`` episodes; closed, with its executor, on leaving."""
    chosen = connected or executor(workers or os.cpu_count() or 1, workers, scheduler)
    bar = Progress(total, out, enabled=progress and total > 0)
    try:
        with chosen:
            if isinstance(chosen, DaskExecutor):
                opened: Stream = _DaskStream(chosen.client, bar)
            else:
                opened = _ThreadStream(bar)
            with opened:
                yield opened
    finally:
        bar.close()
