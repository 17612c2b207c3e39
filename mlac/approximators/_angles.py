"""``mlac.angles``' wraps compiled for the numba kernels: the same functions, bit for bit."""

from numba import njit

from mlac.angles import wrap_angle, wrap_difference

wrap_scalar = njit(cache=True)(wrap_angle)
wrap_difference_scalar = njit(cache=True)(wrap_difference)
