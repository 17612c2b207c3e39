"""The pendulum plant against the paper's ODE, the tasks against eq. (8), and the registry."""

import math

import numpy as np
import pytest

import envs

J, M, L, B, K, R, G = 1.91e-4, 0.055, 0.042, 3e-6, 0.0536, 9.5, 9.81


def rk4(f, x: np.ndarray, h: float, n: int) -> np.ndarray:
    """n classical Runge-Kutta steps of length h of x' = f(x) (the input held)."""
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def reference_step(x: np.ndarray, u: float, ts: float = 0.03, n: int = 10) -> np.ndarray:
    """One control step of J*phi'' = m g l sin(phi) - (b + K^2/R) phi' + (K/R) u by RK4."""

    def f(s):
        return np.array(
            [s[1], (M * G * L * math.sin(s[0]) - (B + K * K / R) * s[1] + K / R * u) / J]
        )

    return rk4(f, x, ts / n, n)


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def run_episode(env, actions):
    steps = [env.reset()]
    for a in actions:
        steps.append(env.step(np.array([a])))
        if steps[-1].last():
            break
    return steps


def test_plant_matches_reference_ode_with_saturation():
    env = envs.load("pendulum", "swingup")
    rng = np.random.default_rng(0)
    actions = rng.uniform(-5, 5, size=100)
    steps = run_episode(env, actions)
    x = np.array([math.pi, 0.0])
    worst = 0.0
    for k, a in enumerate(actions):
        x_prev = x
        x = reference_step(x, float(np.clip(a, -3, 3)))
        obs = steps[k + 1].observation
        worst = max(worst, abs(wrap(obs["angle"][0] - x[0])), abs(obs["velocity"][0] - x[1]))
        expected_reward = -(
            5 * wrap(x_prev[0]) ** 2 + 0.1 * x_prev[1] ** 2 + np.clip(a, -3, 3) ** 2
        )
        assert steps[k + 1].reward == pytest.approx(expected_reward, rel=1e-9)
    assert worst < 1e-6, worst
    print(f"largest deviation from the reference ODE: {worst:.2e}")
    # The inputs beyond ±3 were really saturated: a run with clipped inputs is identical.
    clipped = run_episode(envs.load("pendulum", "swingup"), np.clip(actions, -3, 3))
    for s1, s2 in zip(steps, clipped, strict=True):
        np.testing.assert_array_equal(s1.observation["angle"], s2.observation["angle"])


def test_episode_is_100_steps_and_truncated():
    env = envs.load("pendulum", "swingup")
    steps = run_episode(env, np.zeros(200))
    assert len(steps) == 101
    assert steps[0].first() and steps[-1].last()
    assert all(s.mid() for s in steps[1:-1])
    assert steps[-1].discount == 1.0
    assert all(s.discount == 1.0 for s in steps[1:])


def test_initial_state_and_first_reward():
    env = envs.load("pendulum", "swingup")
    ts = env.reset()
    assert ts.observation["angle"][0] == pytest.approx(-math.pi)  # pi wrapped to [-pi, pi)
    assert ts.observation["velocity"][0] == 0.0
    ts = env.step(np.array([2.0]))
    assert ts.reward == pytest.approx(-(5 * math.pi**2 + 4.0), rel=1e-12)


def test_task_kwargs_change_weights_initial_state_and_time_limit():
    env = envs.load(
        "pendulum",
        "swingup",
        task_kwargs={
            "time_limit": 0.3,
            "initial_state": (0.5, -1.0),
            "state_weights": (1.0, 2.0),
            "input_weight": 3.0,
        },
    )
    steps = run_episode(env, np.full(50, 0.5))
    assert len(steps) == 11
    assert steps[0].observation["angle"][0] == pytest.approx(0.5)
    assert steps[1].reward == pytest.approx(-(0.25 + 2.0 + 3.0 * 0.25), rel=1e-12)


