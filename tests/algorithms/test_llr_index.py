"""The LLR's neighbour index (``mlac.approximators.llr._index``) against brute force: the same
neighbours in the same order -- hence the same values, Jacobians and memories, bit for bit --
on random and adversarial memories (duplicates, inputs on the angle seam, zero weights, a
full memory under replacement, rebuilds), through queries, batches, updates and a reload."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mlac.approximators import LLR
from mlac.approximators.llr import _index
from mlac.approximators.llr import _kernels as _k


def _pair(d: int, memory: int, k: int, **kwargs) -> tuple[LLR, LLR]:
    """The same LLR twice: by brute force, and by the index from its first row."""
    settings = dict(memory_size=memory, neighbours=k, learning_rate=0.3, trace_decay=0.6)
    settings |= kwargs
    return LLR(d, 1, search="brute", **settings), LLR(d, 1, search="index", **settings)


def _neighbours(llr: LLR) -> tuple[list[int], list[float]]:
    """The rows and distances of the last search, as the workspace keeps them."""
    views = _k.views(llr._ws, llr._meta)
    count = int(llr._meta[_k.META_COUNT])
    return views.ni[:count].tolist(), views.nd[:count].tolist()


def _same(brute: LLR, index: LLR, x: np.ndarray) -> None:
    y0, j0 = brute.value_and_jacobian(x)
    y1, j1 = index.value_and_jacobian(x)
    assert _neighbours(brute) == _neighbours(index)
    np.testing.assert_array_equal(y0, y1)
    np.testing.assert_array_equal(j0, j1)


def _step(brute: LLR, index: LLR, x: np.ndarray, rng: np.random.Generator) -> None:
    """A query, then an update at x (half the time without the query before it)."""
    if rng.random() < 0.5:
        _same(brute, index, x)
    error, target = rng.normal(), rng.normal(size=1)
    brute.update(x, error, target)
    index.update(x, error, target)
    np.testing.assert_array_equal(brute.outputs, index.outputs)
    np.testing.assert_array_equal(brute.inputs, index.inputs)


@pytest.mark.parametrize(
    "d, angles, weights",
    [
        (2, (True, False), (1.0, 0.1)),
        (5, (True, False, False, True, False), (1.0, 0.5, 0.0, 2.0, 1.0)),  # a zero weight
        (8, (False,) * 8, None),
    ],
)
def test_the_index_finds_what_brute_force_finds_through_a_full_memory(d, angles, weights):
    """Queries and updates interleaved past the memory's size (rows replaced by the
    replacement rule), inputs that repeat (rounded), that lie on the angle seam, and that
    drift (new regions fill leaves, the extra list, rebuilds)."""
    rng = np.random.default_rng(d)
    brute, index = _pair(d, 600, 12, angle_dims=angles, distance_weights=weights)
    for t in range(2400):
        x = rng.normal(size=d) * (1.0 + t / 600)  # drifting outwards
        if t % 5 == 0:
            x = np.round(x, 1)  # duplicates
        if t % 7 == 0 and angles[0]:
            x[0] = -math.pi if t % 2 else math.pi - 1e-12  # either side of the seam
        _step(brute, index, x, rng)
    assert index.fill == 600
    for x in rng.normal(size=(50, d)) * 3:
        _same(brute, index, x)
    batch = rng.normal(size=(40, d)) * 2
    np.testing.assert_array_equal(brute.predict(batch), index.predict(batch))
    a, b = brute.predict_and_jacobians(batch), index.predict_and_jacobians(batch)
    np.testing.assert_array_equal(a[1], b[1])


def test_a_memory_of_one_input_repeated_and_ties_go_to_the_lower_row():
    """Every row equal: every distance ties, and the k lowest rows are the neighbours."""
    brute, index = _pair(3, 200, 10, cache_size=0)
    rng = np.random.default_rng(0)
    x = np.array([0.5, -1.0, 2.0])
    for _ in range(300):
        _step(brute, index, x, rng)
    for q in (x, x + 1.0, np.zeros(3)):
        _same(brute, index, q)
    rows, _ = _neighbours(index)
    assert rows == sorted(rows)


def test_fewer_rows_than_neighbours_and_an_empty_memory():
    brute, index = _pair(2, 50, 10)
    _same(brute, index, np.zeros(2))
    rng = np.random.default_rng(1)
    for x in rng.normal(size=(5, 2)):
        _step(brute, index, x, rng)
    _same(brute, index, np.ones(2))
    assert len(_neighbours(index)[0]) == 5


def test_a_reloaded_memory_builds_its_index_again():
    brute, index = _pair(4, 300, 9)
    rng = np.random.default_rng(2)
    for x in rng.normal(size=(400, 4)):
        _step(brute, index, x, rng)
    state = brute.state_dict()
    again = LLR(4, 1, memory_size=300, neighbours=9, learning_rate=0.3, trace_decay=0.6,
                search="index")  # fmt: skip
    again.load_state_dict(state)
    assert not again._meta[_k.META_IX_BUILT]
    for x in rng.normal(size=(100, 4)):
        _step(brute, again, x, rng)


def test_auto_indexes_large_memories_only_from_their_switch_point():
    small = LLR(3, 1, memory_size=_index.AUTO_FROM - 1, neighbours=10, learning_rate=0.1)
    large = LLR(3, 1, memory_size=_index.AUTO_FROM, neighbours=10, learning_rate=0.1)
    assert small.search == large.search == "auto"
    assert not small.indexed and large.indexed
    assert LLR(2, 1, memory_size=50, neighbours=10, learning_rate=0.1, search="index").indexed
    assert len(small._meta) < len(large._meta)  # no room taken for an index it never uses
    for x in np.random.default_rng(3).normal(size=(100, 3)):
        large.update(x, 0.0, 1.0)
    large.value(np.zeros(3))
    assert not large._meta[_k.META_IX_BUILT]  # brute force below the switch point


def _header(llr: LLR) -> np.ndarray:
    return llr._meta[llr._meta[_k.META_IX_AT] :][: _index.IX_HEADER]


def _auto_pair(points: np.ndarray) -> tuple[LLR, LLR]:
    """A brute-force and an "auto" LLR, both holding ``points`` (a full memory)."""
    n, d = points.shape
    settings = dict(memory_size=n, neighbours=20, learning_rate=0.3, cache_size=0)
    brute, auto = LLR(d, 1, search="brute", **settings), LLR(d, 1, search="auto", **settings)
    for i, x in enumerate(points):
        brute.update(x, 0.0, float(i % 7))
        auto.update(x, 0.0, float(i % 7))
    return brute, auto


def test_auto_hands_a_spread_out_memory_to_brute_force_for_ever_longer_spells():
    """In 8-D, uniformly spread rows leave the index looking at a large share of the memory
    per search: after each window of its searches brute force takes a spell, twice the last;
    from ``DROP_FROM`` the index is dropped and built again for its next trial. The rows
    found stay brute force's throughout, through updates in and out of the spells."""
    rng = np.random.default_rng(4)
    brute, auto = _auto_pair(rng.uniform(-1, 1, (_index.AUTO_FROM, 8)))
    window, spells = _index.JUDGE_WINDOW, []
    for i in range(window + 256 + window + 512 + window + 1024 + window + 2048 + window):
        x = rng.uniform(-1, 1, 8)
        _same(brute, auto, x)
        if i % 97 == 0:  # an update now and then: the index's upkeep, or none while dropped
            _step(brute, auto, x, rng)
        header = _header(auto)
        if header[_index.IX_BRUTE_LEFT] == header[_index.IX_SPELL] > 0:
            spells.append((int(header[_index.IX_SPELL]), bool(auto._meta[_k.META_IX_BUILT])))
    assert spells == [(256, True), (512, True), (1024, True), (2048, False), (4096, False)]
    assert 0 < header[_index.IX_BRUTE_LEFT] < 4096  # in the last spell


