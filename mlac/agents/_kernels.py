"""Numba helpers for the agents' per-step arithmetic on small vectors (numpy's overhead)."""

from __future__ import annotations

import numpy as np
from numba import njit

from mlac.approximators._angles import wrap_scalar


@njit(cache=True)
def process_sample(
    x_tm1: np.ndarray,
    u: np.ndarray,
    x_t: np.ndarray,
    angle: np.ndarray,
    z: np.ndarray,
    target: np.ndarray,
) -> None:
    """The process model's training pair: input z = (x_k, u_k) and target x_{k+1} with its
    angles continued from x_k (x_k + wrap(x_{k+1} - x_k)), written into ``z`` and ``target``."""
    n = x_tm1.shape[0]
    for i in range(n):
        a = x_tm1[i]
        b = x_t[i]
        z[i] = a
        target[i] = a + wrap_scalar(b - a) if angle[i] else b
    for j in range(u.shape[0]):
        z[n + j] = u[j]


@njit(cache=True, fastmath={"contract"})
def _dot_column(dv: np.ndarray, jacobian: np.ndarray, column: int) -> float:
    """sum_i dv[0, i] * jacobian[i, column], accumulated in order with fused multiply-adds
    where the CPU has them. For the few states of the shipped tasks (n <= 3) that is bit for
    bit numpy's ``dv[0] @ jacobian[:, column]``, which the agents used before (larger
    products can differ from numpy's in the last bit, which BLAS sums in its own order)."""
    s = 0.0
    for i in range(dv.shape[1]):
        s += dv[0, i] * jacobian[i, column]
    return s


@njit(cache=True)
def chain_rule_gradient(
    dv: np.ndarray,
    jacobian: np.ndarray,
    n: int,
    zeroed: np.ndarray,
    scale: float,
    offset: np.ndarray,
    out: np.ndarray,
) -> None:
    """out_j = scale * sum_i dV/dx'_i * df_i/du_j + offset_j, with df/du_j = 0 where
    ``zeroed[j]`` (``dv``: (1, n), ``jacobian``: df/d(x, u), (n, n + m))."""
    for j in range(out.shape[0]):
        s = 0.0 if zeroed[j] else _dot_column(dv, jacobian, n + j)
        out[j] = scale * s + offset[j]
