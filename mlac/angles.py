"""Angles: the package's one 2 pi, its one wrap to [-pi, pi), and the wrap of a difference."""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wraps angles (floats or arrays) to [-pi, pi): (a + pi) mod 2 pi - pi."""
    return (a + math.pi) % TWO_PI - math.pi


def wrap_difference(d: np.ndarray | float) -> np.ndarray | float:
    """The difference d of two angles in [-pi, pi), so in (-2 pi, 2 pi), brought to [-pi, pi)
    by one turn at most (the LLR's query-centred coordinates): exact, and cheaper than
    ``wrap_angle``, which rounds differently in the last bit."""
    return d - TWO_PI * (d >= math.pi) + TWO_PI * (d < -math.pi)
