"""An exact neighbour index of the LLR memory: a k-d tree whose leaves have room to spare,
and a brute-force scan of the rows that did not fit.

The LLR's neighbours are the k nearest rows by the weighted L1 distance
``sum_j w_j t_j`` (t_j = |x_j - input_j|, for an angle min(t_j, 2 pi - t_j)), sorted by
(distance, row): what ``_kernels._search`` finds by brute force.  This index finds exactly
the same rows in the same order, so a result of the package never depends on the search:

* The tree (``build``): the rows split at the median of the input on which their box is
  widest in the metric (w_j times its width), down to leaves of at most ``LEAF_SIZE``
  rows.  Each leaf has ``LEAF_SLOTS`` slots, a copy of its rows' inputs packed at their
  start in contiguous memory, so a leaf is scanned in one pass; each node keeps the box of
  every input it ever held (boxes only grow), so a box bounds every row below it.
* A row that takes a new input (appended, or replaced by the memory's replacement rule,
  ``note_change``) leaves its slot, and goes down the tree by its split planes into the
  leaf where it belongs, growing the boxes on the way; where that leaf has no free slot,
  it joins ``extra``, a contiguous list scanned by brute force.  A full ``extra``
  (``EXTRA_FACTOR`` sqrt(N) rows) rebuilds the tree.
* A box's lower bound: sum_j w_j g_j, g_j the gap between the query and the box's interval
  of input j (on an angle, the shorter way round the circle, the box being an interval of
  [-pi, pi)).  Each g_j is computed with the operations that give t_j, on the interval's
  end nearer the query, and floating-point subtraction, multiplication by w_j >= 0 and
  addition are monotonic, so the bound is never above the distance computed for any row in
  the box.  A node is skipped only when its bound is strictly above the k-th distance found
  so far, so a row tied with the k-th, which may precede it by its lower index, is seen.
* Rows are taken in any order and kept sorted by (distance, row), as the brute-force
  insertion sort keeps them, so ties go to the lower row as there.

Memory layout (``_parts``): the integer part lives in the LLR's ``meta`` array from
``META_IX_AT`` (``int_size``), the float part at the end of its ``ws`` (``float_size``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mlac.angles import TWO_PI

#: Most rows of a leaf at a build, and the slots of a leaf (rows a leaf can take after it).
LEAF_SIZE = 16
LEAF_SLOTS = 24
#: ``search = "auto"``: a memory gets an index once it holds ``AUTO_FROM`` rows (below,
#: brute force wins at any dimension, and an update's insertion into the index costs more
#: than its search saves: ``docs/speed.md``); from then on the index judges itself (``judge``).
AUTO_FROM = 4000
#: ``judge``: after every ``JUDGE_WINDOW`` searches by the index, the index loses when its
#: searches looked at more than fill / ``SCAN_COST`` rows each on average -- a row scanned by
#: the index (the tree's descent, the pruned distance, the sorted insertion) costs about as
#: much as ``SCAN_COST`` rows of the brute-force scan (measured over 2-8 inputs, uniform and
#: trajectory-like memories of 4000-64,000 rows: ``docs/speed.md``).  A loss gives brute
#: force the next ``SPELL_FIRST`` searches, doubling up to ``SPELL_MOST`` while the index
#: keeps losing; from a spell of ``DROP_FROM`` searches the index is also dropped (no upkeep
#: at insertions) and built again for its next trial.
JUDGE_WINDOW, SCAN_COST = 32, 32
SPELL_FIRST, SPELL_MOST, DROP_FROM = 256, 16384, 2048


#: The tree is rebuilt when this many times sqrt(N) rows wait in ``extra``.
EXTRA_FACTOR = 2.0

#: The index's integer header: its capacity (most nodes, the length of ``extra``), the
#: nodes and leaves of the tree built, the rows waiting in ``extra``; the rows the searches
#: looked at (their distances computed) and the searches since the last judgement; whether
#: the index judges itself (``search = "auto"``), the length of the present brute-force
#: spell and the searches left in it (``judge``).
(
    IX_NODES_MAX, IX_LIMIT, IX_NODES, IX_LEAVES, IX_EXTRA, IX_SCANNED, IX_SEARCHES, IX_ADAPT,
    IX_SPELL, IX_BRUTE_LEFT, IX_HEADER,
) = range(11)  # fmt: skip


def leaves_for(n: int) -> int:
    """Most leaves of a tree over n rows: halving ranges of more than ``LEAF_SIZE`` rows
    leaves at least LEAF_SIZE / 2 in each."""
    return 2 * (-(-max(n, 1) // LEAF_SIZE)) + 1


def extra_limit(n: int) -> int:
    """The length of ``extra`` for a memory of n rows: the rows that trigger a rebuild."""
    return max(32, int(EXTRA_FACTOR * math.sqrt(n)))


def _sizes(n: int) -> tuple[int, int, int]:
    """Most nodes, slots and the length of ``extra`` of an index over n rows."""
    leaves = leaves_for(n)
    return 2 * leaves, leaves * LEAF_SLOTS, extra_limit(n)


def int_size(n: int) -> int:
    """Length of the index's part of ``meta`` for a memory of n rows."""
    nodes, slots, limit = _sizes(n)
    # header; per node left, right, axis, first slot; per leaf its rows; slot -> row;
    # row -> slot; row -> place in extra (+1); extra's rows; the build's rows; the stack
    return IX_HEADER + 4 * nodes + nodes // 2 + slots + 2 * n + limit + n + nodes


