"""An exact neighbour index of the LLR memory: a k-d tree, rebuilt now and then, beside a
brute-force scan of the rows changed since its build.

The LLR's neighbours are the k nearest rows by the weighted L1 distance
``sum_j w_j t_j`` (t_j = |x_j - input_j|, for an angle min(t_j, 2 pi - t_j)), sorted by
(distance, row): what ``_kernels._search`` finds by brute force.  This index finds exactly
the same rows in the same order, so a result of the package never depends on the search:

* The tree: built over the rows present at its build (``build``), each node the rows of a
  range of the permutation ``perm`` and their bounding box; a node splits at the median of
  the input on which its box is widest in the metric (w_j times the box's width), leaves
  hold at most ``LEAF_SIZE`` rows.
* The rows changed since the build -- appended, or replaced by the memory's replacement
  rule -- are marked ``stale`` and listed in ``extra``: a search scans them by brute force
  and skips them in the tree.  ``EXTRA_FACTOR`` sqrt(N) of them trigger a rebuild.
* A box's lower bound: sum_j w_j g_j, g_j the gap between the query and the box's interval
  of input j (on an angle, the shorter way round the circle, the box being an interval of
  [-pi, pi)).  Each g_j is computed with the operations that give t_j, on the interval's
  end nearer the query, and floating-point subtraction, multiplication by w_j >= 0 and
  addition are monotonic, so the bound is never above the distance computed for any row in
  the box.  A node is skipped only when its bound is strictly above the k-th distance found
  so far, so a row tied with the k-th, which may precede it by its lower index, is seen.
* Rows are taken in any order and kept sorted by (distance, row), as the brute-force
  insertion sort keeps them, so ties go to the lower row as there.

Memory layout: the integer part lives in the LLR's ``meta`` array from ``META_IX_AT``
(``int_size``): per node its range start and end and its children (-1 for a leaf), then
``perm`` (N), ``stale`` (N), ``extra`` (the rebuild limit) and the traversal stack; the float
part in ``ws`` (``float_size``): per node its box, low and high per input.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mlac.angles import TWO_PI

#: Most rows of a leaf.
LEAF_SIZE = 16
#: The tree is rebuilt when this many times sqrt(N) rows changed since its build.
EXTRA_FACTOR = 4.0


def nodes_for(n: int) -> int:
    """Most nodes of a tree over n rows (halving ranges down to ``LEAF_SIZE`` rows)."""
    leaves = max(1, -(-n // LEAF_SIZE))
    return 4 * leaves


def extra_limit(n: int) -> int:
    """Rows changed since the build that trigger a rebuild, for a memory of n rows."""
    return max(32, int(EXTRA_FACTOR * math.sqrt(n)))


def int_size(n: int) -> int:
    """Length of the index's part of ``meta`` for a memory of n rows."""
    nodes = nodes_for(n)
    return 4 * nodes + 2 * n + extra_limit(n) + 2 * nodes


def float_size(n: int, d: int) -> int:
    """Length of the index's part of ``ws`` for a memory of n rows of d inputs."""
    return nodes_for(n) * 2 * d


@njit(cache=True, inline="always")
def _parts(ixi: np.ndarray, ixf: np.ndarray, n: int, d: int):
    nodes = ixf.shape[0] // (2 * d)
    limit = (ixi.shape[0] - 4 * nodes - 2 * n - 2 * nodes)
    o = 0
    tree = ixi[o : o + 4 * nodes].reshape((nodes, 4))  # start, end, left, right
    o += 4 * nodes
    perm = ixi[o : o + n]
    o += n
    stale = ixi[o : o + n]
    o += n
    extra = ixi[o : o + limit]
    o += limit
    stack = ixi[o : o + 2 * nodes]
    boxes = ixf.reshape((nodes, 2 * d))  # low (d), then high (d)
    return tree, perm, stale, extra, stack, boxes


@njit(cache=True)
def _select_in_place(perm: np.ndarray, s: int, e: int, nth: int, col: np.ndarray) -> None:
    """Reorders perm[s:e] so that perm[nth] has the nth smallest key col[perm[.]] of the range,
    none after it smaller and none before it larger (Hoare's quickselect)."""
    lo, hi = s, e - 1
    while lo < hi:
        mid = (lo + hi) // 2
        # the median of three as the pivot
        a, b, c = col[perm[lo]], col[perm[mid]], col[perm[hi]]
        if (a <= b <= c) or (c <= b <= a):
            pivot = b
        elif (b <= a <= c) or (c <= a <= b):
            pivot = a
        else:
            pivot = c
        i, j = lo, hi
        while i <= j:
            while col[perm[i]] < pivot:
                i += 1
            while col[perm[j]] > pivot:
                j -= 1
            if i <= j:
                t = perm[i]
                perm[i] = perm[j]
                perm[j] = t
                i += 1
                j -= 1
        if nth <= j:
            hi = j
        elif nth >= i:
            lo = i
        else:
            return


