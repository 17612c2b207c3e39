"""Tests of the normalized RBF approximator (eqs. (6)-(7), Sec. IV-A and V of the paper)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mlac.approximators.base import Approximator
from mlac.approximators.rbf.fast import RBF

PI = math.pi


def pendulum_rbf(**kw) -> RBF:
    """The paper's actor/critic grid: 15 x 10 over [-pi, pi] x [-8pi, 8pi]."""
    kw.setdefault("learning_rate", 0.1)
    kw.setdefault("angle_dims", [True, False])
    return RBF([15, 10], [-PI, -8 * PI], [PI, 8 * PI], **kw)


def process_rbf(out_dim: int = 2, **kw) -> RBF:
    """The paper's process model grid over (phi, phidot, u)."""
    kw.setdefault("learning_rate", 0.1)
    kw.setdefault("angle_dims", [True, False, False])
    return RBF([7, 6, 5], [-PI, -8 * PI, -3.0], [PI, 8 * PI, 3.0], out_dim=out_dim, **kw)


def brute_features(rbf: RBF, x: np.ndarray) -> np.ndarray:
    """Eqs. (6)-(7) computed directly over all centres (no wrapping)."""
    e = -0.5 * ((x - rbf.centres) ** 2 * rbf.precision).sum(axis=1)
    g = np.exp(e - e.max())
    return g / g.sum()


def random_theta(rbf: RBF, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    theta = rng.normal(size=(rbf.n_features, rbf.out_dim))
    rbf.load_state_dict({"theta": theta, "traces": np.zeros(rbf.n_features)})


def test_is_an_approximator():
    rbf = pendulum_rbf()
    assert isinstance(rbf, Approximator)
    assert rbf.in_dim == 2 and rbf.out_dim == 1 and rbf.n_features == 150
    np.testing.assert_array_equal(rbf.value(np.zeros(2)), [0.0])  # theta starts at 0


@pytest.mark.parametrize("make", [pendulum_rbf, process_rbf])
def test_features_nonnegative_sum_to_one_and_match_eq6(make):
    rbf = make()
    rng = np.random.default_rng(1)
    lo, hi = rbf.lower, rbf.upper
    points = list(rng.uniform(lo - 1.0, hi + 1.0, size=(50, rbf.in_dim)))
    far = np.zeros(rbf.in_dim)
    far[1] = 1e3  # omega = 1e3: every unnormalized Gaussian underflows
    points += [far, -far, np.full(rbf.in_dim, -1e4), np.full(rbf.in_dim, 1e6)]
    for x in points:
        phi = rbf.features(x)
        assert phi.shape == (rbf.n_features,)
        assert np.all(np.isfinite(phi)) and np.all(phi >= 0.0)
        assert phi.sum() == pytest.approx(1.0, abs=1e-12)
    raw = make(wrap_angles=False)
    for x in points[:50]:
        np.testing.assert_allclose(raw.features(x), brute_features(raw, x), atol=1e-14)
    # Far outside, the nearest corner centre takes (almost) all the weight.
    phi = rbf.features(far)
    nearest = np.argmin(((far - rbf.centres) ** 2 * rbf.precision).sum(axis=1))
    assert np.argmax(phi) == nearest


@pytest.mark.parametrize("isect", [0.1, 0.5, 0.6, 0.9, 0.99])
@pytest.mark.parametrize("counts", [(2, 3), (15, 10), (20, 10), (4, 7, 10)])
def test_width_gives_isect_at_midpoint(isect, counts):
    d = len(counts)
    lower = np.linspace(-1.0, -3.0, d)
    upper = np.linspace(2.0, 5.0, d)
    rbf = RBF(counts, lower, upper, isect=isect, learning_rate=0.0)
    spacing = (upper - lower) / (np.asarray(counts) - 1)
    np.testing.assert_allclose(rbf.widths, spacing / math.sqrt(-8 * math.log(isect)), rtol=1e-14)
    np.testing.assert_allclose(rbf.precision, 1.0 / rbf.widths**2, rtol=1e-12)
    c = rbf.centres
    for j in range(d):
        # Two neighbouring centres along dimension j: features 0 and stride_j.
        stride = int(np.prod(counts[:j]))
        c0, c1 = c[0], c[stride]
        assert c1[j] - c0[j] == pytest.approx(spacing[j])
        mid = 0.5 * (c0 + c1)
        for ci in (c0, c1):
            g = math.exp(-0.5 * np.sum(rbf.precision * (mid - ci) ** 2))  # eq. (7)
            assert g == pytest.approx(isect, rel=1e-12)


def _central_diff(f, x: np.ndarray, h: float) -> np.ndarray:
    cols = []
    for j in range(x.shape[0]):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize(
    "make, out_dim",
    [(pendulum_rbf, 1), (pendulum_rbf, 2), (process_rbf, 1), (process_rbf, 2)],
)
def test_value_and_jacobian_match_finite_differences(make, out_dim):
    rbf = make(out_dim=out_dim)
    random_theta(rbf, seed=out_dim)
    rng = np.random.default_rng(2)
    theta = rbf.theta
    for _ in range(15):
        # Stay inside (-pi, pi) in the angle so the wrap is smooth along the differences.
        x = rng.uniform(rbf.lower * 0.95, rbf.upper * 0.95)
        y, jac = rbf.value_and_jacobian(x)
        assert y.shape == (out_dim,) and jac.shape == (out_dim, rbf.in_dim)
        np.testing.assert_allclose(y, brute_features(rbf, x) @ theta, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(rbf.value(x), y, rtol=1e-14, atol=1e-15)
        fd = _central_diff(rbf.value, x, h=1e-5)
        np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-8 * np.abs(fd).max())
        # The paper's gradient formula written out over all features.
        phi = brute_features(rbf, x)
        a_dx = rbf.precision * (x - rbf.centres)  # A (x - c_i), (n_features, in_dim)
        dphi = -phi[:, None] * (a_dx - phi @ a_dx)
        np.testing.assert_allclose(jac, theta.T @ dphi, rtol=1e-9, atol=1e-12)


def test_jacobian_far_outside_grid_is_finite():
    rbf = pendulum_rbf()
    random_theta(rbf)
    x = np.array([0.5, 1e3])
    y, jac = rbf.value_and_jacobian(x)
    assert np.all(np.isfinite(y)) and np.all(np.isfinite(jac))
    fd = _central_diff(rbf.value, x, h=1e-4)
    np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-9)