def float_size(n: int, d: int) -> int:
    """Length of the index's part of ``ws`` for a memory of n rows of d inputs."""
    nodes, slots, limit = _sizes(n)
    # per node its box and split value; the slots' inputs; extra's inputs; the build's
    # inputs; the stack's bounds
    return nodes * (2 * d + 1) + slots * d + limit * d + n * d + nodes


def init(ixi: np.ndarray, n: int, adapt: bool = False) -> None:
    """Writes the capacity into a zeroed integer part (no tree built); ``adapt``: the
    index judges itself against brute force (``judge``)."""
    nodes, _, limit = _sizes(n)
    ixi[IX_NODES_MAX] = nodes
    ixi[IX_LIMIT] = limit
    ixi[IX_ADAPT] = adapt


def forget(ixi: np.ndarray) -> None:
    """Clears the judgement (the memory's inputs changed outside the index's upkeep)."""
    ixi[IX_SCANNED] = ixi[IX_SEARCHES] = 0
    ixi[IX_SPELL] = ixi[IX_BRUTE_LEFT] = 0


@njit(cache=True)
def judge(ixi: np.ndarray, fill: int) -> bool:
    """After ``JUDGE_WINDOW`` searches by a self-judging index: whether its searches cost
    more than a brute-force scan of the fill rows (``SCAN_COST``); if so, the next searches
    go to brute force for a spell (``IX_BRUTE_LEFT``), twice the last one's while the index
    keeps losing.  Returns whether to drop the index for the spell (a long one).  The
    judgement counts rows, never times them, so the searches a run makes are a function of
    its data -- and the rows found never depend on them."""
    if not ixi[IX_ADAPT] or ixi[IX_SEARCHES] < JUDGE_WINDOW:
        return False
    loses = ixi[IX_SCANNED] * SCAN_COST > fill * ixi[IX_SEARCHES]
    ixi[IX_SCANNED] = 0
    ixi[IX_SEARCHES] = 0
    if not loses:
        ixi[IX_SPELL] = 0
        return False
    spell = min(2 * ixi[IX_SPELL], SPELL_MOST) if ixi[IX_SPELL] else SPELL_FIRST
    ixi[IX_SPELL] = spell
    ixi[IX_BRUTE_LEFT] = spell
    return spell >= DROP_FROM


