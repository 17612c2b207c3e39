"""The fast approximators (mlac.approximators) against their numpy references (mlac.reference)."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from mlac.angles import wrap_angle
from mlac.approximators.llr.fast import LLR
from mlac.approximators.rbf.fast import RBF
from mlac.reference import ReferenceLLR, ReferenceRBF

TOL = {"rtol": 1e-9, "atol": 1e-9}
PI = math.pi


def assert_same_state(fast: RBF | LLR, ref: ReferenceRBF | ReferenceLLR, when: str) -> None:
    """The whole learned state (parameters, traces; LLR: the memory) agrees to 1e-9."""
    fs, rs = fast.state_dict(), ref.state_dict()
    assert fs.keys() == rs.keys()
    for key in fs:
        if key == "fill":
            assert int(fs[key]) == int(rs[key]), f"{when}: fill"
        else:
            np.testing.assert_allclose(rs[key], fs[key], **TOL, err_msg=f"{when}: {key}")


def assert_same_query(fast: RBF | LLR, ref: ReferenceRBF | ReferenceLLR, x: np.ndarray) -> None:
    """value and value_and_jacobian agree to 1e-9 at x."""
    yf, jf = fast.value_and_jacobian(x)
    yr, jr = ref.value_and_jacobian(x)
    np.testing.assert_allclose(yr, yf, **TOL, err_msg=f"value at {x}")
    np.testing.assert_allclose(jr, jf, **TOL, err_msg=f"Jacobian at {x}")
    np.testing.assert_allclose(ref.value(x), fast.value(x), **TOL, err_msg=f"value at {x}")


# --------------------------------------------------------------------------- RBF

RBF_CASES = {
    "2d-out1-plain": dict(
        n_centres=[5, 4], lower=[-1.0, -3.0], upper=[1.0, 3.0], learning_rate=0.3
    ),
    "2d-out2-angle-wrap-traces": dict(
        n_centres=[7, 5], lower=[-PI, -8 * PI], upper=[PI, 8 * PI], out_dim=2,
        learning_rate=0.2, trace_decay=0.7, angle_dims=[True, False],
    ),
    "2d-out1-angle-nowrap-traces": dict(
        n_centres=[6, 6], lower=[-PI, -2.0], upper=[PI, 2.0], isect=0.3, learning_rate=0.2,
        trace_decay=0.5, angle_dims=[True, False], wrap_angles=False,
    ),
    "3d-out2-angles-traces": dict(
        n_centres=[4, 3, 5], lower=[-PI, -PI, -3.0], upper=[PI, PI, 3.0], out_dim=2,
        isect=0.7, learning_rate=0.1, trace_decay=0.9, angle_dims=[True, True, False],
        output_bounds=(-1.0, 1.0),
    ),
    "3d-out1-plain": dict(
        n_centres=[3, 4, 3], lower=[-1.0, 0.0, -2.0], upper=[1.0, 2.0, 2.0], learning_rate=0.4
    ),
}  # fmt: skip


def _rbf_input(rng: np.random.Generator, kw: dict) -> np.ndarray:
    """Mostly inside the grid, often outside it (half a span), sometimes far outside."""
    lo, hi = np.asarray(kw["lower"]), np.asarray(kw["upper"])
    span = hi - lo
    margin = 0.5 if rng.random() < 0.9 else 4.0
    x = rng.uniform(lo - margin * span, hi + margin * span)
    angles = np.asarray(kw.get("angle_dims") or [False] * len(lo), dtype=bool)
    x[angles] = rng.uniform(-3 * PI, 3 * PI, angles.sum())
    return x


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("case", sorted(RBF_CASES))
def test_rbf_matches_fast_under_random_queries_and_updates(case: str, seed: int) -> None:
    """Queries, updates, supervised updates, trace-free steps (``adjust``) and trace resets."""
    kw = RBF_CASES[case]
    fast, ref = RBF(**kw), ReferenceRBF(**kw)
    out_dim = kw.get("out_dim", 1)
    rng = np.random.default_rng(seed)
    for step in range(300):
        x = _rbf_input(rng, kw)
        op = rng.random()
        if op < 0.4:
            assert_same_query(fast, ref, x)
            continue
        if op < 0.6:
            error = float(rng.normal()) if rng.random() < 0.5 else rng.normal(size=out_dim)
            target = rng.normal(size=out_dim)
            fast.update(x, error, target)
            ref.update(x, error, target)
        elif op < 0.7:  # a step without traces (replayed or imagined transitions)
            error = rng.normal(size=out_dim)
            fast.adjust(x, error, 0.05)
            ref.adjust(x, error, 0.05)
        elif op < 0.95:
            target = np.sin(x[:out_dim]) + 0.1 * rng.normal(size=out_dim)
            fast.update_towards(x, target)
            ref.update_towards(x, target)
        else:
            fast.reset_traces()
            ref.reset_traces()
        assert_same_state(fast, ref, f"{case} seed {seed} step {step}")
    assert np.abs(ref.theta).max() > 0.1  # the runs did learn something


@pytest.mark.parametrize("case", sorted(RBF_CASES))
def test_rbf_features_match_fast(case: str) -> None:
    kw = RBF_CASES[case]
    fast, ref = RBF(**kw), ReferenceRBF(**kw)
    np.testing.assert_array_equal(ref.centres, fast.centres)
    np.testing.assert_allclose(ref.precision, fast.precision, rtol=1e-15)
    rng = np.random.default_rng(7)
    for _ in range(50):
        x = _rbf_input(rng, kw)
        np.testing.assert_allclose(ref.features(x), fast.features(x), **TOL)


def test_rbf_reference_loads_a_fast_state() -> None:
    kw = RBF_CASES["3d-out2-angles-traces"]
    fast = RBF(**kw)
    rng = np.random.default_rng(3)
    for _ in range(50):
        fast.update(_rbf_input(rng, kw), rng.normal(size=2), np.zeros(2))
    ref = ReferenceRBF(**kw)
    ref.load_state_dict(fast.state_dict())
    assert_same_state(fast, ref, "after load")
    for _ in range(30):
        x = _rbf_input(rng, kw)
        assert_same_query(fast, ref, x)
        fast.update(x, 0.5, np.zeros(2))
        ref.update(x, 0.5, np.zeros(2))
        assert_same_state(fast, ref, "after an update")


def test_reference_rbf_features_are_eq6_and_sum_to_one() -> None:
    ref = ReferenceRBF([5, 4], [-PI, -2.0], [PI, 2.0], isect=0.4, learning_rate=0.1)
    a = ref.precision
    rng = np.random.default_rng(0)
    for x in rng.uniform(-3.0, 3.0, (20, 2)):
        phi = ref.features(x)
        assert (phi >= 0).all()
        assert phi.sum() == pytest.approx(1.0, abs=1e-14)
        # Eq. (7) without the shift, then eq. (6).
        unnormalized = np.array([math.exp(-0.5 * np.sum(a * (x - c) ** 2)) for c in ref.centres])
        np.testing.assert_allclose(phi, unnormalized / unnormalized.sum(), rtol=1e-12)
    far = ref.features(np.array([1e3, -1e3]))
    assert np.isfinite(far).all() and far.sum() == pytest.approx(1.0)


def test_reference_rbf_grid_order_and_intersection_height() -> None:
    ref = ReferenceRBF([3, 2], [0.0, -1.0], [2.0, 1.0], isect=0.25, learning_rate=0.1)
    expected = [[0, -1], [1, -1], [2, -1], [0, 1], [1, 1], [2, 1]]
    np.testing.assert_array_equal(ref.centres, expected)  # the first dimension fastest
    # Unnormalized neighbouring Gaussians (eq. (7)) meet at isect halfway between centres.
    half = np.array([0.5, 1.0])  # half the spacing per dimension
    np.testing.assert_allclose(np.exp(-0.5 * ref.precision * half**2), [0.25, 0.25])


def test_reference_rbf_jacobian_matches_finite_differences() -> None:
    ref = ReferenceRBF(
        [6, 5], [-PI, -3.0], [PI, 3.0], out_dim=2, learning_rate=0.1, angle_dims=[True, False]
    )
    ref.theta = np.random.default_rng(1).normal(size=ref.theta.shape)
    h = 1e-6
    for x in [np.array([0.3, -0.4]), np.array([3.3, 1.0]), np.array([-7.0, 4.0])]:
        _, jac = ref.value_and_jacobian(x)
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            fd = (ref.value(x + e) - ref.value(x - e)) / (2 * h)
            np.testing.assert_allclose(jac[:, j], fd, rtol=1e-6, atol=1e-7)


# --------------------------------------------------------------------------- LLR

LLR_CASES = {
    "2d-out1-distance-fallback": dict(
        in_dim=2, out_dim=1, memory_size=40, neighbours=5, learning_rate=0.3, cache_size=4
    ),
    "2d-out2-residual-traces-bounds-angle": dict(
        in_dim=2, out_dim=2, memory_size=30, neighbours=4, learning_rate=0.2, trace_decay=0.6,
        angle_dims=[True, False], output_bounds=(-1.0, 1.0), nearest_fallback=False,
        score="residual", rcond=0.1, cache_size=0,
    ),
    "3d-out1-distance-traces-weights": dict(
        in_dim=3, out_dim=1, memory_size=60, neighbours=12, learning_rate=0.2,
        trace_decay=0.6, angle_dims=[False, True, False], distance_weights=[1.0, 0.5, 2.0],
        output_bounds=(-0.5, 1.5), nearest_fallback=False, cache_size=4,
    ),
    "3d-out2-residual-fallback-angles": dict(
        in_dim=3, out_dim=2, memory_size=50, neighbours=8, learning_rate=0.4,
        angle_dims=[True, True, False], output_bounds=([-1.0, -2.0], [1.0, 2.0]),
        score="residual", score_smoothing=0.8, rcond=0.1, cache_size=0,
    ),
    "2d-out1-zero-weight-traces-angle": dict(
        in_dim=2, out_dim=1, memory_size=30, neighbours=6, learning_rate=0.25,
        trace_decay=0.6, angle_dims=[False, True], distance_weights=[1.5, 0.0], cache_size=4,
    ),
    "3d-out2-residual-traces-nofallback": dict(
        in_dim=3, out_dim=2, memory_size=45, neighbours=10, learning_rate=0.15,
        trace_decay=0.6, nearest_fallback=False, score="residual", rcond=0.1, cache_size=4,
    ),
}  # fmt: skip


def _llr_target(x: np.ndarray, out_dim: int, rng: np.random.Generator) -> np.ndarray:
    smooth = np.array([np.sin(x[0]) + 0.5 * x[1], np.cos(x[-1]) - 0.3 * x[0]])[:out_dim]
    return smooth + 0.1 * rng.normal(size=out_dim)


def _angle_mask(kw: dict) -> np.ndarray:
    return np.asarray(kw.get("angle_dims") or [False] * kw["in_dim"], dtype=bool)


def _fresh_input(rng: np.random.Generator, kw: dict) -> np.ndarray:
    """A new point, sometimes outside the samples' box; angles up to +-4 (so wrapped)."""
    width = 2.0 if rng.random() < 0.2 else 1.0
    x = rng.uniform(-width, width, kw["in_dim"])
    angles = _angle_mask(kw)
    x[angles] = rng.uniform(-4.0, 4.0, angles.sum())
    return x