def test_auto_keeps_the_index_on_a_memory_along_trajectories():
    """Rows along a slow random walk (an agent's memory) leave few rows per search to scan:
    the index is judged to win and keeps every search."""
    rng = np.random.default_rng(5)
    walk = np.tanh(np.cumsum(rng.normal(0, 0.02, (4 * _index.AUTO_FROM, 4)), axis=0))
    brute, auto = _auto_pair(walk)
    for x in walk[rng.integers(0, len(walk), 4 * _index.JUDGE_WINDOW + 5)]:
        _same(brute, auto, x + rng.normal(0, 0.01, 4))
    header = _header(auto)
    assert header[_index.IX_SPELL] == header[_index.IX_BRUTE_LEFT] == 0
    scanned, searches = header[_index.IX_SCANNED], header[_index.IX_SEARCHES]
    assert 0 < scanned * _index.SCAN_COST < auto.fill * searches
    auto.reset()
    header = _header(auto)
    judgement = (_index.IX_SCANNED, _index.IX_SEARCHES, _index.IX_SPELL, _index.IX_BRUTE_LEFT)
    assert not header[list(judgement)].any() and header[_index.IX_ADAPT]


def test_a_forced_index_never_hands_its_searches_to_brute_force():
    rng = np.random.default_rng(6)
    points = rng.uniform(-1, 1, (500, 8))
    index = LLR(8, 1, memory_size=500, neighbours=20, learning_rate=0.3, search="index")
    for x in points:
        index.update(x, 0.0, 1.0)
    for x in rng.uniform(-1, 1, (3 * _index.JUDGE_WINDOW, 8)):
        index.value(x)
    header = _header(index)
    assert not header[_index.IX_ADAPT] and header[_index.IX_BRUTE_LEFT] == 0
    assert header[_index.IX_SEARCHES] > 3 * _index.JUDGE_WINDOW  # counted, never judged


