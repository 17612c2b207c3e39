"""The setup of the local Dask cluster's worker processes (``mlac.app.execute``).

Ctrl-C in a terminal signals every process of its foreground group: the client and each
worker process that its ``LocalCluster`` started.  The client stops the workers itself (it
cancels their tasks and closes the cluster), so a worker ignores SIGINT; otherwise each
would print its own ``KeyboardInterrupt`` traceback over the client's one line.
"""

from __future__ import annotations

import signal
import threading

from distributed.diagnostics.plugin import WorkerPlugin


class IgnoreInterrupts(WorkerPlugin):
    """A worker plugin: the worker's process ignores SIGINT from its start (a worker the
    nanny restarts gets it again)."""

    name = "mlac-ignore-interrupts"

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():  # a nanny's worker process
            signal.signal(signal.SIGINT, signal.SIG_IGN)
