"""Runs jobs in worker processes with one progress line fed by per-episode reports."""

from __future__ import annotations

import multiprocessing
import queue as queue_module
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

import numpy as np


class Progress:
    """One status line on stderr: episodes done, the latest return, time left.

    Until the first episode finishes it says that it is starting (the first run on a
    machine compiles the numba kernels, about a minute); the time left is estimated from
    the episodes after the first, so the compilation does not inflate it.
    """

    STARTING = "starting (the first run on this machine compiles the kernels: about a minute)"

    def __init__(self, total: int, stream=None, enabled: bool = True) -> None:
        self.total, self.done = total, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.start = time.perf_counter()
        self._first: float | None = None  # when the first episode finished
        self._shown = 0.0
        self.latest = float("nan")
        if enabled:
            self.stream.write(self.STARTING)
            self.stream.flush()

    def update(self, episode_return: float) -> None:
        """Counts one finished episode."""
        self.done += 1
        self.latest = episode_return
        now = time.perf_counter()
        if self._first is None:
            self._first = now
            if self.enabled:
                self.stream.write("\r" + " " * len(self.STARTING))
        if self.enabled and (now - self._shown > 0.2 or self.done == self.total):
            self._shown = now
            self.stream.write("\r" + self.line())
            if self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()

    def line(self) -> str:
        """The status line."""
        now = time.perf_counter()
        elapsed = now - self.start
        left = float("nan")
        if self._first is not None and self.done > 1 and now > self._first:
            left = (now - self._first) / (self.done - 1) * (self.total - self.done)
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        return (
            f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} episodes  "
            f"latest return {self.latest:8.1f}  elapsed {_clock(elapsed)}  left {_clock(left)}"
        )


def _clock(seconds: float) -> str:
    if not np.isfinite(seconds):
        return "--:--"
    m, s = divmod(round(seconds), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m:02d}:{s:02d}"


def _call(fn: Callable, job: tuple, queue) -> object:
    return fn(*job, queue.put)


def run_jobs(
    fn: Callable[..., object], jobs: Sequence[tuple], workers: int, bar: Progress
) -> Iterator[object]:
    """Yields ``fn(*job, report)`` for each job as it finishes (in any order).

    ``report(episode_return)`` is called by ``fn`` after each episode and advances ``bar``.
    With ``workers == 1`` the jobs run in this process, in order; otherwise in forked
    worker processes.  An interruption (Ctrl-C) cancels the jobs not yet started.
    """
    if workers <= 1:
        for job in jobs:
            yield fn(*job, bar.update)
        return
    context = multiprocessing.get_context("fork")
    with context.Manager() as manager:
        reports = manager.Queue()
        pool = ProcessPoolExecutor(workers, mp_context=context)
        try:
            pending = {pool.submit(_call, fn, job, reports) for job in jobs}
            while pending:
                done, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                _drain(reports, bar)
                for future in done:
                    yield future.result()
            _drain(reports, bar)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _drain(reports, bar: Progress) -> None:
    try:
        while True:
            bar.update(reports.get_nowait())
    except queue_module.Empty:
        pass
