"""Test set-up: ``envs`` chooses the OpenGL backend before any test imports dm_control; the
yardsticks' disk cache (``mlac.app.yardsticks``) lives in a temporary folder of the session,
so that tests neither read nor write the user's cache."""

import atexit
import os
import shutil
import tempfile

import envs  # noqa: F401

_CACHE = tempfile.mkdtemp(prefix="mlac-test-cache-")
os.environ["MLAC_CACHE_DIR"] = _CACHE  # worker processes inherit it
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
