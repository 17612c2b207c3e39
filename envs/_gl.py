"""Chooses a MuJoCo OpenGL backend (``MUJOCO_GL``) before dm_control is imported."""

from __future__ import annotations

import ctypes.util
import os

# Libraries each backend needs, in order of preference for headless work.
_BACKEND_LIBRARIES = (("egl", ("EGL",)), ("osmesa", ("OSMesa",)), ("glfw", ("glfw",)))


def select_backend() -> str:
    """Sets ``MUJOCO_GL`` to a backend whose library is present, unless the user set one.

    dm_control fixes its rendering backend when it is first imported, and fails to import
    when an explicitly requested backend cannot load.  Physics never needs OpenGL, so when no
    GL library is found the backend is set to ``disable``; rendering then reports what to
    install.

    Returns:
      The value of ``MUJOCO_GL`` now in effect.
    """
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    for backend, libraries in _BACKEND_LIBRARIES:
        if backend == "glfw" and not os.environ.get("DISPLAY"):
            continue
        if all(ctypes.util.find_library(lib) for lib in libraries):
            os.environ["MUJOCO_GL"] = backend
            return backend
    os.environ["MUJOCO_GL"] = "disable"
    return "disable"
