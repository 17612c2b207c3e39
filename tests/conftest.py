"""Test set-up: ``envs`` chooses the OpenGL backend before any test imports dm_control."""

import envs  # noqa: F401
