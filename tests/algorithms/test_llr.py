"""Tests of the local linear regression approximator (mlac.approximators.llr.fast.LLR)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from mlac.angles import wrap_angle
from mlac.approximators.llr import _kernels as _k
from mlac.approximators.llr.fast import LLR


def _filled(xs: np.ndarray, ys: np.ndarray, memory_size: int | None = None, **kw) -> LLR:
    """An LLR whose memory holds exactly the samples (xs, ys)."""
    xs = np.asarray(xs, dtype=np.float64)
    ys = np.asarray(ys, dtype=np.float64).reshape(len(xs), -1)
    n = len(xs)
    kw.setdefault("learning_rate", 0.0)
    llr = LLR(xs.shape[1], ys.shape[1], memory_size=memory_size or n, **kw)
    llr.load_state_dict(
        {
            "inputs": xs,
            "outputs": ys,
            "scores": np.zeros(n),
            "traces": np.zeros(n),
            "fill": np.array(n),
        }
    )
    return llr


def _brute_neighbours(llr: LLR, x: np.ndarray) -> np.ndarray:
    """Rows of the k nearest samples (weighted L1, wrapped angles, ties to the lower row)."""
    diff = llr.inputs - x
    diff[:, llr.angle_dims] = wrap_angle(diff[:, llr.angle_dims])
    dist = np.abs(diff) @ llr.distance_weights
    return np.argsort(dist, kind="stable")[: min(llr.fill, llr.neighbours)]


# --------------------------------------------------------------------------- exactness


@pytest.mark.parametrize("in_dim,out_dim", [(2, 1), (2, 2), (3, 1), (3, 2)])
def test_reproduces_linear_function_and_jacobian(in_dim: int, out_dim: int) -> None:
    rng = np.random.default_rng(in_dim * 10 + out_dim)
    a = rng.normal(size=(out_dim, in_dim))
    c = rng.normal(size=out_dim)
    xs = rng.uniform(-1.0, 1.0, (400, in_dim))
    llr = _filled(xs, xs @ a.T + c, neighbours=4 * (in_dim + 1))
    for q in rng.uniform(-0.5, 0.5, (20, in_dim)):
        y, jac = llr.value_and_jacobian(q)
        assert y.shape == (out_dim,) and jac.shape == (out_dim, in_dim)
        np.testing.assert_allclose(y, a @ q + c, rtol=0, atol=1e-9)
        np.testing.assert_allclose(jac, a, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(llr.value(q), y)


def test_reproduces_linear_function_across_the_angle_seam() -> None:
    rng = np.random.default_rng(1)
    a = np.array([[2.0, -0.5], [-1.0, 0.25]])
    c = np.array([0.3, -0.7])

    def f(theta: float | np.ndarray, omega: float | np.ndarray) -> np.ndarray:
        # Linear in the angle's wrapped difference to pi: continuous across +-pi.
        return np.stack([wrap_angle(theta - math.pi), omega], axis=-1) @ a.T + c

    # Samples on both sides of the seam, at most 0.8 rad from it.
    theta = wrap_angle(math.pi + rng.uniform(-0.8, 0.8, 300))
    omega = rng.uniform(-1.0, 1.0, 300)
    assert (theta > 0).any() and (theta < 0).any()
    llr = _filled(
        np.column_stack([theta, omega]),
        f(theta, omega),
        neighbours=12,
        angle_dims=[True, False],
        distance_weights=[1.0, 0.5],
    )
    np.testing.assert_array_less(llr.inputs[:, 0], math.pi)
    for q_theta in (math.pi - 0.01, -math.pi + 0.01, math.pi + 0.02, -math.pi, 3 * math.pi - 0.1):
        q = np.array([q_theta, 0.1])
        y, jac = llr.value_and_jacobian(q)
        np.testing.assert_allclose(y, f(q_theta, 0.1), rtol=0, atol=1e-9)
        np.testing.assert_allclose(jac, a, rtol=0, atol=1e-9)


def test_full_rank_fit_equals_ols_with_bias_and_matches_finite_differences() -> None:
    rng = np.random.default_rng(2)
    xs = rng.uniform(-1.0, 1.0, (300, 2))
    ys = np.column_stack([np.sin(3 * xs[:, 0]) + xs[:, 1] ** 2, np.cos(xs[:, 0] * xs[:, 1])])
    llr = _filled(xs, ys, neighbours=10, distance_weights=[1.0, 0.7])
    h = 1e-6
    checked = 0
    for q in rng.uniform(-0.6, 0.6, (40, 2)):
        nb = _brute_neighbours(llr, q)
        shifted = [q + s * h * e for e in np.eye(2) for s in (1, -1)]
        if any(set(_brute_neighbours(llr, p)) != set(nb) for p in shifted):
            continue  # the neighbour set changes within h: f is not smooth here
        y, jac = llr.value_and_jacobian(q)
        # The local model is OLS with a bias column on the brute-force neighbours.
        design = np.column_stack([llr.inputs[nb] - q, np.ones(len(nb))])
        beta = np.linalg.lstsq(design, llr.outputs[nb], rcond=None)[0]
        np.testing.assert_allclose(y, beta[-1], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(jac, beta[:-1].T, rtol=1e-10, atol=1e-12)
        assert np.abs(jac).max() > 0.01  # a real local model, not the fallback
        fd = np.column_stack(
            [
                (llr.value(q + h * e) - llr.value(q - h * e)) / (2 * h)
                for e in np.eye(2)  # one column per input
            ]
        )
        np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-8)
        np.testing.assert_allclose(
            y, 0.5 * (llr.value(q + h * np.ones(2)) + llr.value(q - h * np.ones(2))), rtol=1e-9
        )
        checked += 1
    assert checked >= 10


# --------------------------------------------------------------------------- fallback


def test_nearest_neighbour_fallback_outside_the_neighbours_box() -> None:
    rng = np.random.default_rng(3)
    a = np.array([[1.0, -2.0]])
    xs = rng.uniform(0.0, 1.0, (100, 2))
    ys = xs @ a.T + 0.5
    q = np.array([1.4, 0.5])  # right of every sample: outside the box in dimension 0
    nearest = _brute_neighbours(_filled(xs, ys, neighbours=6), q)[0]

    llr = _filled(xs, ys, neighbours=6)
    y, jac = llr.value_and_jacobian(q)
    np.testing.assert_array_equal(y, ys[nearest])
    np.testing.assert_array_equal(jac, np.zeros((1, 2)))

    linear = _filled(xs, ys, neighbours=6, nearest_fallback=False)
    y, jac = linear.value_and_jacobian(q)
    np.testing.assert_allclose(y, a @ q + 0.5, atol=1e-9)
    np.testing.assert_allclose(jac, a, atol=1e-9)

    # Inside the box the fallback does not fire.
    y, jac = llr.value_and_jacobian(np.array([0.5, 0.5]))
    np.testing.assert_allclose(jac, a, atol=1e-9)


def test_single_sample() -> None:
    for fallback in (True, False):
        llr = _filled(
            [[0.2, -0.3]], [[1.25]], memory_size=10, neighbours=3, nearest_fallback=fallback
        )
        for q in ([0.0, 0.0], [0.2, -0.3], [5.0, 7.0]):
            y, jac = llr.value_and_jacobian(np.array(q))
            np.testing.assert_array_equal(y, [1.25])
            np.testing.assert_array_equal(jac, np.zeros((1, 2)))


# --------------------------------------------------------------------------- degenerate


def test_degenerate_memories_are_finite_and_warning_free() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = np.array([0.4, 0.1])

        empty = LLR(2, 2, memory_size=10, neighbours=3, learning_rate=0.1)
        y, jac = empty.value_and_jacobian(q)
        np.testing.assert_array_equal(y, np.zeros(2))
        np.testing.assert_array_equal(jac, np.zeros((2, 2)))
        np.testing.assert_array_equal(empty.predict(np.zeros((3, 2))), np.zeros((3, 2)))

        # Duplicates: the mean, slope 0.
        dup = _filled(
            np.tile([0.5, 0.5], (5, 1)),
            [[1.0], [2.0], [3.0], [4.0], [6.0]],
            neighbours=5,
            nearest_fallback=False,
        )
        y, jac = dup.value_and_jacobian(q)
        np.testing.assert_allclose(y, [3.2], rtol=1e-14)
        np.testing.assert_array_equal(jac, np.zeros((1, 2)))

        # Collinear inputs x1 = 0.3 x0 + 0.1 with y = 3 x0 + 1: exact on the line, with the
        # minimum-norm slope 3 (1, 0.3) / 1.09 (the gradient component along the line only).
        t = np.linspace(-1.0, 1.0, 9)
        col = _filled(
            np.column_stack([t, 0.3 * t + 0.1]), 3 * t + 1, neighbours=9, nearest_fallback=False
        )
        y, jac = col.value_and_jacobian(np.array([0.1, 0.13]))
        np.testing.assert_allclose(y, [1.3], atol=1e-12)
        np.testing.assert_allclose(jac, [[3 / 1.09, 0.9 / 1.09]], atol=1e-10)

        # Fewer samples (2) than parameters (3): finite, the mean at the midpoint.
        two = _filled(
            [[0.0, 0.0], [1.0, 1.0]],
            [[1.0], [3.0]],
            memory_size=5,
            neighbours=3,
            nearest_fallback=False,
        )
        y, jac = two.value_and_jacobian(np.array([0.5, 0.5]))
        np.testing.assert_allclose(y, [2.0], atol=1e-12)
        np.testing.assert_allclose(jac, [[1.0, 1.0]], atol=1e-12)
        assert np.isfinite(two.value(np.array([3.0, -1.0]))).all()

        # Updates on degenerate memories stay finite too.
        for llr in (empty, dup, col, two):
            for _ in range(3):
                llr.update(q, 1.0, np.ones(llr.out_dim))
            assert np.isfinite(llr.outputs).all() and np.isfinite(llr.scores).all()


# --------------------------------------------------------------------------- update


def test_update_semantics_hand_computed_distance_score() -> None:
    llr = _filled(
        [[0.0], [1.0], [2.0], [4.0]],
        [[0.0], [2.0], [1.0], [5.0]],
        memory_size=5,
        neighbours=2,
        learning_rate=0.1,
        trace_decay=0.5,
        score_smoothing=0.9,
    )
    llr.load_state_dict({**llr.state_dict(), "scores": np.ones(4), "traces": [0, 0, 0.4, 0]})

    # Neighbours of 1.5: rows 1 and 2 (distance 0.5 each, a tie); exact line, f = 1.5.
    llr.update(np.array([1.5]), 1.0, 3.0)
    assert llr.fill == 5
    np.testing.assert_array_equal(llr.inputs[:, 0], [0.0, 1.0, 2.0, 4.0, 1.5])
    np.testing.assert_allclose(llr.outputs[:, 0], [0.0, 2.1, 1.1, 5.0, 3.1], atol=1e-12)
    np.testing.assert_allclose(llr.scores, [1.0, 0.95, 0.95, 1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(llr.traces, [0.0, 1.0, 1.0, 0.0, 1.0], atol=1e-15)

    # Full memory. Neighbours of 3.2: row 3 (0.8) and row 2 (1.2); the new sample replaces
    # the lowest score, row 4 (0.5).
    llr.update(np.array([3.2]), -2.0, 0.0)
    assert llr.fill == 5
    np.testing.assert_array_equal(llr.inputs[:, 0], [0.0, 1.0, 2.0, 4.0, 3.2])
    np.testing.assert_allclose(llr.outputs[:, 0], [0.0, 2.0, 0.9, 4.8, -0.2], atol=1e-12)
    np.testing.assert_allclose(llr.scores, [1.0, 0.95, 0.975, 0.98, 1.0], atol=1e-12)
    np.testing.assert_allclose(llr.traces, [0.0, 0.5, 1.0, 1.0, 1.0], atol=1e-15)


def test_update_semantics_hand_computed_residual_score() -> None:
    llr = _filled(
        [[0.0], [1.0], [2.0]],
        [[0.0], [2.0], [1.0]],
        memory_size=4,
        neighbours=3,
        learning_rate=0.5,
        score="residual",
        score_smoothing=0.5,
    )
    llr.load_state_dict({**llr.state_dict(), "scores": np.ones(3)})

    # OLS line through (0,0), (1,2), (2,1): 1 + 0.5 (x - 1); fitted 0.5, 1, 1.5; f(1) = 1.
    llr.update(np.array([1.0]), 2.0, 4.0)
    np.testing.assert_array_equal(llr.inputs[:, 0], [0.0, 1.0, 2.0, 1.0])
    np.testing.assert_allclose(llr.outputs[:, 0], [1.5, 2.0, 2.5, 5.0], atol=1e-12)
    np.testing.assert_allclose(llr.scores, [0.625, 1.0, 0.625, 9.0], atol=1e-12)
    np.testing.assert_allclose(llr.traces, [1.0, 1.0, 1.0, 1.0])

    # Neighbours of 1.9: row 2 (0.1), rows 1 and 3 (0.9, tie). Fit: 19/6 - (x - 4/3);
    # fitted 2.5, 3.5, 3.5, f(1.9) = 2.6. Smoothed scores 0.3125, 1.625, 5.625; row 2 has the
    # lowest score and is replaced by (1.9, 2.0) with score (2.6 - 2)^2.
    llr.update(np.array([1.9]), 0.0, 2.0)
    np.testing.assert_array_equal(llr.inputs[:, 0], [0.0, 1.0, 1.9, 1.0])
    np.testing.assert_allclose(llr.outputs[:, 0], [1.5, 3.5, 2.0, 3.5], atol=1e-12)
    np.testing.assert_allclose(llr.scores, [0.625, 1.625, 0.36, 5.625], atol=1e-12)
    np.testing.assert_allclose(llr.traces, [0.0, 1.0, 1.0, 1.0])


def test_update_fallback_marks_only_the_nearest_neighbour() -> None:
    llr = _filled(
        [[0.0], [1.0], [2.0]],
        [[0.0], [2.0], [1.0]],
        memory_size=5,
        neighbours=2,
        learning_rate=1.0,
        score_smoothing=0.5,
    )
    llr.update(np.array([3.0]), 0.5, 7.0)  # outside: nearest is row 2 (distance 1)
    np.testing.assert_allclose(llr.outputs[:, 0], [0.0, 2.0, 1.5, 7.5])
    np.testing.assert_allclose(llr.scores, [0.0, 0.0, 0.5, 1.0])
    np.testing.assert_allclose(llr.traces, [0.0, 0.0, 1.0, 1.0])


def test_libacrl_update_raises_nearby_value_by_alpha_times_error() -> None:
    rng = np.random.default_rng(4)
    a = np.array([0.7, -1.3])
    xs = rng.uniform(-1.0, 1.0, (200, 2))
    llr = _filled(
        xs,
        xs @ a + 0.2,
        memory_size=2000,
        neighbours=15,
        learning_rate=0.3,
        distance_weights=[1.0, 0.1],
        angle_dims=[True, False],
    )
    x = np.array([0.05, -0.1])
    q = x + np.array([1e-4, -2e-4])
    far = np.array([-0.9, 0.9])
    v_q, v_far = llr.value(q), llr.value(far)
    llr.update(x, 5.0, llr.value(x))
    assert llr.fill == 201
    np.testing.assert_allclose(llr.value(q) - v_q, [1.5], atol=1e-9)
    np.testing.assert_allclose(llr.value(far), v_far, atol=1e-12)


def test_memory_never_exceeds_its_size_and_replaces_the_lowest_score() -> None:
    rng = np.random.default_rng(5)
    llr = LLR(2, 1, memory_size=30, neighbours=5, learning_rate=0.1, trace_decay=0.9)
    for i in range(100):
        x = rng.uniform(-1, 1, 2)
        llr.update(x, 0.1, float(i))
        assert llr.fill == min(i + 1, 30)
        assert llr.inputs.shape == (llr.fill, 2)
        assert any(np.array_equal(row, x) for row in llr.inputs)

    # Rows 1 and 2 are far from the query and share the lowest score: row 1 is replaced
    # (lowest index on ties); the neighbours' scores (rows 0, 3, 4) only grow.
    xs = [[0.0, 0.0], [9.0, 9.0], [-9.0, 9.0], [0.2, 0.1], [0.1, 0.3]]
    small = _filled(xs, [[1.0]] * 5, neighbours=3, learning_rate=0.0)
    small.load_state_dict({**small.state_dict(), "scores": [0.3, 0.1, 0.1, 0.15, 0.2]})
    x = np.array([0.1, 0.1])
    small.update(x, 0.0, 4.0)
    assert small.fill == 5
    np.testing.assert_array_equal(small.inputs[1], x)
    np.testing.assert_array_equal(small.outputs[:, 0], [1.0, 4.0, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(small.inputs[2], [-9.0, 9.0])


@pytest.mark.slow
def test_output_bounds_clip_stored_outputs() -> None:
    llr = LLR(
        1,
        2,
        memory_size=10,
        neighbours=2,
        learning_rate=1.0,
        output_bounds=([-1.0, -2.0], [1.0, 2.0]),
    )
    llr.update(np.array([0.0]), 0.0, [5.0, -5.0])
    np.testing.assert_array_equal(llr.outputs, [[1.0, -2.0]])
    llr.update(np.array([1.0]), [-3.0, 3.0], [0.5, 0.5])  # the step pushes both rows
    np.testing.assert_array_equal(llr.outputs, [[-1.0, 1.0], [-1.0, 2.0]])
    # Queries are not clipped: linear extrapolation may leave the bounds.
    free = _filled(
        [[0.0], [1.0]],
        [[0.0, 0.0], [1.0, 1.0]],
        memory_size=4,
        neighbours=2,
        nearest_fallback=False,
        output_bounds=(-1.0, 1.0),
    )
    np.testing.assert_allclose(free.value(np.array([3.0])), [3.0, 3.0])


def test_reset_traces_and_reset() -> None:
    llr = LLR(2, 1, memory_size=10, neighbours=3, learning_rate=0.5, trace_decay=1.0)
    for x in np.random.default_rng(6).uniform(-1, 1, (6, 2)):
        llr.update(x, 0.0, 1.0)
    assert llr.traces.min() == 1.0
    llr.reset_traces()
    np.testing.assert_array_equal(llr.traces, np.zeros(6))
    before = llr.outputs.copy()
    llr.update(np.array([5.0, 5.0]), 1.0, 0.0)  # fallback: only the nearest and the new row
    assert (llr.outputs[:6] != before).sum() == 1
    llr.reset()
    assert llr.fill == 0
    np.testing.assert_array_equal(llr.value(np.zeros(2)), [0.0])


# --------------------------------------------------------------------------- batching, state


def test_predict_equals_single_values() -> None:
    rng = np.random.default_rng(7)
    xs = np.column_stack([rng.uniform(-math.pi, math.pi, 150), rng.uniform(-2, 2, 150)])
    ys = np.column_stack([np.sin(xs[:, 0]) * xs[:, 1], xs[:, 1] ** 3])
    llr = _filled(xs, ys, neighbours=8, angle_dims=[True, False], distance_weights=[1, 0.3])
    queries = np.column_stack([rng.uniform(-4, 4, 60), rng.uniform(-3, 3, 60)])
    batch = llr.predict(queries)
    assert batch.shape == (60, 2)
    np.testing.assert_array_equal(batch, np.stack([llr.value(q) for q in queries]))
    assert llr.predict(np.zeros((0, 2))).shape == (0, 2)
    values, jacobians = llr.predict_and_jacobians(queries)
    singles = [llr.value_and_jacobian(q) for q in queries]
    np.testing.assert_array_equal(values, batch)
    np.testing.assert_array_equal(jacobians, np.stack([j for _, j in singles]))
    assert llr.predict_and_jacobians(np.zeros((0, 2)))[1].shape == (0, 2, 2)


def test_state_dict_round_trip() -> None:
    rng = np.random.default_rng(8)
    kw = dict(
        memory_size=40,
        neighbours=6,
        learning_rate=0.2,
        trace_decay=0.7,
        angle_dims=[False, True, False],
    )
    llr = LLR(3, 2, **kw)
    for x in rng.uniform(-4, 4, (60, 3)):
        llr.update(x, rng.normal(size=2), rng.normal(size=2))
    state = llr.state_dict()
    assert set(state) == {"inputs", "outputs", "scores", "traces", "fill"}
    copy = LLR(3, 2, **kw)
    copy.load_state_dict({name: np.array(v) for name, v in state.items()})
    queries = rng.uniform(-4, 4, (30, 3))
    np.testing.assert_array_equal(copy.predict(queries), llr.predict(queries))
    for name in ("inputs", "outputs", "scores", "traces"):
        np.testing.assert_array_equal(getattr(copy, name), getattr(llr, name))
    for target in (llr, copy):
        target.update(queries[0], [0.3, -0.1], [1.0, 2.0])
    np.testing.assert_array_equal(copy.outputs, llr.outputs)
    with pytest.raises(ValueError, match="inputs"):
        copy.load_state_dict({**state, "inputs": np.zeros((int(state["fill"]), 2))})
    with pytest.raises(ValueError, match="fill"):
        copy.load_state_dict({**state, "fill": np.array(41)})


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(memory_size=0), "memory_size"),
        (dict(memory_size=-3), "memory_size"),
        (dict(memory_size=2.5), "memory_size"),
        (dict(memory_size=10, neighbours=11), "neighbours"),
        (dict(neighbours=2), "neighbours"),
        (dict(distance_weights=[1.0, 1.0, 1.0]), "distance_weights"),
        (dict(distance_weights=[1.0, -0.1]), "distance_weights"),
        (dict(distance_weights=[1.0, np.nan]), "distance_weights"),
        (dict(score="random"), "score"),
        (dict(score_smoothing=1.5), "score_smoothing"),
        (dict(learning_rate=-1.0), "learning_rate"),
        (dict(trace_decay=2.0), "trace_decay"),
        (dict(angle_dims=[True]), "angle_dims"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict, name: str) -> None:
    args = dict(memory_size=50, neighbours=5, learning_rate=0.1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        LLR(2, 1, **args)


def test_bad_call_arguments() -> None:
    llr = LLR(2, 1, memory_size=10, neighbours=3, learning_rate=0.1)
    llr.update(np.array([0.0, 0.0]), 0.0, 1.0)
    before = llr.state_dict()
    with pytest.raises(ValueError, match="input of shape"):
        llr.value(np.zeros(3))
    with pytest.raises(ValueError, match="input of shape"):
        llr.value_and_jacobian(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="input must be finite"):
        llr.value_and_jacobian(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="input must be finite"):
        llr.value([0.0, np.inf])
    with pytest.raises(ValueError, match="input must be finite"):
        llr.update(np.array([0.0, np.nan]), 0.0, 1.0)
    with pytest.raises(ValueError, match="error must be finite"):
        llr.update(np.array([0.0, 1.0]), np.nan, 1.0)
    with pytest.raises(ValueError, match="target must be finite"):
        llr.update(np.array([0.0, 1.0]), 0.0, np.array([np.inf]))
    with pytest.raises(ValueError, match="batch of shape"):
        llr.predict(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="finite"):
        llr.predict(np.array([[0.0, 1.0], [np.nan, 0.0]]))
    after = llr.state_dict()
    for name in before:  # failed calls leave the memory untouched
        np.testing.assert_array_equal(after[name], before[name])
    # Other array-likes are accepted.
    np.testing.assert_array_equal(llr.value([0.0, 0.0]), llr.value(np.zeros(2, np.float32)))


# --------------------------------------------------------------------------- search details


def test_distance_ties_go_to_the_lower_row() -> None:
    llr = _filled(
        [[-1.0], [1.0], [-1.0], [1.0], [3.0]],
        [[0.0], [10.0], [20.0], [30.0], [40.0]],
        memory_size=6,
        neighbours=2,
        nearest_fallback=False,
    )
    # Rows 0-3 all lie at distance 1 from 0: rows 0 and 1 are the neighbours.
    np.testing.assert_allclose(llr.value(np.array([0.0])), [5.0], atol=1e-12)
    fb = _filled([[-1.0], [1.0], [-1.0]], [[0.0], [10.0], [20.0]], neighbours=2)
    np.testing.assert_array_equal(fb.value(np.array([-2.0])), [0.0])  # nearest: row 0


def test_query_on_the_box_edge_falls_back() -> None:
    llr = _filled([[0.0], [1.0], [2.0]], [[0.0], [2.0], [1.0]], neighbours=2)
    # Neighbours of 1.0: rows 1 (D = 0) and 0 (D = -1): not strictly inside.
    y, jac = llr.value_and_jacobian(np.array([1.0]))
    np.testing.assert_array_equal(y, [2.0])
    np.testing.assert_array_equal(jac, [[0.0]])
    y, jac = llr.value_and_jacobian(np.array([0.9]))  # rows 1 and 0, strictly inside
    np.testing.assert_allclose(y, [1.8], atol=1e-12)
    np.testing.assert_allclose(jac, [[2.0]], atol=1e-12)


def test_neighbours_match_brute_force_with_many_ties() -> None:
    # Inputs on a coarse grid give many equal distances; with a large memory the search
    # runs its threshold pre-pass. The neighbours are the rows whose trace an update sets.
    rng = np.random.default_rng(9)
    xs = rng.integers(-6, 7, (1500, 2)) * np.array([0.5, 1.0])
    llr = _filled(
        xs,
        rng.normal(size=(1500, 1)),
        memory_size=1600,
        neighbours=12,
        nearest_fallback=False,
        distance_weights=[1.0, 0.5],
        angle_dims=[True, False],
    )
    for q in np.column_stack([rng.integers(-8, 9, 40) * 0.25, rng.integers(-8, 9, 40) * 0.5]):
        expected = set(_brute_neighbours(llr, q)) | {llr.fill}
        llr.update(q, 0.0, 0.0)
        assert set(np.flatnonzero(llr.traces == 1.0)) == expected


def test_new_sample_score_in_an_empty_memory() -> None:
    llr = LLR(2, 1, memory_size=5, neighbours=3, learning_rate=0.0)
    llr.update(np.array([3.0, -4.0]), 0.0, 1.0)
    np.testing.assert_allclose(llr.scores, [5.0])  # ||x||
    res = LLR(2, 2, memory_size=5, neighbours=3, learning_rate=0.0, score="residual")
    res.update(np.array([3.0, -4.0]), 0.0, [1.0, 2.0])
    np.testing.assert_allclose(res.scores, [5.0])  # ||f(x) - target||^2 with f = 0


def test_near_collinear_neighbours_get_no_slope_across_their_line():
    """Samples along one line with 1e-9 jitter across it: the cut-off ignores that direction."""
    rng = np.random.default_rng(0)
    t = rng.uniform(-1, 1, 30)
    xs = np.column_stack((t, 2.0 * t + 1e-9 * rng.normal(size=30)))
    ys = 3.0 * t + 1e-6 * rng.normal(size=30)  # output noise that a naive fit would amplify
    for rcond, bounded in ((1e-5, True), (0.0, False)):
        llr = LLR(2, memory_size=30, neighbours=30, learning_rate=0.0, rcond=rcond)
        for x, y in zip(xs, ys, strict=True):
            llr.update(x, 0.0, y)
        _, jac = llr.value_and_jacobian(np.array([0.05, 0.1]))
        assert (np.abs(jac).max() < 10.0) == bounded, jac
    with pytest.raises(ValueError, match="rcond"):
        LLR(2, memory_size=30, neighbours=30, learning_rate=0.0, rcond=1.0)


@pytest.mark.parametrize("fallback", [True, False])
def test_update_after_a_query_at_the_same_input_reuses_it_with_the_same_result(fallback):
    rng = np.random.default_rng(5)

    def make() -> LLR:
        return LLR(
            2,
            2,
            memory_size=60,
            neighbours=6,
            learning_rate=0.3,
            trace_decay=0.6,
            distance_weights=(1.0, 0.1),
            angle_dims=(True, False),
            nearest_fallback=fallback,
        )

    fresh, reusing = make(), make()
    for i in range(150):
        x = np.array([rng.uniform(-math.pi, math.pi), rng.uniform(-5, 5)])
        other = np.array([rng.uniform(-math.pi, math.pi), rng.uniform(-5, 5)])
        error, target = rng.normal(size=2), rng.normal(size=2)
        fresh.update(x, error, target)
        fresh.update(other, error, target)
        if i % 2:
            reusing.predict(np.stack((other, x)))  # the last query was at x: reused
        else:
            reusing.value(other)  # stale after the update at x: not reused
        reusing.update(x, error, target)
        reusing.update(other, error, target)
    for key, value in fresh.state_dict().items():
        np.testing.assert_array_equal(reusing.state_dict()[key], value)


def test_update_towards_is_an_update_by_the_prediction_error():
    rng = np.random.default_rng(2)
    kw = dict(memory_size=30, neighbours=5, learning_rate=0.4, nearest_fallback=False)
    by_hand, towards = LLR(3, 2, **kw), LLR(3, 2, **kw)
    for _ in range(80):
        x, target = rng.normal(size=3), rng.normal(size=2)
        by_hand.update(x, target - by_hand.value(x), target)
        towards.value(rng.normal(size=3))  # a query elsewhere: no reuse
        towards.update_towards(x, target)
    for key, value in by_hand.state_dict().items():
        np.testing.assert_array_equal(towards.state_dict()[key], value)


@pytest.mark.slow
@pytest.mark.parametrize("fallback", [True, False])
@pytest.mark.parametrize("memory_size,neighbours", [(12, 5), (40, 4), (200, 8)])
def test_neighbour_cache_never_changes_a_result(memory_size, neighbours, fallback):
    """Cached neighbour lists are repaired on every insertion, so every query and update
    gives bit for bit what a fresh search gives. Three probes, queried every step, stay in
    the cache for many updates while updates next to them replace their neighbours;
    inputs on a coarse grid make exact duplicates and distance ties."""
    rng = np.random.default_rng(memory_size + neighbours)
    kw = dict(
        memory_size=memory_size,
        neighbours=neighbours,
        learning_rate=0.3,
        trace_decay=0.5,
        distance_weights=(1.0, 0.5),
        angle_dims=(True, False),
        nearest_fallback=fallback,
    )
    fresh, cached = LLR(2, 2, cache_size=0, **kw), LLR(2, 2, cache_size=16, **kw)
    grid = np.array([[a, w] for a in np.linspace(-math.pi, math.pi, 9)[:-1] for w in range(-3, 4)])
    probes = grid[[0, 20, 41]]
    for step in range(600):
        x = probes[step % 3] + rng.integers(-2, 3, size=2) * (math.pi / 4, 1.0)
        if rng.random() < 0.3:
            x = x + rng.normal(0, 0.2, 2)
        for q in probes:
            for a, b in zip(fresh.value_and_jacobian(q), cached.value_and_jacobian(q), strict=True):
                np.testing.assert_array_equal(b, a)
        if step % 50 == 0:  # a batch elsewhere replaces one probe's entry
            np.testing.assert_array_equal(cached.predict(grid[5:7]), fresh.predict(grid[5:7]))
        error, target = rng.normal(size=2), rng.normal(size=2)
        fresh.update(x, error, target)
        cached.update(x, error, target)
    for key, value in fresh.state_dict().items():
        np.testing.assert_array_equal(cached.state_dict()[key], value)


def test_lowest_score_row_is_the_first_minimum() -> None:
    from mlac.approximators.llr._kernels import _lowest_score_row

    rng = np.random.default_rng(3)
    for n in [*range(1, 40), 2000]:
        for _ in range(20):
            scores = np.round(rng.random(n), 1)  # many ties
            assert _lowest_score_row(scores) == int(np.argmin(scores))


def _cache_entries_are_exact(llr: LLR) -> bool:
    """Every live cache entry holds the first L rows of the full (distance, row) order."""
    from mlac.approximators.llr import _kernels as kernels

    meta, fill, k = llr._meta, llr.fill, llr.neighbours
    kc = kernels.list_size(k)
    cache = kernels.views(llr._ws, meta).cache
    for e in range(meta[kernels.META_ENTRIES]):
        base = meta[kernels.META_CACHE_AT] + e * (kc + 1)
        length = meta[base]
        if length < 0:
            continue
        q = cache[e, : llr.in_dim]
        diff = np.abs(llr.inputs - q)
        diff[:, llr.angle_dims] = np.minimum(diff, 2 * math.pi - diff)[:, llr.angle_dims]
        dist = diff @ llr.distance_weights
        order = np.lexsort((np.arange(fill), dist))[:length]
        if length < min(fill, k) or not np.array_equal(meta[base + 1 : base + 1 + length], order):
            return False
    return True


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_neighbour_cache_under_random_settings_and_operations(seed):
    """Random sizes, weights (some zero), angles, scores, trace decays and bounds; queries,
    batches, query-then-update, updates towards a target, resets, (truncated) loads: the
    cached LLR equals the uncached one after every operation and its entries stay exact."""
    rng = np.random.default_rng(seed)
    d, m = int(rng.integers(1, 4)), int(rng.integers(1, 3))
    n_mem = int(rng.integers(d + 1, 30))
    angle = rng.random(d) < 0.5
    kw = dict(
        memory_size=n_mem,
        neighbours=int(rng.integers(d + 1, n_mem + 1)),
        learning_rate=0.3,
        trace_decay=float(rng.choice([0.0, 0.5, 1.0])),
        distance_weights=rng.choice([0.0, 0.5, 1.0], size=d),
        angle_dims=angle,
        nearest_fallback=bool(rng.random() < 0.5),
        score=str(rng.choice(["distance", "residual"])),
        output_bounds=None if rng.random() < 0.5 else (-1.0, 1.0),
    )
    fresh, cached = (
        LLR(d, m, cache_size=0, **kw),
        LLR(d, m, cache_size=int(rng.choice([1, 3, 8])), **kw),
    )
    step = np.where(angle, math.pi / 4, 1.0)

    def point() -> np.ndarray:
        x = rng.integers(-2, 3, size=d) * step
        return x + rng.normal(0, 0.3, d) if rng.random() < 0.2 else x

    for _ in range(150):
        op = rng.random()
        if op < 0.3:
            x = point()
            for a, b in zip(fresh.value_and_jacobian(x), cached.value_and_jacobian(x), strict=True):
                np.testing.assert_array_equal(b, a)
        elif op < 0.4:
            xs = np.stack([point() for _ in range(3)])
            for a, b in zip(
                fresh.predict_and_jacobians(xs), cached.predict_and_jacobians(xs), strict=True
            ):
                np.testing.assert_array_equal(b, a)
        elif op < 0.93:
            x, target = point(), rng.normal(size=m).round(1)
            if rng.random() < 0.5:  # a query first: the update reuses it
                np.testing.assert_array_equal(cached.value(x), fresh.value(x))
            if rng.random() < 0.3:
                fresh.update_towards(x, target)
                cached.update_towards(x, target)
            else:
                error = rng.normal(size=m).round(1)
                fresh.update(x, error, target)
                cached.update(x, error, target)
        elif op < 0.96:
            fresh.reset()
            cached.reset()
        else:
            state = fresh.state_dict()
            keep = int(rng.integers(0, state["fill"] + 1))
            state = {key: v[:keep] if key != "fill" else np.array(keep) for key, v in state.items()}
            fresh.load_state_dict(state)
            cached.load_state_dict(state)
        for key, value in fresh.state_dict().items():
            np.testing.assert_array_equal(cached.state_dict()[key], value)
        assert _cache_entries_are_exact(cached)


def test_copies_and_pickles_are_independent_working_llrs():
    import copy
    import pickle

    llr = LLR(2, 1, memory_size=10, neighbours=3, learning_rate=0.5)
    for x in np.random.default_rng(0).normal(size=(12, 2)):
        llr.update(x, 0.1, 1.0)
    for clone in (copy.deepcopy(llr), pickle.loads(pickle.dumps(llr))):
        clone.update(np.array([9.0, 9.0]), 0.0, 2.0)
        assert clone.state_dict()["inputs"].tolist().count([9.0, 9.0]) == 1
        assert [9.0, 9.0] not in llr.state_dict()["inputs"].tolist()
        np.testing.assert_array_equal(clone.inputs, clone.state_dict()["inputs"])


def test_adjust_moves_only_the_neighbours_outputs_and_stores_nothing():
    """``adjust`` (replayed or imagined transitions): the k neighbours' stored outputs move
    by rate * error, clipped; the fill, inputs, scores and traces stay as they were."""
    from mlac.errors import NonFiniteError

    rng = np.random.default_rng(7)
    llr = LLR(2, 1, memory_size=50, neighbours=5, learning_rate=0.5, trace_decay=0.8,
              output_bounds=(-1.0, 1.0))  # fmt: skip
    for x in rng.uniform(-1, 1, (40, 2)):
        llr.update(x, 0.1, float(rng.uniform(-0.9, 0.9)))
    before = {key: value.copy() for key, value in llr.state_dict().items()}
    x = np.array([0.1, -0.2])
    llr.value(x)  # the search adjust reuses
    rows = _k.views(llr._ws, llr._meta).ni[:5].copy()
    llr.adjust(x, 0.4, 0.5)
    after = llr.state_dict()
    for key in ("inputs", "scores", "traces", "fill"):
        np.testing.assert_array_equal(after[key], before[key])
    moved = np.flatnonzero(after["outputs"][:, 0] != before["outputs"][:, 0])
    assert set(moved) <= set(rows) and len(moved) > 0
    expected = np.clip(before["outputs"][rows, 0] + 0.2, -1.0, 1.0)
    np.testing.assert_array_equal(after["outputs"][rows, 0], expected)
    with pytest.raises(NonFiniteError, match="error must be finite"):
        llr.adjust(x, np.nan, 0.5)
    np.testing.assert_array_equal(llr.state_dict()["outputs"], after["outputs"])