def _stored_input(rng: np.random.Generator, kw: dict, ref: ReferenceLLR) -> np.ndarray:
    """A stored input, its angles given as they are stored or one turn off."""
    x = ref.inputs[rng.integers(ref.fill)].copy()
    angles = _angle_mask(kw)
    x[angles] += 2 * PI * rng.choice([-1.0, 0.0, 1.0], angles.sum())
    return x


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("case", sorted(LLR_CASES))
def test_llr_matches_fast_under_random_queries_and_updates(case: str, seed: int) -> None:
    """Queries at new points and at stored inputs; updates and sample-free steps
    (``adjust``) at new points, at the point just queried (the fast path reuses that query)
    and, with the nearest-neighbour fallback, at stored inputs (duplicates; without the
    fallback, neighbourhoods of identical inputs can pile up, see the xfail test below)."""
    kw = LLR_CASES[case]
    fast, ref = LLR(**kw), ReferenceLLR(**kw)
    out_dim = kw["out_dim"]
    duplicates = kw.get("nearest_fallback", True)
    rng = np.random.default_rng(100 + seed)
    queried = None
    replaced = 0
    for step in range(300):
        op = rng.random()
        if op < 0.4:
            at_stored = ref.fill > 0 and rng.random() < 0.25
            x = _stored_input(rng, kw, ref) if at_stored else _fresh_input(rng, kw)
            assert_same_query(fast, ref, x)
            queried = x if duplicates or not at_stored else None
            continue
        u = rng.random()
        if u < 0.3 and queried is not None:
            x = queried
        elif u < 0.4 and duplicates and ref.fill > 0:
            x = _stored_input(rng, kw, ref)
        else:
            x = _fresh_input(rng, kw)
        queried = None
        if ref.fill == ref.memory_size:
            replaced += 1
        target = _llr_target(x, out_dim, rng)
        if op < 0.5:  # a step without a sample (replayed or imagined transitions)
            error = float(rng.normal()) if rng.random() < 0.5 else rng.normal(size=out_dim)
            fast.adjust(x, error, 0.2)
            ref.adjust(x, error, 0.2)
        elif op < 0.7:
            error = float(rng.normal()) if rng.random() < 0.5 else rng.normal(size=out_dim)
            fast.update(x, error, target)
            ref.update(x, error, target)
        elif op < 0.97:
            fast.update_towards(x, target)
            ref.update_towards(x, target)
        else:
            fast.reset_traces()
            ref.reset_traces()
        assert_same_state(fast, ref, f"{case} seed {seed} step {step}")
    assert replaced > 20  # the memory filled up and rows were replaced


