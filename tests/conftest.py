"""Test set-up: ``envs`` chooses the OpenGL backend before any test imports dm_control; the
yardsticks' disk cache (``mlac.app.yardsticks``) lives in a temporary folder of the session,
so that tests neither read nor write the user's cache; the markers ``dask`` and ``render``
imply ``slow``, so ``pytest -m "not slow"`` is the quick loop."""

import atexit
import os
import shutil
import tempfile

import pytest

import envs  # noqa: F401

_CACHE = tempfile.mkdtemp(prefix="mlac-test-cache-")
os.environ["MLAC_CACHE_DIR"] = _CACHE  # worker processes inherit it
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.get_closest_marker("dask") or item.get_closest_marker("render"):
            item.add_marker(pytest.mark.slow)
