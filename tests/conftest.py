"""Test set-up: ``envs`` chooses the OpenGL backend before any test imports dm_control; the
yardsticks' disk cache (``mlac.app.yardsticks``) lives in a temporary folder of the session,
so that tests neither read nor write the user's cache; the markers ``dask`` and ``render``
imply ``slow``, so ``pytest -m "not slow"`` is the quick loop."""

import atexit
import os
import shutil
import signal
import tempfile
import threading
import time

import pytest

import envs  # noqa: F401

_CACHE = tempfile.mkdtemp(prefix="mlac-test-cache-")
os.environ["MLAC_CACHE_DIR"] = _CACHE  # worker processes inherit it
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.get_closest_marker("dask") or item.get_closest_marker("render"):
            item.add_marker(pytest.mark.slow)


def _kill_a_busy_worker(client, killed: list[int], delay: float = 0.5) -> threading.Thread:
    """Starts a thread that SIGKILLs the first worker of the Dask ``client`` seen running a
    job, ``delay`` seconds into it, and notes its pid in ``killed``."""

    def kill() -> None:
        deadline = time.time() + 120
        while time.time() < deadline and not killed:
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                time.sleep(delay)  # into its experiment
                pid = client.run(os.getpid)[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.02)

    killer = threading.Thread(target=kill)
    killer.start()
    return killer


@pytest.fixture
def kill_a_busy_worker():
    """``_kill_a_busy_worker``: (client, killed, delay=0.5) -> the started thread."""
    return _kill_a_busy_worker