def test_llr_reference_loads_a_fast_state() -> None:
    kw = LLR_CASES["3d-out2-residual-fallback-angles"]
    fast = LLR(**kw)
    rng = np.random.default_rng(5)
    for _ in range(80):
        x = rng.uniform(-2.0, 2.0, 3)
        fast.update_towards(x, _llr_target(x, 2, rng))
    ref = ReferenceLLR(**kw)
    ref.load_state_dict(fast.state_dict())
    assert_same_state(fast, ref, "after load")
    for _ in range(40):
        x = rng.uniform(-1.0, 1.0, 3)
        assert_same_query(fast, ref, x)
        fast.update(x, 0.3, np.full(2, 0.2))
        ref.update(x, 0.3, np.full(2, 0.2))
        assert_same_state(fast, ref, "after an update")


def test_reference_llr_default_rcond_is_the_fast_default() -> None:
    fast_default = inspect.signature(LLR).parameters["rcond"].default
    assert inspect.signature(ReferenceLLR).parameters["rcond"].default == fast_default


def _filled_reference(xs: object, ys: object, **kw: object) -> ReferenceLLR:
    """A reference LLR whose memory holds exactly the samples (xs, ys)."""
    xs = np.asarray(xs, dtype=np.float64)
    ys = np.asarray(ys, dtype=np.float64).reshape(len(xs), -1)
    n = len(xs)
    kw.setdefault("learning_rate", 0.0)
    kw.setdefault("memory_size", n)
    ref = ReferenceLLR(xs.shape[1], ys.shape[1], **kw)
    state = {"inputs": xs, "outputs": ys, "scores": np.zeros(n), "traces": np.zeros(n)}
    ref.load_state_dict({**state, "fill": np.array(n)})
    return ref


