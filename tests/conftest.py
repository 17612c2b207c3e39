"""Test set-up: ``envs`` chooses the OpenGL backend before any test imports dm_control; the
markers ``dask`` and ``render`` imply ``slow``, so ``pytest -m "not slow"`` is the quick loop."""

import pytest

import envs  # noqa: F401


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.get_closest_marker("dask") or item.get_closest_marker("render"):
            item.add_marker(pytest.mark.slow)