def test_fewer_sub_steps_trade_accuracy_for_speed():
    fine = run_episode(envs.load("pendulum", "swingup"), np.full(100, 3.0))
    coarse_env = envs.load("pendulum", "swingup", environment_kwargs={"n_sub_steps": 5})
    assert coarse_env.physics.timestep() == pytest.approx(0.006)
    coarse = run_episode(coarse_env, np.full(100, 3.0))
    assert len(coarse) == 101
    pairs = zip(fine, coarse, strict=True)
    dev = max(abs(a.observation["angle"][0] - b.observation["angle"][0]) for a, b in pairs)
    assert 1e-8 < dev < 1e-5  # about 1e-6 rad: a documented speed/accuracy trade-off


def test_balance_is_seeded():
    def trajectory(seed):
        env = envs.load("pendulum", "balance", task_kwargs={"random": seed})
        return [s.observation["angle"][0] for s in run_episode(env, np.zeros(100))]

    assert trajectory(3) == trajectory(3)
    assert trajectory(3) != trajectory(4)
    first = trajectory(3)[0]
    assert 0 < abs(first) <= 0.1
    env = envs.load("pendulum", "balance", task_kwargs={"random": 3})
    assert env.reset().observation["angle"][0] != env.reset().observation["angle"][0]


@pytest.mark.parametrize(("domain", "task"), envs.ALL_TASKS)
def test_observations_match_spec_and_are_fresh(domain, task):
    env = envs.load(domain, task, task_kwargs={"random": 0})
    spec = env.observation_spec()
    expected = {"pendulum": ["angle", "velocity"], "cartpole": ["position", "angle", "velocity"]}
    assert list(spec) == expected[domain]
    ts = env.reset()
    previous = None
    for _ in range(5):
        for name, s in spec.items():
            value = ts.observation[name]
            assert value.shape == s.shape and value.dtype == s.dtype
            assert np.all(np.isfinite(value))
        if previous is not None:
            for name in spec:
                assert ts.observation[name] is not previous[name]
                assert not np.shares_memory(ts.observation[name], previous[name])
        previous = ts.observation
        ts = env.step(np.array([1.0]))
    assert -math.pi <= ts.observation["angle"][0] < math.pi


def test_model_info_for_model_based_agents():
    env = envs.load("pendulum", "swingup")
    info = env.model_info
    np.testing.assert_array_equal(info.action_low, [-3.0])
    np.testing.assert_array_equal(info.action_high, [3.0])
    np.testing.assert_array_equal(info.angle_mask, [True, False])
    assert info.observation_names == ("angle", "velocity")
    x = envs.flatten_observation(env.reset().observation)
    np.testing.assert_allclose(info.reward_input_gradient(x, np.array([1.5])), [-3.0])
    # A suite environment without these hooks is still described.
    from dm_control import suite

    other = envs.model_info(suite.load("cartpole", "swingup"))
    assert other.angle_mask.dtype == np.bool_ and not other.angle_mask.any()
    assert other.reward_input_gradient is None


def test_motor_cannot_hold_the_pendulum_horizontal():
    env = envs.load("pendulum", "swingup")
    model = env.physics.model
    max_torque = model.actuator_gear[0, 0] * model.actuator_forcerange[0, 1]
    assert max_torque == pytest.approx(K / R * 3, rel=1e-12)
    assert max_torque == pytest.approx(0.0169, abs=1e-4)
    assert max_torque < M * G * L == pytest.approx(0.0227, abs=1e-4)
    assert model.opt.timestep == pytest.approx(0.003)