@pytest.mark.parametrize("angle", [False, True])
def test_reference_llr_reproduces_a_linear_function_and_its_jacobian(angle: bool) -> None:
    rng = np.random.default_rng(4)
    a = rng.normal(size=(2, 3))
    c = rng.normal(size=2)
    # With an angle, the first input lies near the seam at +-pi: given as u in (pi-1, pi+1)
    # and stored wrapped, so the samples lie on both sides of the seam.
    u = rng.uniform(-1.0, 1.0, (200, 3)) + np.array([PI if angle else 0.0, 0.0, 0.0])
    xs = u.copy()
    xs[:, 0] = wrap_angle(xs[:, 0]) if angle else xs[:, 0]
    ref = _filled_reference(xs, u @ a.T + c, neighbours=10, angle_dims=[angle, False, False])
    for q in rng.uniform(-0.5, 0.5, (20, 3)) + np.array([PI if angle else 0.0, 0.0, 0.0]):
        y, jac = ref.value_and_jacobian(q)
        np.testing.assert_allclose(y, a @ q + c, atol=1e-9)
        np.testing.assert_allclose(jac, a, atol=1e-9)


def test_reference_llr_degenerate_neighbourhoods() -> None:
    # Identical inputs: slope 0 and the mean.
    dup = _filled_reference(
        np.tile([0.1, 0.7], (3, 1)), [1.0, 2.0, 4.0], neighbours=3, nearest_fallback=False
    )
    y, jac = dup.value_and_jacobian(np.zeros(2))
    np.testing.assert_allclose(y, [7.0 / 3.0], rtol=1e-15)
    np.testing.assert_array_equal(jac, np.zeros((1, 2)))
    # Collinear inputs: the minimum-norm slope (along the line only).
    t = np.linspace(-1.0, 1.0, 9)
    col = _filled_reference(
        np.column_stack([t, 0.3 * t + 0.1]), 3 * t + 1, neighbours=9, nearest_fallback=False
    )
    y, jac = col.value_and_jacobian(np.array([0.1, 0.13]))
    np.testing.assert_allclose(y, [1.3], atol=1e-12)
    np.testing.assert_allclose(jac, [[3 / 1.09, 0.9 / 1.09]], atol=1e-10)
    # An empty memory: 0 and a zero Jacobian.
    y, jac = ReferenceLLR(2, 2, memory_size=5, neighbours=3, learning_rate=0.1).value_and_jacobian(
        np.ones(2)
    )
    np.testing.assert_array_equal(y, np.zeros(2))
    np.testing.assert_array_equal(jac, np.zeros((2, 2)))


