"""Numba kernels of the local linear regression (LLR) approximator: search, fit, update.

What these kernels compute is ``reference.ReferenceLLR`` (this folder's): brute-force
neighbours, a least-squares fit, the update's seven steps
(``tests/test_reference_approximators.py`` holds them equal to 1e-9). What they add is
speed only, and this is the one place it is explained:

* Search: the weighted L1 distances in one branch-free loop per input over the transposed
  memory; the k nearest by a bounded insertion sort, not a full sort; for a large memory a
  threshold pre-pass (the j-th smallest distance of every s-th row) lets the sort skip rows
  that cannot be among the k nearest (``_search``).  A memory with ``search`` "index" (or
  "auto", large enough) finds the same rows through an exact k-d tree (``_index``,
  ``_nearest``); its rows' changes go in as they are made (``_index.note_change``).
* Traces: a memory of ``LIST_FROM`` rows or more lists the rows whose traces may be non-zero,
  and the update's trace steps go over them only (``llr_update``); it keeps its lowest score
  in a tree (``_build_lowest``, ``_score_changed``), so the replacement needs no scan.
* Fit: a one-sided Jacobi SVD of the k x d centred design (``_jacobi_svd``), in place, where
  the reference calls ``np.linalg.lstsq``.
* Neighbour cache (``cache_size``): the neighbour lists (k + 2 rows) of the last distinct
  queries, repaired on every insertion (``_repair_cache``), so that a query asked again -- an
  LLR critic's V(x_k) after V(x_{k+1}) was asked the step before, MLAC's second actor query --
  needs no search, and gets exactly what a search would give.
* Reuse: an update right after a query at the same input, on an unchanged memory, takes that
  query's neighbours and fit from the workspace.
* The lowest-score row in blocks of 8 (``_lowest_score_row``); with ``trace_decay = 0`` only
  the neighbours and the new row are stepped.
* Layout: settings, memory and scratch in one float and one integer array with named views
  (``views``), so a kernel call passes 5-9 arguments (numba's dispatch costs about 57 ns per
  array argument).

What each piece buys (N = 2000, k = 25, two inputs, one output, on the project's 2-core Intel
Xeon; ranges over repeated runs, the machine's speed varies by up to 20 % between runs).
From ``mlac bench``: a query at a fresh input costs 7.4-8.9 us and an update 9.3-12.7 us;
the reuse saves 5-7 us of a query followed by an update at the same input (``llr/query+update``
11.5-14.5 us against ``llr/query`` plus ``llr/update``); the cache saves 3-9 us of a critic's
step, a ``predict`` at (x_{k+1}, x_k) and an update at x_k (``llr/agent-step`` 13.5-14.7 us,
``.../cache=0`` 16.5-23.7 us), for 0.1-0.3 us of repair work on an update; skipping the trace
step with ``trace_decay = 0`` saves 0.3-0.6 us.  From builds with a piece removed (they
cannot be switched off at run time): the pre-pass saves 0.9-1.2 us of a search, the block-of-8
scan 1.5-1.9 us of an update (a plain scan of 2000 scores costs 2.2 us, this one 0.3-0.5 us),
the two-array layout 0.3-0.6 us of a kernel call.

Traces that are never reset become subnormal and stay there (5e-324 * 0.6305 rounds back to
5e-324); on Intel CPUs each costs 12-25 ns in both the decay and the trace step.  A benchmark
that cycled through 64 fixed inputs without resetting the traces left about 700 such rows in
a memory of 2000 and measured 40-50 us per update instead of 9-13 us.  Agents reset the traces
every episode (0.6305^100 ~ 1e-20 after 100 steps), so they never meet them; ``mlac bench``
times updates at fresh inputs, as agents make them.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from mlac.angles import TWO_PI
from mlac.approximators._angles import wrap_difference_scalar, wrap_scalar
from mlac.approximators.llr import _index as _ix

PI = math.pi

#: Most sweeps of the one-sided Jacobi SVD (2-3 suffice for 2-3 inputs).
MAX_SWEEPS = 60
_EPS = 2.220446049250313e-16

#: Status codes the kernels return (0: success).
OK = 0
BAD_INPUT = 1
BAD_ERROR = 2
BAD_TARGET = 3

#: ``llr_update`` steps the traces over the whole memory, not over the rows listed as traced,
#: where this many times their number exceeds the fill (a list's indirect pass costs more
#: per row than a plain one).
DENSE_SHARE = 3
#: ... and keeps no list in a memory of fewer rows: an episode's neighbours cover most of it;
#: from as many rows the lowest score is kept in a tree too (``_lowest``), not scanned for.
LIST_FROM = 8000


def lowest_leaves(n: int) -> int:
    """The leaves of the tree of the lowest scores over n rows: the power of 2 >= n."""
    return 1 << max(n - 1, 0).bit_length()


def _listed_sizes(n: int) -> tuple[int, int]:
    """Lengths in ``meta`` of the traced rows' list and flags, and of the tree of the lowest
    scores, of a memory of n rows (none below ``LIST_FROM``)."""
    return (2 * n, 2 * lowest_leaves(n)) if n >= LIST_FROM else (0, 0)


#: Score modes of ``llr_update``.
SCORE_DISTANCE = 0
SCORE_RESIDUAL = 1


@njit(cache=True)
def _prepare_query(x: np.ndarray, angle: np.ndarray, xw: np.ndarray) -> bool:
    """Copies x into xw with the angles wrapped; returns False if x is not finite."""
    for j in range(x.shape[0]):
        v = x[j]
        if not math.isfinite(v):
            return False
        xw[j] = wrap_scalar(v) if angle[j] else v
    return True


#: The threshold pre-pass of the neighbour search is used from this many rows per neighbour.
PREPASS_ROWS_PER_NEIGHBOUR = 16
#: ... and from this many neighbours.
PREPASS_MIN_NEIGHBOURS = 8


@njit(cache=True)
def _distances(
    xw: np.ndarray,
    inputs_t: np.ndarray,
    fill: int,
    weights: np.ndarray,
    angle: np.ndarray,
    dist: np.ndarray,
) -> None:
    """Weighted L1 distances of the first ``fill`` rows to xw, into ``dist``.

    ``inputs_t`` is the transposed memory (in_dim x N), so every input dimension is one
    branch-free, vectorisable loop. For angles |wrap(a)| = min(|a|, 2 pi - |a|).
    """
    for j in range(xw.shape[0]):
        xj = xw[j]
        wj = weights[j]
        col = inputs_t[j]
        if j == 0:
            if angle[j]:
                for i in range(fill):
                    a = abs(xj - col[i])
                    dist[i] = wj * min(a, TWO_PI - a)
            else:
                for i in range(fill):
                    dist[i] = wj * abs(xj - col[i])
        elif angle[j]:
            for i in range(fill):
                a = abs(xj - col[i])
                dist[i] += wj * min(a, TWO_PI - a)
        else:
            for i in range(fill):
                dist[i] += wj * abs(xj - col[i])


@njit(cache=True)
def _select(dist: np.ndarray, kk: int, limit: float, nd: np.ndarray, ni: np.ndarray) -> int:
    """Bounded insertion sort: the kk smallest entries of ``dist`` below ``limit``.

    Writes them sorted by (distance, index) into ``nd`` (values) and ``ni`` (positions) and
    returns how many were found (< kk if fewer than kk entries lie below ``limit``).
    """
    cnt = 0
    worst = limit
    for t in range(dist.shape[0]):
        dv = dist[t]
        if dv < worst:
            p = cnt if cnt < kk else kk - 1
            while p > 0 and nd[p - 1] > dv:
                nd[p] = nd[p - 1]
                ni[p] = ni[p - 1]
                p -= 1
            nd[p] = dv
            ni[p] = t
            if cnt < kk:
                cnt += 1
            if cnt == kk:
                worst = nd[kk - 1]
    return cnt


@njit(cache=True)
def _search(
    xw: np.ndarray,
    inputs_t: np.ndarray,
    fill: int,
    k: int,
    weights: np.ndarray,
    angle: np.ndarray,
    nd: np.ndarray,
    ni: np.ndarray,
    dist: np.ndarray,
) -> int:
    """Finds the min(fill, k) nearest rows by weighted L1 distance (exact brute force).

    The result, in ``ni`` (rows) and ``nd`` (distances), is sorted by increasing distance,
    ties going to the lower row index. Returns the number of neighbours.

    A bounded insertion sort over all distances costs about k (1 + ln(fill / k))
    insertions. For a large memory a pre-pass takes the j-th smallest distance T of every
    s-th row (s ~ 3k/8, j ~ 3k/s, so about 3k rows lie at or below T); the sort then only
    looks at rows with distance <= T. As long as at least k rows qualify, every row left
    out is farther than the k-th neighbour, so the result is exactly that of the full sort
    (which runs instead when fewer qualify).
    """
    kk = min(fill, k)
    if kk <= 0:
        return 0
    _distances(xw, inputs_t, fill, weights, angle, dist)
    dv = dist[:fill]
    if kk >= PREPASS_MIN_NEIGHBOURS and fill >= PREPASS_ROWS_PER_NEIGHBOUR * kk:
        stride = (3 * kk) // 8
        j = min((3 * kk + stride - 1) // stride, kk)
        if _select(dv[::stride], j, np.inf, nd, ni) == j:
            limit = np.nextafter(nd[j - 1], np.inf)
            if _select(dv, kk, limit, nd, ni) == kk:
                return kk
    _select(dv, kk, np.inf, nd, ni)
    return kk


@njit(cache=True)
def _nearest(
    xw: np.ndarray,
    inputs_t: np.ndarray,
    fill: int,
    k: int,
    weights: np.ndarray,
    angle: np.ndarray,
    nd: np.ndarray,
    ni: np.ndarray,
    dist: np.ndarray,
    meta: np.ndarray,
    ixf: np.ndarray,
    ixi: np.ndarray,
) -> int:
    """The min(fill, k) nearest rows of a memory with an index, sorted by (distance, row): by
    the index (``_index``, built here when it is not) once the memory holds
    ``META_IX_FROM`` rows and outside the brute-force spells of a self-judging index
    (``_index.judge``), else by ``_search``'s brute force -- the same rows either way."""
    if fill >= meta[META_IX_FROM]:
        if ixi[_ix.IX_BRUTE_LEFT] > 0:
            ixi[_ix.IX_BRUTE_LEFT] -= 1
        else:
            if not meta[META_IX_BUILT]:
                _ix.build(inputs_t, fill, weights, ixi, ixf)
                meta[META_IX_BUILT] = 1
            n = inputs_t.shape[1]
            length = _ix.search(xw, n, fill, k, weights, angle, nd, ni, ixi, ixf)
            if _ix.judge(ixi, fill):
                meta[META_IX_BUILT] = 0
            return length
    return _search(xw, inputs_t, fill, k, weights, angle, nd, ni, dist)