@pytest.mark.parametrize("domain", ["pendulum", "cartpole"])
def test_every_element_is_named(domain):
    model = envs.load(domain, "swingup").physics.model
    import mujoco

    for obj, count in [
        (mujoco.mjtObj.mjOBJ_BODY, model.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
        (mujoco.mjtObj.mjOBJ_CAMERA, model.ncam),
    ]:
        for i in range(1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0, count):  # body 0 is world
            assert mujoco.mj_id2name(model.ptr, obj, i), (obj, i)
    assert model.ncam >= 2


def test_unknown_names_get_one_clear_error():
    with pytest.raises(ValueError, match="available domains: cartpole, pendulum"):
        envs.load("pendulm", "swingup")
    with pytest.raises(ValueError, match="available tasks: balance, swingup"):
        envs.load("pendulum", "swing")
    with pytest.raises(ValueError, match=r"unknown task keyword.*horizon.*allowed: time_limit"):
        envs.load("pendulum", "swingup", task_kwargs={"horizon": 3})


@pytest.mark.parametrize(
    ("action", "message"),
    [(np.array([1.0, 2.0]), "shape"), (np.array([np.nan]), "finite"), (np.zeros((1, 1)), "shape")],
)
def test_bad_actions_get_a_clear_error(action, message):
    env = envs.load("pendulum", "swingup")
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(action)


# --------------------------------------------------------------------------- the cart-pole

CART, POLE, HALF, INERTIA, B_CART, B_POLE, GAIN = 1.0, 0.1, 0.5, 0.1 / 12, 0.1, 0.001, 10.0


def cartpole_reference_step(s: np.ndarray, u: float, ts: float = 0.05, n: int = 10) -> np.ndarray:
    """One control step of the cart-pole's Lagrange equations (see ``models/cartpole.xml``) by
    RK4, s = (x, angle, x velocity, angular velocity), force 10 u on the cart."""

    def f(s):
        _, th, v, w = s
        c, si = math.cos(th), math.sin(th)
        mass = np.array(
            [[CART + POLE, POLE * HALF * c], [POLE * HALF * c, POLE * HALF**2 + INERTIA]]
        )
        force = np.array(
            [GAIN * u - B_CART * v + POLE * HALF * si * w * w, POLE * G * HALF * si - B_POLE * w]
        )
        a = np.linalg.solve(mass, force)
        return np.array([v, w, a[0], a[1]])

    return rk4(f, s, ts / n, n)


def test_cartpole_matches_its_equations_of_motion_with_saturation():
    env = envs.load("cartpole", "swingup")
    actions = np.random.default_rng(3).uniform(-1.5, 1.5, size=100)
    steps = run_episode(env, actions)
    assert len(steps) == 101 and steps[-1].last()
    s = np.array([0.0, math.pi, 0.0, 0.0])
    worst = 0.0
    q, p = np.array([0.1, 5.0, 0.01, 0.1]), 0.1
    for k, a in enumerate(actions):
        u = float(np.clip(a, -1, 1))
        s_prev, s = s, cartpole_reference_step(s, u)
        obs = steps[k + 1].observation
        got = np.array([obs["position"][0], obs["angle"][0], *obs["velocity"]])
        worst = max(worst, np.max(np.abs(got - np.array([s[0], wrap(s[1]), s[2], s[3]]))))
        x_prev = np.array([s_prev[0], wrap(s_prev[1]), s_prev[2], s_prev[3]])
        assert steps[k + 1].reward == pytest.approx(-(q @ x_prev**2 + p * u * u), rel=1e-9)
    assert worst < 1e-6, worst


def test_cartpole_motor_is_force_limited_and_described_for_agents():
    env = envs.load("cartpole", "swingup")
    info = env.model_info
    np.testing.assert_array_equal(info.action_low, [-1.0])
    np.testing.assert_array_equal(info.action_high, [1.0])
    np.testing.assert_array_equal(info.angle_mask, [False, True, False, False])
    assert info.observation_names == ("position", "angle", "velocity", "velocity")
    np.testing.assert_allclose(info.reward_input_gradient(np.zeros(4), np.array([0.5])), [-0.1])
    model = env.physics.model
    assert model.actuator_forcerange[0].tolist() == [-1.0, 1.0]  # 10 N at most through the gear
    assert model.actuator_gear[0, 0] == GAIN