def test_reference_llr_fallback_outside_the_neighbours_box() -> None:
    xs = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    ref = _filled_reference(xs, [1.0, 2.0, 3.0, 4.0], neighbours=4)
    y, jac = ref.value_and_jacobian(np.array([1.2, 0.9]))  # outside in the first input
    np.testing.assert_array_equal(y, [4.0])
    np.testing.assert_array_equal(jac, np.zeros((1, 2)))
    y, jac = ref.value_and_jacobian(np.array([0.5, 0.5]))  # inside: the plane y = 1 + x0 + 2 x1
    np.testing.assert_allclose(y, [2.5], atol=1e-12)
    np.testing.assert_allclose(jac, [[1.0, 2.0]], atol=1e-12)


def test_reference_llr_update_without_traces_moves_only_neighbours_and_new_row() -> None:
    rng = np.random.default_rng(9)
    ref = _filled_reference(
        rng.uniform(-1.0, 1.0, (20, 2)), rng.normal(size=20), neighbours=4, nearest_fallback=False
    )
    ref.learning_rate = 0.5
    before = ref.state_dict()
    x = np.array([0.1, -0.2])
    rows = set(ref.query(x).rows.tolist())
    ref.update(x, 1.0, np.array([0.3]))
    after = ref.state_dict()
    # All scores were 0; the neighbours' became > 0, so x replaced the first other row.
    pos = min(set(range(20)) - rows)
    np.testing.assert_array_equal(after["inputs"][pos], x)
    moved = np.flatnonzero(np.any(after["outputs"] != before["outputs"], axis=1))
    assert set(moved.tolist()) == rows | {pos}
    assert set(np.flatnonzero(after["traces"]).tolist()) == rows | {pos}


@pytest.mark.xfail(
    strict=True,
    reason="fast LLR (nearest_fallback=False): identical neighbour inputs away from the query "
    "keep a last-bit spread after mean-centring (the mean of equal numbers is rounded), which "
    "the relative rcond cut-off does not remove: a spurious slope and a value off the mean",
)
def test_llr_identical_neighbour_inputs_give_slope_zero_and_the_mean() -> None:
    kw = dict(memory_size=3, neighbours=3, learning_rate=0.1, nearest_fallback=False)
    state = {
        "inputs": np.tile([0.1, 0.7], (3, 1)),
        "outputs": np.array([[1.0], [2.0], [4.0]]),
        "scores": np.zeros(3),
        "traces": np.zeros(3),
        "fill": np.array(3),
    }
    fast, ref = LLR(2, 1, **kw), ReferenceLLR(2, 1, **kw)
    fast.load_state_dict(state)
    ref.load_state_dict(state)
    assert_same_query(fast, ref, np.zeros(2))