@njit(cache=True)
def _jacobi_svd(a: np.ndarray, v: np.ndarray, n: int) -> None:
    """One-sided (Hestenes) Jacobi SVD of the first n rows of ``a`` (n x d), in place.

    On return the columns of ``a[:n]`` are mutually orthogonal (``a <- a V``, so column j
    is sigma_j * u_j) and ``v`` (d x d) holds the right singular vectors V.
    """
    d = a.shape[1]
    for p in range(d):
        for q in range(d):
            v[p, q] = 1.0 if p == q else 0.0
    if d < 2:
        return
    for _ in range(MAX_SWEEPS):
        rotated = False
        for p in range(d - 1):
            for q in range(p + 1, d):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(n):
                    ap = a[i, p]
                    aq = a[i, q]
                    alpha += ap * ap
                    beta += aq * aq
                    gamma += ap * aq
                if gamma == 0.0 or abs(gamma) <= _EPS * math.sqrt(alpha) * math.sqrt(beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if abs(zeta) > 1e150:
                    t = 0.5 / zeta
                else:
                    t = 1.0 / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                    if zeta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(n):
                    ap = a[i, p]
                    aq = a[i, q]
                    a[i, p] = c * ap - s * aq
                    a[i, q] = s * ap + c * aq
                for i in range(d):
                    vp = v[i, p]
                    vq = v[i, q]
                    v[i, p] = c * vp - s * vq
                    v[i, q] = s * vp + c * vq
        if not rotated:
            return


@njit(cache=True)
def _scale(w: float) -> float:
    return w if w > 0.0 else 1.0


@njit(cache=True)
def _fit(
    xw: np.ndarray,
    inputs_t: np.ndarray,
    outputs: np.ndarray,
    ni: np.ndarray,
    kk: int,
    angle: np.ndarray,
    fallback: bool,
    weights: np.ndarray,
    rcond: float,
    dmat: np.ndarray,
    amat: np.ndarray,
    vmat: np.ndarray,
    yc: np.ndarray,
    md: np.ndarray,
    my: np.ndarray,
    sig2: np.ndarray,
    y: np.ndarray,
    jac: np.ndarray,
) -> bool:
    """Fits the local linear model y = b + S D to the kk neighbours, D = input - x.

    Writes the value b into ``y`` and the slope S into ``jac``; keeps the centred-coordinate
    design ``dmat`` and the means ``md``, ``my`` for the fitted neighbour outputs. Returns
    True if the nearest-neighbour fallback fired (then y is the nearest output, S = 0).
    """
    d = xw.shape[0]
    m = outputs.shape[1]
    for o in range(m):
        y[o] = 0.0
        for j in range(d):
            jac[o, j] = 0.0
    if kk <= 0:
        return False
    for i in range(kk):
        r = ni[i]
        for j in range(d):
            diff = inputs_t[j, r] - xw[j]
            if angle[j]:
                diff = wrap_difference_scalar(diff)
            dmat[i, j] = diff
    if fallback:
        inside = True
        for j in range(d):
            lo = np.inf
            hi = -np.inf
            for i in range(kk):
                v = dmat[i, j]
                lo = min(lo, v)
                hi = max(hi, v)
            if not (lo < 0.0 and hi > 0.0):
                inside = False
                break
        if not inside:
            r = ni[0]
            for o in range(m):
                y[o] = outputs[r, o]
            return True
    for j in range(d):
        s = 0.0
        for i in range(kk):
            s += dmat[i, j]
        md[j] = s / kk
    for o in range(m):
        s = 0.0
        for i in range(kk):
            s += outputs[ni[i], o]
        my[o] = s / kk
    # The SVD works in the distance metric's units (columns scaled by the distance weights,
    # zero weights taken as 1), so that the rcond cut-off does not depend on the input units.
    for i in range(kk):
        for j in range(d):
            amat[i, j] = (dmat[i, j] - md[j]) * _scale(weights[j])
        r = ni[i]
        for o in range(m):
            yc[i, o] = outputs[r, o] - my[o]
    _jacobi_svd(amat, vmat, kk)
    # Minimum-norm slope: S^T = V diag(1/sigma^2) (A V)^T Yc over sigma > rcond*sigma_max.
    smax2 = 0.0
    for j in range(d):
        s2 = 0.0
        for i in range(kk):
            s2 += amat[i, j] * amat[i, j]
        sig2[j] = s2
        smax2 = max(smax2, s2)
    if smax2 > 0.0:
        cut2 = smax2 * (rcond * rcond)
        for j in range(d):
            s2 = sig2[j]
            if s2 <= cut2:
                continue
            inv_s2 = 1.0 / s2
            for o in range(m):
                c = 0.0
                for i in range(kk):
                    c += amat[i, j] * yc[i, o]
                c *= inv_s2
                for q in range(d):
                    jac[o, q] += c * vmat[q, j]
    for o in range(m):
        b = my[o]
        for j in range(d):
            jac[o, j] *= _scale(weights[j])  # back to the slope in the input's units
            b -= jac[o, j] * md[j]
        y[o] = b
    return False


#: Neighbours a cached list keeps beyond k, so that it stays exact when one of them moves.
CACHE_SPARE = 2


def list_size(k: int) -> int:
    """Length of a neighbour list (k, and the spare entries of a cached list)."""
    return k + CACHE_SPARE


#: The integer array ``meta``: a header, then the angle mask (d), the neighbour rows of the
#: last search (k + CACHE_SPARE), the cache entries (c of (list length, or -1 when empty;
#: k + CACHE_SPARE rows), from ``META_CACHE_AT``), the rows whose trace may be non-zero and
#: a flag per row whether it is one of them (N each, from ``META_LIVE_AT``) and the neighbour
#: index's integer part (``_index``, from ``META_IX_AT``; none for a brute-force memory).
#: Header: the number of stored samples, the last search's neighbour count and whether it
#: fell back to the nearest sample, the next cache entry to replace, then the fixed sizes and
#: settings (``META_USE_FALLBACK``: the ``nearest_fallback`` setting), the number of rows
#: listed as traced (``META_LIVE``), where the tree of the lowest scores starts and whether
#: it is built, then the index's: whether the memory has one (``META_SEARCH``),
#: the fill from which it is used, whether it is built; then whether the workspace holds
#: the search and fit of the last query, at ``views(...).qx``, on the present memory
#: (``META_QUERIED``: an update at that input reuses them); ``META_HEADER`` is the
#: header's length.
(
    META_FILL, META_COUNT, META_FELL_BACK, META_NEXT, META_ENTRIES, META_K, META_USE_FALLBACK,
    META_SCORE, META_D, META_M, META_N, META_CACHE_AT, META_LIVE, META_LIVE_AT, META_LOW_AT,
    META_LOW_BUILT, META_SEARCH, META_IX_FROM, META_IX_BUILT, META_IX_AT, META_QUERIED,
    META_HEADER,
) = range(22)  # fmt: skip

#: The float array ``ws`` holds the settings (distance weights (d), output bounds (m, m),
#: rcond, score smoothing), the memory (inputs transposed (d x N), outputs (N x m), scores
#: (N), traces (N)) and the scratch of one query (see ``views``).
_SETTINGS = 2  # rcond, score smoothing


def layout(d: int, m: int, k: int, n: int, c: int, index: bool = False) -> tuple[int, int]:
    """Lengths of ``ws`` and ``meta`` for d inputs, m outputs, k neighbours, memory n, c
    cache entries and, with ``index``, the neighbour index (``_index``)."""
    kc = list_size(k)
    settings = d + 2 * m + _SETTINGS
    memory = d * n + n * m + 2 * n
    scratch = 4 * d + kc + 2 * k * d + d * d + k * m + 2 * m + m * d + c * (d + kc) + n
    floats = settings + memory + scratch + (_ix.float_size(n, d) if index else 0)
    ints = META_HEADER + d + kc + c * (kc + 1) + sum(_listed_sizes(n))
    ints += _ix.int_size(n) if index else 0
    return floats, ints


def init_meta(
    meta: np.ndarray,
    d: int,
    m: int,
    k: int,
    n: int,
    c: int,
    robust: bool,
    score: int,
    index_from: int = -1,
    adapt: bool = False,
) -> None:
    """Writes the sizes and settings into a zeroed ``meta`` (all cache entries empty);
    ``index_from`` >= 0: the memory has a neighbour index (laid out by ``layout``), used
    from that fill on; ``adapt``: the index judges itself against brute force
    (``_index.judge``)."""
    kc = list_size(k)
    meta[META_ENTRIES] = c
    meta[META_K] = k
    meta[META_USE_FALLBACK] = robust
    meta[META_SCORE] = score
    meta[META_D] = d
    meta[META_M] = m
    meta[META_N] = n
    meta[META_CACHE_AT] = META_HEADER + d + kc
    meta[META_LIVE_AT] = meta[META_CACHE_AT] + c * (kc + 1)
    traced, lowest = _listed_sizes(n)
    meta[META_LOW_AT] = meta[META_LIVE_AT] + traced
    meta[META_IX_AT] = meta[META_LOW_AT] + lowest
    meta[meta[META_CACHE_AT] : meta[META_LIVE_AT] : kc + 1] = -1
    meta[META_SEARCH] = index_from >= 0
    meta[META_IX_FROM] = max(index_from, 0)
    if index_from >= 0:
        _ix.init(meta[meta[META_IX_AT] :], n, adapt)


def init_settings(
    ws: np.ndarray,
    meta: np.ndarray,
    weights: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    angle: np.ndarray,
    rcond: float,
    smoothing: float,
) -> None:
    """Writes the distance weights, output bounds, angle mask, rcond and score smoothing."""
    d, m = int(meta[META_D]), int(meta[META_M])
    ws[:d] = weights
    ws[d : d + m] = low
    ws[d + m : d + 2 * m] = high
    ws[d + 2 * m : d + 2 * m + _SETTINGS] = rcond, smoothing
    meta[META_HEADER : META_HEADER + d] = angle


Views = namedtuple(
    "Views",
    "weights low high rcond smoothing inputs_t outputs scores traces angle ni "
    "xw qx nd dmat amat vmat yc md my fx sl sig2 cache buf ixf ixi",
)


@njit(cache=True, inline="always")
def views(ws: np.ndarray, meta: np.ndarray) -> Views:
    """Splits ``ws`` and ``meta`` into named views (no copies).

    Settings: the distance weights (d), the output bounds low and high (m each), rcond and
    the score smoothing (floats). Memory: the inputs (d x N, one contiguous row per input),
    outputs (N x m), scores and traces (N). From ``meta``: the angle mask (d) and the
    neighbour rows ni (k + CACHE_SPARE). Scratch of one query: the wrapped query (d), the
    last query as it was given (d, ``META_QUERIED``), neighbour distances
    (k + CACHE_SPARE), the neighbours' centred inputs D (k x d), the SVD work matrix
    (k x d), V (d x d), the centred outputs (k x m), the means of D (d) and of
    the outputs (m), the model output (m), the slope (m x d), the squared singular values
    (d), the float part of the neighbour cache (c x (d + k + CACHE_SPARE): each entry's
    wrapped query, then its neighbour distances) and the distance buffer (N). The
    neighbour index: its float part (the rest of ``ws``) and its integer part (the rest of
    ``meta``), both empty for a brute-force memory.
    """
    d = meta[META_D]
    m = meta[META_M]
    n = meta[META_N]
    k = meta[META_K]
    c = meta[META_ENTRIES]
    kc = k + CACHE_SPARE
    o = 0
    weights = ws[o : o + d]
    o += d
    low = ws[o : o + m]
    o += m
    high = ws[o : o + m]
    o += m
    rcond = ws[o]
    smoothing = ws[o + 1]
    o += _SETTINGS
    inputs_t = ws[o : o + d * n].reshape((d, n))
    o += d * n
    outputs = ws[o : o + n * m].reshape((n, m))
    o += n * m
    scores = ws[o : o + n]
    o += n
    traces = ws[o : o + n]
    o += n
    xw = ws[o : o + d]
    o += d
    qx = ws[o : o + d]
    o += d
    nd = ws[o : o + kc]
    o += kc
    dmat = ws[o : o + k * d].reshape((k, d))
    o += k * d
    amat = ws[o : o + k * d].reshape((k, d))
    o += k * d
    vmat = ws[o : o + d * d].reshape((d, d))
    o += d * d
    yc = ws[o : o + k * m].reshape((k, m))
    o += k * m
    md = ws[o : o + d]
    o += d
    my = ws[o : o + m]
    o += m
    fx = ws[o : o + m]
    o += m
    sl = ws[o : o + m * d].reshape((m, d))
    o += m * d
    sig2 = ws[o : o + d]
    o += d
    cache = ws[o : o + c * (d + kc)].reshape((c, d + kc))
    o += c * (d + kc)
    buf = ws[o : o + n]
    o += n
    ixf = ws[o:]
    angle = meta[META_HEADER : META_HEADER + d]
    ni = meta[META_HEADER + d : META_HEADER + d + kc]
    ixi = meta[meta[META_IX_AT] :]
    return Views(
        weights, low, high, rcond, smoothing, inputs_t, outputs, scores, traces, angle, ni,
        xw, qx, nd, dmat, amat, vmat, yc, md, my, fx, sl, sig2, cache, buf, ixf, ixi,
    )  # fmt: skip


@njit(cache=True)
def _row_distance(a: np.ndarray, b: np.ndarray, weights: np.ndarray, angle: np.ndarray) -> float:
    """The weighted L1 distance of two wrapped inputs, bit for bit as ``_distances``."""
    dist = 0.0
    for j in range(a.shape[0]):
        t = abs(a[j] - b[j])
        if angle[j]:
            t = min(t, TWO_PI - t)
        if j == 0:
            dist = weights[j] * t
        else:
            dist += weights[j] * t
    return dist


@njit(cache=True)
def _cached_search(
    xw: np.ndarray,
    inputs_t: np.ndarray,
    fill: int,
    k: int,
    weights: np.ndarray,
    angle: np.ndarray,
    nd: np.ndarray,
    ni: np.ndarray,
    dist: np.ndarray,
    cache: np.ndarray,
    meta: np.ndarray,
    ixf: np.ndarray,
    ixi: np.ndarray,
) -> int:
    """``_nearest`` through the neighbour cache: an entry for exactly xw gives its neighbours.

    Each entry holds the L nearest rows of its query, sorted by (distance, row), with
    min(fill, k) <= L <= k + CACHE_SPARE; ``_repair_cache`` keeps that true as rows change,
    so a hit gives exactly what a fresh search would. A miss searches k + CACHE_SPARE
    neighbours and stores them over the oldest entry. Returns min(fill, k).
    """
    d = xw.shape[0]
    n_entries = meta[META_ENTRIES]
    kc = k + CACHE_SPARE
    for c in range(n_entries):
        base = meta[META_CACHE_AT] + c * (kc + 1)
        if meta[base] < 0:
            continue
        same = True
        for j in range(d):
            if cache[c, j] != xw[j]:
                same = False
                break
        if same:
            kk = min(fill, k)
            for i in range(kk):
                ni[i] = meta[base + 1 + i]
                nd[i] = cache[c, d + i]
            return kk
    wanted = kc if n_entries else k
    if meta[META_SEARCH]:  # (a brute-force memory calls _search itself: fewer arguments)
        length = _nearest(xw, inputs_t, fill, wanted, weights, angle, nd, ni, dist, meta,
                          ixf, ixi)  # fmt: skip
    else:
        length = _search(xw, inputs_t, fill, wanted, weights, angle, nd, ni, dist)
    if n_entries == 0:
        return length
    c = meta[META_NEXT]
    meta[META_NEXT] = (c + 1) % n_entries
    base = meta[META_CACHE_AT] + c * (kc + 1)
    meta[base] = length
    for j in range(d):
        cache[c, j] = xw[j]
    for i in range(length):
        meta[base + 1 + i] = ni[i]
        cache[c, d + i] = nd[i]
    return min(length, k)


@njit(cache=True)
def _repair_cache(
    xw: np.ndarray,
    pos: int,
    fill: int,
    k: int,
    weights: np.ndarray,
    angle: np.ndarray,
    cache: np.ndarray,
    meta: np.ndarray,
) -> None:
    """Keeps the cached neighbour lists exact after row ``pos`` took the input xw.

    A list of the L nearest rows is still the L nearest of the unchanged rows once ``pos``
    is taken out of it; (distance to xw, pos) then goes in if it sorts before the list's
    last entry (the last one dropping out of a full list). A list left with fewer than
    min(fill, k) entries is dropped. ``fill``: the number of rows after the insertion.
    """
    d = xw.shape[0]
    kc = k + CACHE_SPARE
    for c in range(meta[META_ENTRIES]):
        base = meta[META_CACHE_AT] + c * (kc + 1)
        length = meta[base]
        if length < 0:
            continue
        for i in range(length):
            if meta[base + 1 + i] == pos:
                for q in range(i, length - 1):
                    meta[base + 1 + q] = meta[base + 2 + q]
                    cache[c, d + q] = cache[c, d + q + 1]
                length -= 1
                break
        if length > 0:
            dv = _row_distance(cache[c, :d], xw, weights, angle)
            last_d = cache[c, d + length - 1]
            last_r = meta[base + length]
            if dv < last_d or (dv == last_d and pos < last_r):
                p = length
                if length == kc:
                    p -= 1
                else:
                    length += 1
                while p > 0:
                    prev_d = cache[c, d + p - 1]
                    prev_r = meta[base + p]
                    if not (prev_d > dv or (prev_d == dv and prev_r > pos)):
                        break
                    cache[c, d + p] = prev_d
                    meta[base + 1 + p] = prev_r
                    p -= 1
                cache[c, d + p] = dv
                meta[base + 1 + p] = pos
        meta[base] = length if length >= min(fill, k) else -1


@njit(cache=True)
def _search_and_fit(v: Views, meta: np.ndarray) -> None:
    """The neighbours and local fit of the prepared query ``v.xw``, kept in the workspace.

    The value goes into the workspace's model output, the slope into its slope, and the
    neighbour count and the fallback flag into ``meta``: what ``llr_update`` reuses.
    """
    kk = _cached_search(
        v.xw, v.inputs_t, meta[META_FILL], meta[META_K], v.weights, v.angle, v.nd, v.ni,
        v.buf, v.cache, meta, v.ixf, v.ixi,
    )  # fmt: skip
    fb = _fit(
        v.xw, v.inputs_t, v.outputs, v.ni, kk, v.angle, meta[META_USE_FALLBACK] != 0, v.weights,
        v.rcond, v.dmat, v.amat, v.vmat, v.yc, v.md, v.my, v.sig2, v.fx, v.sl,
    )  # fmt: skip
    meta[META_COUNT] = kk
    meta[META_FELL_BACK] = fb


@njit(cache=True, inline="always")
def _queried(x: np.ndarray, qx: np.ndarray, meta: np.ndarray) -> None:
    """Notes x (as given) as the query whose search and fit the workspace holds."""
    qx[:] = x
    meta[META_QUERIED] = 1


@njit(cache=True, inline="always")
def _reusable(x: np.ndarray, qx: np.ndarray, meta: np.ndarray) -> bool:
    """Whether the workspace holds the search and fit of a query at exactly x (as given, so
    -0.0 matches 0.0) on the present memory."""
    if not meta[META_QUERIED]:
        return False
    for j in range(x.shape[0]):
        if x[j] != qx[j]:
            return False
    return True


@njit(cache=True)
def llr_query(
    x: np.ndarray, ws: np.ndarray, meta: np.ndarray, y: np.ndarray, jac: np.ndarray
) -> int:
    """Value ``y`` and Jacobian ``jac`` of the LLR (``ws``, ``meta``) at x; returns a status.

    The neighbours, the fit and (in ``meta``) their count and the fallback flag stay in the
    workspace, where ``llr_update`` can reuse them for the same x on an unchanged memory.
    """
    v = views(ws, meta)
    if not _prepare_query(x, v.angle, v.xw):
        meta[META_QUERIED] = 0
        return BAD_INPUT
    _search_and_fit(v, meta)
    _queried(x, v.qx, meta)
    y[:] = v.fx
    jac[:, :] = v.sl
    return OK


@njit(cache=True)
def llr_predict(
    xs: np.ndarray, ws: np.ndarray, meta: np.ndarray, out: np.ndarray, jacs: np.ndarray
) -> int:
    """Values at each row of xs into ``out`` (n x m) and, if ``jacs`` has n rows (not 0),
    their Jacobians into ``jacs`` (n x m x d); returns a status code.

    The workspace and ``meta`` keep the last row's neighbours and fit (as ``llr_query``).
    """
    v = views(ws, meta)
    with_jacobians = jacs.shape[0] > 0
    for r in range(xs.shape[0]):
        for j in range(xs.shape[1]):
            if not math.isfinite(xs[r, j]):
                meta[META_QUERIED] = 0
                return BAD_INPUT
    for r in range(xs.shape[0]):
        _prepare_query(xs[r], v.angle, v.xw)
        _search_and_fit(v, meta)
        out[r] = v.fx
        if with_jacobians:
            jacs[r] = v.sl
    if xs.shape[0]:
        _queried(xs[-1], v.qx, meta)
    return OK


@njit(cache=True, inline="always")
def _lower(scores: np.ndarray, a: int, b: int) -> int:
    """Of rows a and b (-1: none), the one of the smaller score, the lower row on ties."""
    if a < 0:
        return b
    if b < 0:
        return a
    sa, sb = scores[a], scores[b]
    return a if sa < sb or (sa == sb and a < b) else b


@njit(cache=True)
def _build_lowest(scores: np.ndarray, low: np.ndarray) -> None:
    """The tree of the lowest scores: leaf P + r is row r (-1 past the memory), each node the
    lower of its two children (``_lower``), so ``low[1]`` is ``_lowest_score_row``'s row."""
    leaves = low.shape[0] // 2
    n = scores.shape[0]
    for i in range(leaves):
        low[leaves + i] = i if i < n else -1
    for node in range(leaves - 1, 0, -1):
        low[node] = _lower(scores, low[2 * node], low[2 * node + 1])


@njit(cache=True, inline="always")
def _score_changed(scores: np.ndarray, low: np.ndarray, r: int) -> None:
    """Repairs the tree of the lowest scores on the path of row r, whose score changed."""
    node = (low.shape[0] // 2 + r) >> 1
    while node >= 1:
        low[node] = _lower(scores, low[2 * node], low[2 * node + 1])
        node >>= 1


@njit(cache=True)
def _lowest_score_row(scores: np.ndarray) -> int:
    """The row of the smallest score, the lowest row on ties (scores are finite: a NaN,
    which only a diverged run could make, may be passed over differently from ``np.argmin``).

    Blocks of 8: a branch-free minimum per block, and a search inside a block only when it
    beats the best so far (about 5x faster than one compare-and-branch per row).
    """
    n = scores.shape[0]
    best = scores[0]
    pos = 0
    i = 0
    while i + 8 <= n:
        m = scores[i]
        for j in range(1, 8):
            v = scores[i + j]
            m = v if v < m else m
        if m < best:
            for j in range(8):
                if scores[i + j] == m:
                    pos = i + j
                    break
            best = m
        i += 8
    while i < n:
        if scores[i] < best:
            best = scores[i]
            pos = i
        i += 1
    return pos


@njit(cache=True)
def llr_adjust(
    x: np.ndarray, error: np.ndarray, ws: np.ndarray, meta: np.ndarray, learning_rate: float
) -> int:
    """A step of the stored outputs without a sample (``LLR.adjust``); returns a status.

    The neighbours of x (the nearest only after a fallback) move by learning_rate * error,
    clipped to [low, high]; nothing is inserted and no trace or score changes. The search
    of the last query is reused when it was at this x on the present memory.
    """
    v = views(ws, meta)
    outputs, low, high, ni = v.outputs, v.low, v.high, v.ni
    m = outputs.shape[1]
    for o in range(m):
        if not math.isfinite(error[o]):
            return BAD_ERROR
    if not _reusable(x, v.qx, meta):
        if not _prepare_query(x, v.angle, v.xw):
            meta[META_QUERIED] = 0
            return BAD_INPUT
        _search_and_fit(v, meta)
    meta[META_QUERIED] = 0  # the outputs change: the fit held for x is no longer theirs
    kk = meta[META_COUNT]
    if meta[META_FELL_BACK]:
        kk = min(kk, 1)
    for i in range(kk):
        r = ni[i]
        for o in range(m):
            outputs[r, o] = min(max(outputs[r, o] + learning_rate * error[o], low[o]), high[o])
    return OK


@njit(cache=True)
def llr_update(
    x: np.ndarray,
    error: np.ndarray,
    target: np.ndarray,
    ws: np.ndarray,
    meta: np.ndarray,
    learning_rate: float,
    trace_decay: float,
    towards: bool,
) -> int:
    """One LLR learning step (as the authors' code); returns a status code.

    When the last query was at this x on the present memory (``META_QUERIED``), its
    neighbours and fit, still in the workspace and ``meta``, are used instead of a new
    search.  ``towards``: the error is target - f(x), f(x) from this step's fit
    (``error`` is unused).

    Decays the traces, queries x, sets the neighbours' traces to 1, smooths the neighbours
    (outputs <- fitted values, scores <- smoothed distance or residual), inserts (x, target)
    into the next free row or over the lowest-score row, adds learning_rate * error * trace
    to every stored output and clips the outputs to [low, high].
    """
    v = views(ws, meta)
    inputs_t, outputs, scores, traces = v.inputs_t, v.outputs, v.scores, v.traces
    xw, nd, dmat, md, my, fx, sl, ni = v.xw, v.nd, v.dmat, v.md, v.my, v.fx, v.sl, v.ni
    low, high, weights, angle = v.low, v.high, v.weights, v.angle
    score_mode = meta[META_SCORE]
    k = meta[META_K]
    n_mem = inputs_t.shape[1]
    d = inputs_t.shape[0]
    m = outputs.shape[1]
    reuse = _reusable(x, v.qx, meta)
    meta[META_QUERIED] = 0  # the memory changes (or the step fails): no reuse after this
    if not _prepare_query(x, angle, xw):
        return BAD_INPUT
    for o in range(m):
        if not (towards or math.isfinite(error[o])):
            return BAD_ERROR
        if not math.isfinite(target[o]):
            return BAD_TARGET
    fill = meta[META_FILL]
    # Every row whose trace is not 0 is listed in ``live`` (the neighbours and the new
    # samples since the traces were last reset): the trace steps go over those rows only.
    # Another row's trace is exactly 0, which the trace decay keeps at 0 and the step below
    # would add as c * 0 (a change of a zero output's sign at most), and its output lies
    # within the bounds already (clipped when it was last listed, or when it was loaded).
    live_at = meta[META_LIVE_AT]
    keep = n_mem >= LIST_FROM  # a small memory keeps no list (its arrays are empty)
    live = meta[live_at : live_at + n_mem] if keep else meta[live_at:live_at]
    listed = meta[live_at + n_mem : live_at + 2 * n_mem] if keep else meta[live_at:live_at]
    low_at = meta[META_LOW_AT]
    lowest = meta[low_at : meta[META_IX_AT]]  # the tree of the lowest scores (empty: none)
    lowest_built = keep and meta[META_LOW_BUILT] != 0
    # Where most rows are listed, a plain pass over the memory is faster than the list's.
    dense = not keep or DENSE_SHARE * meta[META_LIVE] > fill
    # 1. Decay the traces.
    if trace_decay == 0.0 and not keep:
        traces[:fill] = 0.0
    elif trace_decay == 0.0:
        for a in range(meta[META_LIVE]):
            traces[live[a]] = 0.0
            listed[live[a]] = 0
        meta[META_LIVE] = 0
    elif trace_decay != 1.0 and dense:
        for i in range(fill):
            traces[i] *= trace_decay
    elif trace_decay != 1.0:
        for a in range(meta[META_LIVE]):
            traces[live[a]] *= trace_decay
    # 2. Query: neighbours, fitted neighbour outputs, model output.
    if not reuse:
        _search_and_fit(v, meta)
    kk = meta[META_COUNT]
    fb = meta[META_FELL_BACK] != 0
    if fb:
        kk = 1
    # 3.-4. Replacing traces and smoothing of the neighbours.
    w_old = v.smoothing
    w_new = 1.0 - v.smoothing
    dsum = 0.0
    count = meta[META_LIVE]
    for i in range(kk):
        r = ni[i]
        traces[r] = 1.0
        if keep and not listed[r]:
            listed[r] = 1
            live[count] = r
            count += 1
        dsum += nd[i]
        if fb:
            s_i = nd[i] if score_mode == SCORE_DISTANCE else 0.0
        else:
            res2 = 0.0
            for o in range(m):
                yhat = my[o]
                for j in range(d):
                    yhat += sl[o, j] * (dmat[i, j] - md[j])
                e = outputs[r, o] - yhat
                res2 += e * e
                outputs[r, o] = yhat
            s_i = nd[i] if score_mode == SCORE_DISTANCE else res2
        scores[r] = w_old * scores[r] + w_new * s_i
        if lowest_built:
            _score_changed(scores, lowest, r)
    # 5. Insertion of (x, target).
    if score_mode == SCORE_DISTANCE:
        if kk > 0:
            new_score = dsum / kk
        else:
            s = 0.0
            for j in range(d):
                s += xw[j] * xw[j]
            new_score = math.sqrt(s)
    else:
        new_score = 0.0
        for o in range(m):
            e = fx[o] - target[o]
            new_score += e * e
    if fill < n_mem:
        pos = fill
        fill += 1
        meta[META_FILL] = fill
    elif keep:  # the tree of the lowest scores, built when the memory is first full
        if not lowest_built:
            _build_lowest(scores, lowest)
            meta[META_LOW_BUILT] = 1
            lowest_built = True
        pos = lowest[1]
    else:
        pos = _lowest_score_row(scores)
    for j in range(d):
        inputs_t[j, pos] = xw[j]
    for o in range(m):
        outputs[pos, o] = target[o]
    scores[pos] = new_score
    if lowest_built:
        _score_changed(scores, lowest, pos)
    traces[pos] = 1.0
    if keep and not listed[pos]:
        listed[pos] = 1
        live[count] = pos
        count += 1
    meta[META_LIVE] = count
    _repair_cache(xw, pos, fill, k, weights, angle, v.cache, meta)
    # the built index takes the row's new input in, or is built again where it has no room
    if meta[META_IX_BUILT] and not _ix.note_change(pos, xw, v.ixi, v.ixf, n_mem):
        _ix.build(inputs_t, fill, weights, v.ixi, v.ixf)
    # 6.-7. Eligibility-trace step on every stored output, then clipping (branch-free loops).
    if trace_decay == 0.0:
        # Only the neighbours and the new row have non-zero traces (all 1), and every other
        # stored output was clipped by an earlier update: touch just those rows.
        for o in range(m):
            c = learning_rate * (target[o] - fx[o] if towards else error[o])
            lo = low[o]
            hi = high[o]
            for i in range(kk + 1):
                r = pos if i == kk else ni[i]
                if i < kk and r == pos:
                    continue  # the replaced row is the new sample
                outputs[r, o] = min(max(outputs[r, o] + c, lo), hi)
        return OK
    for o in range(m):
        c = learning_rate * (target[o] - fx[o] if towards else error[o])
        lo = low[o]
        hi = high[o]
        if c != 0.0 and dense:
            for i in range(fill):
                outputs[i, o] = min(max(outputs[i, o] + c * traces[i], lo), hi)
        elif c != 0.0:
            for a in range(count):
                i = live[a]
                outputs[i, o] = min(max(outputs[i, o] + c * traces[i], lo), hi)
        elif (lo > -np.inf or hi < np.inf) and dense:
            for i in range(fill):
                outputs[i, o] = min(max(outputs[i, o], lo), hi)
        elif lo > -np.inf or hi < np.inf:
            for a in range(count):
                i = live[a]
                outputs[i, o] = min(max(outputs[i, o], lo), hi)
    return OK