def test_a_search_that_does_not_exist_is_refused_naming_the_allowed():
    with pytest.raises(ValueError, match=r"search must be one of auto, brute, index, got 'kd'"):
        LLR(2, 1, memory_size=10, neighbours=3, learning_rate=0.1, search="kd")


@pytest.mark.slow
def test_a_large_memory_steps_only_its_traced_rows_and_matches_the_reference():
    """From ``_kernels.LIST_FROM`` rows an update steps the traces of the rows traced since
    the last reset only (every other trace is 0): against the reference's step over every
    row, through resets, output bounds that clip, a reload (which lists every row) and
    both the list's pass and the plain one (most rows traced)."""
    from mlac.reference import ReferenceLLR

    n = _k.LIST_FROM
    settings = dict(memory_size=n, neighbours=10, learning_rate=0.5, trace_decay=0.6,
                    output_bounds=(-1.0, 1.0), angle_dims=(True, False))  # fmt: skip
    fast, ref = LLR(2, 1, **settings), ReferenceLLR(2, 1, **settings)
    rng = np.random.default_rng(4)
    for t, x in enumerate(rng.uniform(-3, 3, (n + 600, 2))):
        if t % 100 == 0:
            fast.reset_traces()
            ref.reset_traces()
        if t == n // 2:  # a reload: every row listed, then stepped and clipped
            fast.load_state_dict(ref.state_dict())
        error, target = rng.normal(), rng.normal(size=1) * 2
        fast.update(x, error, target)
        ref.update(x, error, target)
    assert 0 < fast._meta[_k.META_LIVE] < n  # the list in use
    np.testing.assert_allclose(fast.outputs, ref.outputs, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(fast.traces, ref.traces)


def test_the_tree_of_the_lowest_scores_finds_what_the_scan_finds_ties_included():
    """``_kernels._build_lowest`` / ``_score_changed`` (large memories) against
    ``_lowest_score_row``'s scan: the smallest score, the lowest row on ties, through
    changes of single scores (ties made on purpose)."""
    rng = np.random.default_rng(5)
    for n in (1, 2, 7, 8, 1000):
        scores = np.round(rng.uniform(0, 1, n), 2)  # many ties
        low = np.zeros(2 * _k.lowest_leaves(n), np.int64)
        _k._build_lowest(scores, low)
        for _ in range(300):
            assert low[1] == _k._lowest_score_row(scores)
            r = int(rng.integers(n))
            scores[r] = scores[int(rng.integers(n))] if rng.random() < 0.5 else rng.uniform()
            _k._score_changed(scores, low, r)