@njit(cache=True, inline="always")
def _parts(ixi: np.ndarray, ixf: np.ndarray, n: int, d: int):
    """The index's arrays (``int_size``, ``float_size``)."""
    nodes = ixi[IX_NODES_MAX]
    limit = ixi[IX_LIMIT]
    slots = (nodes // 2) * LEAF_SLOTS
    o = IX_HEADER
    tree = ixi[o : o + 4 * nodes].reshape((nodes, 4))  # left, right, axis, first slot
    o += 4 * nodes
    counts = ixi[o : o + nodes // 2]  # per leaf (first slot // LEAF_SLOTS): rows in its slots
    o += nodes // 2
    slot_row = ixi[o : o + slots]
    o += slots
    where = ixi[o : o + n]
    o += n
    listed = ixi[o : o + n]
    o += n
    extra = ixi[o : o + limit]
    o += limit
    order = ixi[o : o + n]
    o += n
    stack = ixi[o : o + nodes]
    f = 0
    boxes = ixf[f : f + nodes * 2 * d].reshape((nodes, 2 * d))  # low (d), then high (d)
    f += nodes * 2 * d
    splits = ixf[f : f + nodes]
    f += nodes
    points = ixf[f : f + slots * d].reshape((slots, d))
    f += slots * d
    extra_points = ixf[f : f + limit * d].reshape((limit, d))
    f += limit * d
    work = ixf[f : f + n * d].reshape((n, d))
    f += n * d
    bounds = ixf[f : f + nodes]
    return (tree, counts, slot_row, where, listed, extra, order, stack, boxes, splits, points,
            extra_points, work, bounds)  # fmt: skip


@njit(cache=True)
def _select(order: np.ndarray, work: np.ndarray, s: int, e: int, nth: int, axis: int) -> None:
    """Reorders the build's rows s..e-1 (``order``, with their inputs in ``work``) so that
    position nth holds the nth smallest input ``axis`` of the range, none after it smaller
    and none before it larger (Hoare's quickselect on contiguous rows)."""
    d = work.shape[1]
    lo, hi = s, e - 1
    while lo < hi:
        mid = (lo + hi) // 2
        a, b, c = work[lo, axis], work[mid, axis], work[hi, axis]
        if (a <= b <= c) or (c <= b <= a):  # the median of three as the pivot
            pivot = b
        elif (b <= a <= c) or (c <= a <= b):
            pivot = a
        else:
            pivot = c
        i, j = lo, hi
        while i <= j:
            while work[i, axis] < pivot:
                i += 1
            while work[j, axis] > pivot:
                j -= 1
            if i <= j:
                t = order[i]
                order[i] = order[j]
                order[j] = t
                for q in range(d):
                    v = work[i, q]
                    work[i, q] = work[j, q]
                    work[j, q] = v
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
) -> None:
    """Builds the tree over rows 0..fill-1 (their present inputs) and empties ``extra``."""
    d, n = inputs_t.shape
    tree, counts, slot_row, where, listed, _, order, stack, boxes, splits, points, _, work, _ = (
        _parts(ixi, ixf, n, d)
    )
    for r in range(fill):
        order[r] = r
        for j in range(d):
            work[r, j] = inputs_t[j, r]
    where[:] = -1
    listed[:] = 0
    slot_row[:] = -1
    ixi[IX_EXTRA] = 0
    nodes, leaves = 1, 0
    # the stack holds nodes; a node's rows are the build's rows tree[node, 2]..tree[node, 3]
    # until it is split (the fields are rewritten then)
    tree[0, 2] = 0
    tree[0, 3] = fill
    top = 0
    stack[0] = 0
    while top >= 0:
        node = stack[top]
        top -= 1
        s, e = tree[node, 2], tree[node, 3]
        widest, axis = -1.0, 0
        for j in range(d):
            lo, hi = np.inf, -np.inf
            for i in range(s, e):
                v = work[i, j]
                lo = min(lo, v)
                hi = max(hi, v)
            boxes[node, j] = lo
            boxes[node, d + j] = hi
            spread = weights[j] * (hi - lo)
            if spread > widest:
                widest, axis = spread, j
        if e - s <= LEAF_SIZE:  # a leaf: its rows into its slots
            first = leaves * LEAF_SLOTS
            counts[leaves] = e - s
            leaves += 1
            tree[node, 0] = -1
            tree[node, 1] = -1
            tree[node, 2] = 0
            tree[node, 3] = first
            for i in range(s, e):
                slot = first + i - s
                slot_row[slot] = order[i]
                where[order[i]] = slot
                for j in range(d):
                    points[slot, j] = work[i, j]
            if e - s == 0:  # an empty tree: a box that bounds nothing yet
                boxes[node, :d] = np.inf
                boxes[node, d:] = -np.inf
            continue
        mid = (s + e) // 2
        _select(order, work, s, e, mid, axis)
        left, right = nodes, nodes + 1
        nodes += 2
        tree[left, 2], tree[left, 3] = s, mid
        tree[right, 2], tree[right, 3] = mid, e
        tree[node, 0], tree[node, 1] = left, right
        tree[node, 2] = axis
        splits[node] = work[mid, axis]
        stack[top + 1] = left
        stack[top + 2] = right
        top += 2
    ixi[IX_NODES] = nodes
    ixi[IX_LEAVES] = leaves


@njit(cache=True, inline="always")
def _grow(boxes: np.ndarray, node: int, x: np.ndarray) -> None:
    d = x.shape[0]
    for j in range(d):
        boxes[node, j] = min(boxes[node, j], x[j])
        boxes[node, d + j] = max(boxes[node, d + j], x[j])


@njit(cache=True)
def note_change(r: int, x: np.ndarray, ixi: np.ndarray, ixf: np.ndarray, n: int) -> bool:
    """Row r took the (wrapped) input x, appended or replacing: it leaves its slot and goes
    into a free slot of the leaf its split planes lead to (the boxes on the way growing to
    hold it), else into ``extra``.  Returns False when ``extra`` is full: rebuild."""
    d = x.shape[0]
    tree, counts, slot_row, where, listed, extra, _, _, boxes, splits, points, extra_points = (
        _parts(ixi, ixf, n, d)[:12]
    )
    if where[r] >= 0:  # out of its leaf: the leaf's last row takes its slot
        slot = where[r]
        leaf = slot // LEAF_SLOTS
        last = leaf * LEAF_SLOTS + counts[leaf] - 1
        moved = slot_row[last]
        slot_row[slot] = moved
        where[moved] = slot
        for j in range(d):
            points[slot, j] = points[last, j]
        slot_row[last] = -1
        counts[leaf] -= 1
        where[r] = -1
    if listed[r]:  # waiting in extra already: its new input there
        for j in range(d):
            extra_points[listed[r] - 1, j] = x[j]
        return True
    node = 0
    while tree[node, 0] >= 0:
        node = tree[node, 0] if x[tree[node, 2]] < splits[node] else tree[node, 1]
    leaf = tree[node, 3] // LEAF_SLOTS
    if counts[leaf] < LEAF_SLOTS:
        slot = tree[node, 3] + counts[leaf]
        counts[leaf] += 1
        node = 0
        while True:
            _grow(boxes, node, x)
            if tree[node, 0] < 0:
                break
            node = tree[node, 0] if x[tree[node, 2]] < splits[node] else tree[node, 1]
        slot_row[slot] = r
        where[r] = slot
        for j in range(d):
            points[slot, j] = x[j]
        return True
    count = ixi[IX_EXTRA]
    if count == extra.shape[0]:
        return False
    extra[count] = r
    listed[r] = count + 1
    for j in range(d):
        extra_points[count, j] = x[j]
    ixi[IX_EXTRA] = count + 1
    return True


@njit(cache=True, inline="always")
def _distance_within(
    xw: np.ndarray,
    points: np.ndarray,
    i: int,
    weights: np.ndarray,
    angle: np.ndarray,
    limit: float,
) -> float:
    """The weighted L1 distance of a stored copy of a row's input (``points[i]``) to xw, bit
    for bit as ``_kernels._distances`` (the same operations in the same order) -- or a
    partial sum above ``limit`` as soon as one is: the terms are >= 0 and floating-point
    addition of a term >= 0 never decreases a sum, so a row whose partial sum is above the
    k-th distance is farther than it too."""
    dist = 0.0
    for j in range(xw.shape[0]):
        t = abs(xw[j] - points[i, j])
        if angle[j]:
            t = min(t, TWO_PI - t)
        if j == 0:
            dist = weights[j] * t
        else:
            dist += weights[j] * t
        if dist > limit:
            return dist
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
    n: int,
    fill: int,
    k: int,
    weights: np.ndarray,
    angle: np.ndarray,
    nd: np.ndarray,
    ni: np.ndarray,
    ixi: np.ndarray,
    ixf: np.ndarray,
) -> int:
    """The min(fill, k) nearest rows of xw, sorted by (distance, row), into ``nd`` and
    ``ni``: exactly ``_kernels._search``'s result.  Returns their number."""
    d = xw.shape[0]
    tree, counts, slot_row, _, _, extra, _, stack, boxes, _, points, extra_points, _, bounds = (
        _parts(ixi, ixf, n, d)
    )
    kk = min(fill, k)
    if kk <= 0:
        return 0
    cnt = 0
    scanned = ixi[IX_EXTRA]
    for i in range(ixi[IX_EXTRA]):
        worst = nd[kk - 1] if cnt == kk else np.inf
        dv = _distance_within(xw, extra_points, i, weights, angle, worst)
        if dv <= worst:
            cnt = _offer(dv, extra[i], kk, cnt, nd, ni)
    top = 0
    stack[0] = 0
    bounds[0] = 0.0
    while top >= 0:
        node = stack[top]
        if cnt == kk and bounds[top] > nd[kk - 1]:
            top -= 1
            continue
        top -= 1
        left = tree[node, 0]
        if left < 0:
            first = tree[node, 3]
            scanned += counts[first // LEAF_SLOTS]
            for i in range(first, first + counts[first // LEAF_SLOTS]):
                worst = nd[kk - 1] if cnt == kk else np.inf
                dv = _distance_within(xw, points, i, weights, angle, worst)
                if dv <= worst:
                    cnt = _offer(dv, slot_row[i], kk, cnt, nd, ni)
            continue
        right = tree[node, 1]
        bl = _bound(xw, boxes, left, weights, angle)
        br = _bound(xw, boxes, right, weights, angle)
        if br < bl:  # the nearer child on top
            stack[top + 1], bounds[top + 1] = left, bl
            stack[top + 2], bounds[top + 2] = right, br
        else:
            stack[top + 1], bounds[top + 1] = right, br
            stack[top + 2], bounds[top + 2] = left, bl
        top += 2
    ixi[IX_SCANNED] += scanned
    ixi[IX_SEARCHES] += 1
    return cnt
