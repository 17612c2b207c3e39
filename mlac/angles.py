"""Angles: the package's one 2 pi and its one wrap to [-pi, pi), in Python and compiled."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wraps angles (floats or arrays) to [-pi, pi): (a + pi) mod 2 pi - pi."""
    return (a + math.pi) % TWO_PI - math.pi


#: ``wrap_angle`` compiled for the numba kernels: the same function, bit for bit.
wrap_scalar = njit(cache=True)(wrap_angle)