@njit(cache=True)
def build(
    inputs_t: np.ndarray, fill: int, weights: np.ndarray, ixi: np.ndarray, ixf: np.ndarray
) -> int:
    """Builds the tree over rows 0..fill-1 and empties the list of changed rows; returns the
    number of nodes."""
    d, n = inputs_t.shape
    tree, perm, stale, _, stack, boxes = _parts(ixi, ixf, n, d)
    for r in range(fill):
        perm[r] = r
    stale[:] = 0
    if fill == 0:
        return 0
    count = 1
    tree[0, 0] = 0
    tree[0, 1] = fill
    top = 0
    stack[0] = 0
    while top >= 0:
        node = stack[top]
        top -= 1
        s, e = tree[node, 0], tree[node, 1]
        widest, axis = -1.0, 0
        for j in range(d):
            col = inputs_t[j]
            lo, hi = np.inf, -np.inf
            for i in range(s, e):
                v = col[perm[i]]
                lo = min(lo, v)
                hi = max(hi, v)
            boxes[node, j] = lo
            boxes[node, d + j] = hi
            spread = weights[j] * (hi - lo)
            if spread > widest:
                widest, axis = spread, j
        if e - s <= LEAF_SIZE or widest <= 0.0:
            tree[node, 2] = -1
            tree[node, 3] = -1
            continue
        mid = (s + e) // 2
        _select_in_place(perm, s, e, mid, inputs_t[axis])
        left, right = count, count + 1
        count += 2
        tree[left, 0], tree[left, 1] = s, mid
        tree[right, 0], tree[right, 1] = mid, e
        tree[node, 2], tree[node, 3] = left, right
        stack[top + 1] = left
        stack[top + 2] = right
        top += 2
    return count


@njit(cache=True, inline="always")
def _column_distance(
    xw: np.ndarray, inputs_t: np.ndarray, r: int, weights: np.ndarray, angle: np.ndarray
) -> float:
    """The weighted L1 distance of row r to xw, bit for bit as ``_kernels._distances``."""
    dist = 0.0
    for j in range(xw.shape[0]):
        t = abs(xw[j] - inputs_t[j, r])
        if angle[j]:
            t = min(t, TWO_PI - t)
        if j == 0:
            dist = weights[j] * t
        else:
            dist += weights[j] * t
    return dist


@njit(cache=True, inline="always")
def _bound(
    xw: np.ndarray, boxes: np.ndarray, node: int, weights: np.ndarray, angle: np.ndarray
) -> float:
    """A lower bound of the distance of xw to every row in the node's box (module docstring)."""
    d = xw.shape[0]
    bound = 0.0
    for j in range(d):
        q = xw[j]
        lo = boxes[node, j]
        hi = boxes[node, d + j]
        if q < lo:
            g = abs(q - lo)
            if angle[j]:
                g = min(g, TWO_PI - abs(q - hi))
        elif q > hi:
            g = abs(q - hi)
            if angle[j]:
                g = min(g, TWO_PI - abs(q - lo))
        else:
            g = 0.0
        if j == 0:
            bound = weights[j] * g
        else:
            bound += weights[j] * g
    return bound


@njit(cache=True, inline="always")
def _offer(dv: float, r: int, kk: int, cnt: int, nd: np.ndarray, ni: np.ndarray) -> int:
    """Inserts (dv, r) into the sorted (distance, row) list of ``cnt`` entries if it is among
    the kk smallest; returns the new count."""
    if cnt == kk:
        last_d = nd[kk - 1]
        if dv > last_d or (dv == last_d and r > ni[kk - 1]):
            return cnt
        p = kk - 1
    else:
        p = cnt
        cnt += 1
    while p > 0 and (nd[p - 1] > dv or (nd[p - 1] == dv and ni[p - 1] > r)):
        nd[p] = nd[p - 1]
        ni[p] = ni[p - 1]
        p -= 1
    nd[p] = dv
    ni[p] = r
    return cnt


@njit(cache=True)
def search(
    xw: np.ndarray,
    inputs_t: np.ndarray,
    fill: int,
    k: int,
    weights: np.ndarray,
    angle: np.ndarray,
    nd: np.ndarray,
    ni: np.ndarray,
    n_extra: int,
    ixi: np.ndarray,
    ixf: np.ndarray,
) -> int:
    """The min(fill, k) nearest rows of xw, sorted by (distance, row), into ``nd`` and
    ``ni``: exactly ``_kernels._search``'s result.  Returns their number."""
    d, n = inputs_t.shape
    tree, perm, stale, extra, stack, boxes = _parts(ixi, ixf, n, d)
    kk = min(fill, k)
    if kk <= 0:
        return 0
    cnt = 0
    for i in range(n_extra):
        r = extra[i]
        cnt = _offer(_column_distance(xw, inputs_t, r, weights, angle), r, kk, cnt, nd, ni)
    top = 0
    stack[0] = 0
    while top >= 0:
        node = stack[top]
        top -= 1
        if cnt == kk and _bound(xw, boxes, node, weights, angle) > nd[kk - 1]:
            continue
        left = tree[node, 2]
        if left < 0:
            for i in range(tree[node, 0], tree[node, 1]):
                r = perm[i]
                if stale[r]:
                    continue
                dv = _column_distance(xw, inputs_t, r, weights, angle)
                if cnt < kk or dv <= nd[kk - 1]:
                    cnt = _offer(dv, r, kk, cnt, nd, ni)
            continue
        right = tree[node, 3]
        near, far = left, right
        if _bound(xw, boxes, right, weights, angle) < _bound(xw, boxes, left, weights, angle):
            near, far = right, left
        stack[top + 1] = far
        stack[top + 2] = near
        top += 2
    return cnt


@njit(cache=True)
def note_change(r: int, n_extra: int, ixi: np.ndarray, ixf: np.ndarray, n: int, d: int) -> int:
    """Row r took a new input (appended or replaced): it joins the rows scanned by brute
    force, and leaves the tree's search.  Returns the new number of such rows."""
    _, _, stale, extra, _, _ = _parts(ixi, ixf, n, d)
    if stale[r]:
        return n_extra
    stale[r] = 1
    extra[n_extra] = r
    return n_extra + 1