def test_centres_grid_order_and_end_points():
    rbf = RBF([3, 4, 2], [-1.0, 0.0, 10.0], [1.0, 3.0, 20.0], learning_rate=0.1)
    c = rbf.centres
    assert c.shape == (24, 3) and rbf.n_features == 24
    np.testing.assert_array_equal(c[0], [-1.0, 0.0, 10.0])
    np.testing.assert_array_equal(c[-1], [1.0, 3.0, 20.0])
    np.testing.assert_array_equal(c[:3, 0], [-1.0, 0.0, 1.0])  # first dimension fastest
    np.testing.assert_array_equal(c[:3, 1], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(c[[0, 3, 6, 9], 1], [0.0, 1.0, 2.0, 3.0])
    np.testing.assert_array_equal(c[[0, 12], 2], [10.0, 20.0])
    for i in range(24):  # flat index i = n0 + 3 n1 + 12 n2
        n0, n1, n2 = i % 3, (i // 3) % 4, i // 12
        np.testing.assert_allclose(c[i], [-1.0 + n0, float(n1), 10.0 + 10.0 * n2])
    # The paper's outer centres at +-pi and +-8pi, both +-pi present.
    c = pendulum_rbf().centres
    assert set(np.unique(c[:, 0])[[0, -1]]) == {-PI, PI}
    assert set(np.unique(c[:, 1])[[0, -1]]) == {-8 * PI, 8 * PI}
    # The feature of a centre is the largest one at that centre.
    rbf = pendulum_rbf(wrap_angles=False)
    for i in (0, 7, 149):
        assert np.argmax(rbf.features(rbf.centres[i])) == i


def test_update_without_traces():
    rbf = process_rbf(out_dim=2, learning_rate=0.3)
    x = np.array([0.2, -3.0, 1.0])
    error = np.array([0.7, -2.0])
    rbf.update(x, error, np.zeros(2))
    phi = rbf.features(x)
    np.testing.assert_allclose(rbf.theta, 0.3 * np.outer(phi, error), rtol=1e-14)
    np.testing.assert_allclose(rbf.traces, phi, rtol=1e-15)
    # Scalar error and target for one output.
    rbf = pendulum_rbf(learning_rate=0.5)
    x = np.array([1.0, 2.0])
    rbf.update(x, 2.0, 0.0)
    np.testing.assert_allclose(rbf.theta[:, 0], 0.5 * 2.0 * rbf.features(x), rtol=1e-14)
    np.testing.assert_allclose(rbf.value(x), 1.0 * rbf.features(x) @ rbf.features(x))


def test_update_towards_moves_by_the_prediction_error():
    rbf = process_rbf(out_dim=2, learning_rate=0.3)
    x, target = np.array([0.2, -3.0, 1.0]), np.array([0.5, 1.5])
    rbf.update(x, np.array([1.0, -1.0]), target)
    before = rbf.value(x)
    theta = rbf.theta.copy()
    rbf.update_towards(x, target)
    phi = rbf.features(x)
    np.testing.assert_allclose(rbf.theta - theta, 0.3 * np.outer(phi, target - before), atol=1e-14)


@pytest.mark.parametrize("out_dim", [1, 2])
def test_update_with_accumulating_traces_reset_traces_and_reset(out_dim):
    alpha, decay = 0.2, 0.6
    rbf = pendulum_rbf(learning_rate=alpha, trace_decay=decay, out_dim=out_dim)
    x1, x2, x3 = np.array([0.1, 0.0]), np.array([0.5, 3.0]), np.array([-2.0, 10.0])
    e1, e2, e3 = (np.array([1.5, 0.3]), np.array([-0.4, 2.0]), np.array([0.9, -1.0]))
    e1, e2, e3 = e1[:out_dim], e2[:out_dim], e3[:out_dim]
    target = np.zeros(out_dim)
    p1, p2, p3 = rbf.features(x1), rbf.features(x2), rbf.features(x3)
    rbf.update(x1, e1, target)
    rbf.update(x2, e2, target)
    z1 = p1
    z2 = decay * z1 + p2
    theta = alpha * np.outer(z1, e1) + alpha * np.outer(z2, e2)
    np.testing.assert_allclose(rbf.traces, z2, rtol=1e-14)
    np.testing.assert_allclose(rbf.theta, theta, rtol=1e-12, atol=1e-16)

    rbf.reset_traces()
    np.testing.assert_array_equal(rbf.traces, 0.0)
    np.testing.assert_allclose(rbf.theta, theta, rtol=1e-12, atol=1e-16)  # kept
    rbf.update(x3, e3, target)
    np.testing.assert_allclose(rbf.theta, theta + alpha * np.outer(p3, e3), rtol=1e-12, atol=1e-16)

    rbf.reset()
    np.testing.assert_array_equal(rbf.theta, 0.0)
    np.testing.assert_array_equal(rbf.traces, 0.0)
    np.testing.assert_array_equal(rbf.value(x1), np.zeros(out_dim))


def test_update_does_not_change_anything_on_bad_error():
    rbf = pendulum_rbf(trace_decay=0.5)
    rbf.update(np.array([0.1, 0.2]), 1.0, 0.0)
    before = rbf.state_dict()
    with pytest.raises(ValueError, match="error"):
        rbf.update(np.array([0.1, 0.2]), math.nan, 0.0)
    with pytest.raises(ValueError, match="error"):
        rbf.update(np.array([0.1, 0.2]), np.array([1.0, 2.0]), 0.0)
    with pytest.raises(ValueError, match="target"):
        rbf.update(np.array([0.1, 0.2]), 1.0, np.zeros(3))
    with pytest.raises(ValueError, match="input"):
        rbf.update(np.array([0.1, math.inf]), 1.0, 0.0)
    after = rbf.state_dict()
    np.testing.assert_array_equal(after["theta"], before["theta"])
    np.testing.assert_array_equal(after["traces"], before["traces"])


def test_angle_wrapping():
    x = np.array([0.7, 2.0])
    shifted = x + np.array([2 * PI, 0.0])
    wrapped = pendulum_rbf()
    random_theta(wrapped)
    np.testing.assert_allclose(wrapped.value(shifted), wrapped.value(x), rtol=1e-12)
    np.testing.assert_allclose(
        wrapped.value(x - np.array([4 * PI, 0.0])), wrapped.value(x), rtol=1e-12
    )
    np.testing.assert_allclose(wrapped.features(shifted), wrapped.features(x), atol=1e-13)
    raw = pendulum_rbf(wrap_angles=False)
    random_theta(raw)
    assert not np.allclose(raw.value(shifted), raw.value(x), rtol=1e-3)
    np.testing.assert_allclose(raw.value(x), wrapped.value(x), rtol=1e-14)  # same inside
    # Non-angle dimensions are never wrapped.
    assert not np.allclose(wrapped.value(x + np.array([0.0, 2 * PI])), wrapped.value(x), rtol=1e-3)
    # Predictions wrap too.
    ys = wrapped.predict(np.stack([x, shifted]))
    np.testing.assert_allclose(ys, np.stack([wrapped.value(x)] * 2), rtol=1e-12)


@pytest.mark.parametrize("make, out_dim", [(pendulum_rbf, 1), (process_rbf, 2)])
def test_predict_matches_value(make, out_dim):
    rbf = make(out_dim=out_dim)
    random_theta(rbf, seed=5)
    xs = np.random.default_rng(3).uniform(rbf.lower - 1, rbf.upper + 1, size=(40, rbf.in_dim))
    ys = rbf.predict(xs)
    assert ys.shape == (40, out_dim)
    np.testing.assert_array_equal(ys, np.stack([rbf.value(x) for x in xs]))
    assert rbf.predict(np.empty((0, rbf.in_dim))).shape == (0, out_dim)
    values, jacobians = rbf.predict_and_jacobians(xs)
    singles = [rbf.value_and_jacobian(x) for x in xs]
    np.testing.assert_array_equal(values, np.stack([y for y, _ in singles]))
    np.testing.assert_array_equal(jacobians, np.stack([j for _, j in singles]))
    # The generic implementation of the interface gives the same.
    generic = Approximator.predict_and_jacobians(rbf, xs)
    np.testing.assert_array_equal(generic[0], values)
    np.testing.assert_array_equal(generic[1], jacobians)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"n_centres": [15, 1]}, "n_centres"),
        ({"n_centres": [15, 0]}, "n_centres"),
        ({"n_centres": [15, 2.5]}, "n_centres"),
        ({"n_centres": []}, "n_centres"),
        ({"isect": 0.0}, "isect"),
        ({"isect": 1.0}, "isect"),
        ({"isect": 1.5}, "isect"),
        ({"isect": -0.5}, "isect"),
        ({"isect": math.nan}, "isect"),
        ({"lower": [-PI]}, "lower"),
        ({"upper": [PI, 1.0, 2.0]}, "upper"),
        ({"lower": [PI, 0.0]}, "lower"),
        ({"upper": [PI, math.inf]}, "upper"),
        ({"n_centres": [15, 10, 3]}, "lower"),
        ({"learning_rate": -1.0}, "learning_rate"),
        ({"learning_rate": "fast"}, "learning_rate"),
        ({"trace_decay": 1.5}, "trace_decay"),
        ({"out_dim": 0}, "out_dim"),
        ({"angle_dims": [True]}, "angle_dims"),
        ({"wrap_angles": "yes"}, "wrap_angles"),
    ],
)
def test_bad_constructor_arguments(kwargs, name):
    args = {
        "n_centres": [15, 10],
        "lower": [-PI, -8 * PI],
        "upper": [PI, 8 * PI],
        "learning_rate": 0.1,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        RBF(**args)


def test_bad_inputs_at_call():
    rbf = pendulum_rbf()
    for bad in (np.zeros(3), np.zeros((1, 2)), np.zeros(1), 0.5):
        for call in (rbf.value, rbf.value_and_jacobian, rbf.features):
            with pytest.raises(ValueError, match="shape"):
                call(bad)
        with pytest.raises(ValueError, match="shape"):
            rbf.update(bad, 1.0, 0.0)
    for bad in (np.array([math.nan, 0.0]), np.array([0.0, math.inf]), [0.0, -math.inf]):
        for call in (rbf.value, rbf.value_and_jacobian, rbf.features):
            with pytest.raises(ValueError, match="finite"):
                call(bad)
    with pytest.raises(ValueError, match="shape"):
        rbf.predict(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="finite"):
        rbf.predict(np.array([[0.0, 0.0], [math.nan, 0.0]]))
    # Lists, ints and non-contiguous arrays are accepted.
    random_theta(rbf)
    x = np.array([[0.3, 9.0], [1.0, 2.0]])[:, 0]
    assert not x.flags.c_contiguous
    np.testing.assert_array_equal(rbf.value(x), rbf.value(np.array([0.3, 1.0])))
    np.testing.assert_array_equal(rbf.value([0, 1]), rbf.value(np.array([0.0, 1.0])))


def test_state_dict_round_trip():
    rbf = process_rbf(out_dim=2, trace_decay=0.9)
    rng = np.random.default_rng(4)
    for _ in range(5):
        rbf.update(rng.uniform(-1, 1, 3), rng.normal(size=2), np.zeros(2))
    state = rbf.state_dict()
    assert set(state) == {"theta", "traces"}
    assert state["theta"].shape == (rbf.n_features, 2) and state["traces"].shape == (210,)
    x = np.array([0.1, 0.2, 0.3])
    y, jac = rbf.value_and_jacobian(x)

    other = process_rbf(out_dim=2, trace_decay=0.9)
    other.load_state_dict(state)
    y2, jac2 = other.value_and_jacobian(x)
    np.testing.assert_array_equal(y2, y)
    np.testing.assert_array_equal(jac2, jac)
    np.testing.assert_array_equal(other.traces, rbf.traces)
    # The state is a copy: later updates of one leave the other and the dict alone.
    rbf.update(x, np.ones(2), np.zeros(2))
    np.testing.assert_array_equal(other.value(x), y)
    np.testing.assert_array_equal(state["theta"], other.theta)

    with pytest.raises(ValueError, match="theta"):
        other.load_state_dict({"theta": np.zeros((210, 1)), "traces": np.zeros(210)})
    with pytest.raises(ValueError, match="traces"):
        other.load_state_dict({"theta": np.zeros((210, 2)), "traces": np.zeros(209)})
    with pytest.raises(ValueError, match="traces"):
        other.load_state_dict({"theta": np.zeros((210, 2))})
    with pytest.raises(ValueError, match="theta"):
        other.load_state_dict({"theta": np.full((210, 2), math.nan), "traces": np.zeros(210)})
    np.testing.assert_array_equal(other.value(x), y)  # unchanged by the failed loads


def test_output_bounds_stored_not_applied():
    rbf = pendulum_rbf(output_bounds=(-3.0, 3.0), learning_rate=1.0)
    np.testing.assert_array_equal(rbf.output_low, [-3.0])
    np.testing.assert_array_equal(rbf.output_high, [3.0])
    x = np.array([0.0, 0.0])
    for _ in range(50):
        rbf.update(x, 10.0, 0.0)
    assert rbf.value(x)[0] > 3.0  # no clipping, as the reference code
