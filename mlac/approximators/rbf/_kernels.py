"""Numba kernels of the normalized RBF approximator (eqs. (6)-(7) of the paper, separable grid)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mlac.approximators._angles import wrap_scalar

# Layout of the arrays shared by the kernels (built once by ``RBF.__init__``):
#
# * ``cent`` (sum_j N_j,): the 1-D centres of every input dimension, concatenated;
# * ``prec`` (in_dim,): the diagonal precision A_jj = -8 ln(isect) / d_j^2;
# * ``meta`` (4, in_dim) int64: rows N_j, offset of dimension j in ``cent``/``pq``,
#   stride of dimension j in the flat feature index (first dimension fastest), and
#   1 where the input is an angle that is wrapped to [-pi, pi) before use;
# * ``pq`` (2, sum_j N_j) float64 scratch: row 0 the normalized 1-D features p_j,
#   row 1 their log-derivatives q_j (see ``_basis_1d``);
# * ``iscr`` (3, in_dim) int64 scratch: first and one-past-last index of the nonzero
#   p_j, and the odometer over the grid;
# * ``theta`` (out_dim, n_features): the parameters, stored transposed (the public
#   shape is (n_features, out_dim)) so that each output's parameters are contiguous.
#
# Because the Gaussians of eq. (7) have a diagonal precision on a tensor grid, the
# unnormalized feature is a product of 1-D Gaussians and so is the normalizer of
# eq. (6): phi_i(x) = prod_j p_j[n_j(i)](x_j) with p_j the 1-D normalized Gaussians.
# Every kernel works with this exact factorization (no feature is truncated).

OK = 0
BAD_INPUT = 1
BAD_ERROR = 2


@njit(cache=True)
def _basis_1d(
    x: np.ndarray,
    cent: np.ndarray,
    prec: np.ndarray,
    meta: np.ndarray,
    pq: np.ndarray,
    iscr: np.ndarray,
) -> bool:
    """Fills ``pq`` and the nonzero ranges of ``iscr`` for the input x; False if x is not finite.

    For each dimension j with centres c_jn: e_n = -A_jj (x_j - c_jn)^2 / 2 (eq. (7)),
    p_n = exp(e_n - max e) / sum_m exp(e_m - max e) (eq. (6), log-sum-exp safe) and
    q_n = mu_j - A_jj (x_j - c_jn) with mu_j = sum_m p_m A_jj (x_j - c_jm), so that
    d p_n / d x_j = p_n q_n and d phi_i / d x_j = phi_i q_j[n_j(i)], the paper's gradient.
    """
    d = x.shape[0]
    for j in range(d):
        xj = x[j]
        if not math.isfinite(xj):
            return False
        if meta[3, j] != 0:
            xj = wrap_scalar(xj)
        nj = meta[0, j]
        off = meta[1, j]
        a = prec[j]
        emax = -math.inf
        for n in range(nj):
            r = a * (xj - cent[off + n])
            pq[1, off + n] = r
            e = -0.5 * r * (xj - cent[off + n])
            pq[0, off + n] = e
            if e > emax:
                emax = e
        s = 0.0
        for n in range(nj):
            v = math.exp(pq[0, off + n] - emax)
            pq[0, off + n] = v
            s += v
        inv = 1.0 / s
        mu = 0.0
        first = nj
        last = -1
        for n in range(nj):
            v = pq[0, off + n] * inv
            pq[0, off + n] = v
            mu += v * pq[1, off + n]
            if v != 0.0:
                if first == nj:
                    first = n
                last = n
        for n in range(nj):
            pq[1, off + n] = mu - pq[1, off + n]
        iscr[0, j] = first
        iscr[1, j] = last + 1
    return True


@njit(cache=True)
def _contract(
    theta: np.ndarray,
    meta: np.ndarray,
    pq: np.ndarray,
    iscr: np.ndarray,
    y: np.ndarray,
    jac: np.ndarray,
    want_jac: bool,
) -> None:
    """Fills y[o] = sum_i theta[o, i] phi_i and, if want_jac, the input Jacobian.

    jac[o, j] = sum_i theta[o, i] phi_i q_j[n_j(i)] = dy_o / dx_j (Sec. IV-A).
    Loops over the grid with the first dimension innermost, skipping only the
    blocks whose 1-D factor is exactly zero (so the sums are exact).
    """
    d = meta.shape[1]
    n_out = theta.shape[0]
    for o in range(n_out):
        y[o] = 0.0
        if want_jac:
            for j in range(d):
                jac[o, j] = 0.0
    for j in range(1, d):
        iscr[2, j] = iscr[0, j]
    lo0 = iscr[0, 0]
    hi0 = iscr[1, 0]
    while True:
        base = 0
        w = 1.0
        for j in range(1, d):
            n = iscr[2, j]
            base += n * meta[2, j]
            w *= pq[0, meta[1, j] + n]
        if w != 0.0:
            for o in range(n_out):
                s = 0.0
                sq = 0.0
                for n0 in range(lo0, hi0):
                    t = theta[o, base + n0] * pq[0, n0]
                    s += t
                    sq += t * pq[1, n0]
                y[o] += w * s
                if want_jac:
                    jac[o, 0] += w * sq
                    ws = w * s
                    for j in range(1, d):
                        jac[o, j] += ws * pq[1, meta[1, j] + iscr[2, j]]
        # Advance the odometer over dimensions 1..d-1.
        j = 1
        while j < d:
            iscr[2, j] += 1
            if iscr[2, j] < iscr[1, j]:
                break
            iscr[2, j] = iscr[0, j]
            j += 1
        if j >= d:
            break


@njit(cache=True)
def _expand(meta: np.ndarray, pq: np.ndarray, phi: np.ndarray) -> None:
    """Writes the full feature vector phi_i = prod_j p_j[n_j(i)] (first dimension fastest)."""
    d = meta.shape[1]
    n0 = meta[0, 0]
    for n in range(n0):
        phi[n] = pq[0, n]
    size = n0
    for j in range(1, d):
        off = meta[1, j]
        # Block n of the new dimension is p_j[n] times the first `size` entries; go
        # backwards so block 0 (which overwrites those entries) comes last.
        for n in range(meta[0, j] - 1, -1, -1):
            v = pq[0, off + n]
            b = n * size
            for r in range(size):
                phi[b + r] = v * phi[r]
        size *= meta[0, j]


@njit(cache=True)
def value_jacobian(
    x: np.ndarray,
    cent: np.ndarray,
    prec: np.ndarray,
    meta: np.ndarray,
    pq: np.ndarray,
    iscr: np.ndarray,
    theta: np.ndarray,
    y: np.ndarray,
    jac: np.ndarray,
    want_jac: bool,
) -> int:
    """Fills y (out_dim,) and, if want_jac, jac (out_dim, in_dim); returns OK or BAD_INPUT."""
    if not _basis_1d(x, cent, prec, meta, pq, iscr):
        return BAD_INPUT
    _contract(theta, meta, pq, iscr, y, jac, want_jac)
    return OK


@njit(cache=True)
def features(
    x: np.ndarray,
    cent: np.ndarray,
    prec: np.ndarray,
    meta: np.ndarray,
    pq: np.ndarray,
    iscr: np.ndarray,
    phi: np.ndarray,
) -> int:
    """Fills phi (n_features,) with the normalized features of eq. (6); returns OK or BAD_INPUT."""
    if not _basis_1d(x, cent, prec, meta, pq, iscr):
        return BAD_INPUT
    _expand(meta, pq, phi)
    return OK


@njit(cache=True)
def predict(
    xs: np.ndarray,
    cent: np.ndarray,
    prec: np.ndarray,
    meta: np.ndarray,
    pq: np.ndarray,
    iscr: np.ndarray,
    theta: np.ndarray,
    ys: np.ndarray,
    jacs: np.ndarray,
    with_jacobians: bool,
) -> int:
    """Fills ys[k, o] = sum_i theta[o, i] phi_i(xs[k]) for every row and, if asked, the
    Jacobians into jacs[k] (else jacs[0] is scratch); returns OK or BAD_INPUT."""
    for k in range(xs.shape[0]):
        if not _basis_1d(xs[k], cent, prec, meta, pq, iscr):
            return BAD_INPUT
        _contract(theta, meta, pq, iscr, ys[k], jacs[k if with_jacobians else 0], with_jacobians)
    return OK


@njit(cache=True)
def update(
    x: np.ndarray,
    cent: np.ndarray,
    prec: np.ndarray,
    meta: np.ndarray,
    pq: np.ndarray,
    iscr: np.ndarray,
    phi: np.ndarray,
    theta: np.ndarray,
    traces: np.ndarray,
    error: np.ndarray,
    learning_rate: float,
    trace_decay: float,
) -> int:
    """z <- trace_decay * z + phi(x); theta[o] += learning_rate * error[o] * z (eqs. (1b)-(1c)).

    Returns OK, BAD_INPUT (x not finite) or BAD_ERROR (error not finite); nothing is
    changed unless the result is OK.
    """
    n_out = theta.shape[0]
    for o in range(n_out):
        if not math.isfinite(error[o]):
            return BAD_ERROR
    if not _basis_1d(x, cent, prec, meta, pq, iscr):
        return BAD_INPUT
    _expand(meta, pq, phi)
    n = phi.shape[0]
    for i in range(n):
        traces[i] = trace_decay * traces[i] + phi[i]
    for o in range(n_out):
        c = learning_rate * error[o]
        for i in range(n):
            theta[o, i] += c * traces[i]
    return OK
