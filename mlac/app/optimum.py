"""The optimum as a yardstick: the best achievable return of the paper's swing-up task.

The return is the undiscounted sum of the 100 rewards r_k = -(5 theta_k^2 + 0.1 omega_k^2 +
u_k^2), k = 0..99, of the pre-step wrapped state and the applied input, from x_0 = (pi, 0)
(``envs.pendulum``; the paper's eq. (8) and the authors' code's plant).  It is found in two
stages:

1. **Dynamic programming** on a state grid: a time-indexed value function V_k, k = 100..0,
   with V_100 = 0 (x_100 is not scored), backed up as V_k(x) = max_u r(x, u) + V_{k+1}(f(x, u))
   over ``n_inputs`` equidistant inputs in [-3, 3], V_{k+1} read by bilinear interpolation on
   ``n_theta`` angles in [-pi, pi) (periodic) times ``n_omega`` velocities in
   [-omega_bound, omega_bound] (a next velocity beyond the grid reads the edge's value).  The
   DP policy -- the best of ``n_policy_inputs`` equidistant inputs in [-3, 3] for
   r(x, u) + V_{k+1}(f(x, u)) at the *actual* state -- is rolled out through the environment
   itself; its return is ``dp_return``.
2. **Trajectory optimisation**: the 100 inputs of that rollout start
   ``scipy.optimize.minimize`` (L-BFGS-B, bounds [-3, 3], the exact gradient of the model's
   return by the adjoint of its RK4 steps, tolerances ``ftol`` and ``gtol``).  The optimised
   inputs are replayed through the environment; the better of the two input sequences is the
   result, so the optimum is never worse than the DP rollout.

The DP and the optimiser use a compiled re-implementation of the environment's ODE,
J omega_dot = m g l sin(theta) - (b + K^2/R) omega + (K/R) u, its coefficients read from the
MuJoCo model and integrated as MuJoCo does (classical RK4, ``n_sub_steps`` steps of
``opt.timestep`` per control step, the input held); over an episode it agrees with MuJoCo to
about 1e-13 rad.  The reported returns are the environment's own (MuJoCo) replays: resetting
``envs.make("pendulum/swingup")`` and stepping it with the inputs gives ``episode_return``
exactly.

The result is cached in ``optimum.json`` next to this module (keyed by environment name),
with the inputs at full precision, the settings, the wall time and the date.
"""

from __future__ import annotations

import datetime
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from numba import njit
from scipy import optimize

from mlac.angles import TWO_PI

#: The environments whose optimum this module computes: the swing-up is deterministic (one
#: initial state); the balance task draws its initial angle, so it has no single optimum.
SUPPORTED_ENVS: tuple[str, ...] = ("pendulum/swingup",)

#: The committed cache, keyed by environment name.
CACHE_PATH = Path(__file__).with_name("optimum.json")

#: Default DP grid and optimiser settings (those of the committed cache).
N_THETA = 360
N_OMEGA = 361
OMEGA_BOUND = 8.0 * math.pi
N_INPUTS = 61
N_POLICY_INPUTS = 601
FTOL = 1e-15
GTOL = 1e-10
MAXITER = 20000


@dataclass(frozen=True)
class Optimum:
    """The best return found for a task, how it was found, and the inputs that give it.

    Attributes:
      env: The environment name (``envs.make``).
      episode_return: The environment's return of ``inputs`` (replayed through MuJoCo).
      inputs: The 100 inputs u_0..u_99, in [-3, 3].
      dp_return: The environment's return of the DP policy's rollout.
      model_return: The fast model's return of ``inputs`` (agrees with ``episode_return``
        to about 1e-11; a check of the model).
      n_theta: DP grid angles in [-pi, pi) (periodic, spacing 2 pi / n_theta).
      n_omega: DP grid velocities in [-omega_bound, omega_bound] (end points included).
      omega_bound: The velocity grid's bound in rad/s.
      n_inputs: DP backup inputs, equidistant in [-3, 3] (end points included).
      n_policy_inputs: Inputs the DP policy chooses from in its rollout, equidistant in [-3, 3].
      ftol: L-BFGS-B's relative tolerance on the return.
      gtol: L-BFGS-B's tolerance on the largest projected gradient entry.
      iterations: L-BFGS-B iterations taken.
      max_velocity: The largest |omega| along the optimal trajectory (inside the grid's bound).
      wall_time_s: Seconds the computation took (one core).
      date: When it was computed (ISO 8601, UTC).
    """

    env: str
    episode_return: float
    inputs: tuple[float, ...]
    dp_return: float
    model_return: float
    n_theta: int
    n_omega: int
    omega_bound: float
    n_inputs: int
    n_policy_inputs: int
    ftol: float
    gtol: float
    iterations: int
    max_velocity: float
    wall_time_s: float
    date: str

    @property
    def refinement_gain(self) -> float:
        """How much the trajectory optimisation added to the DP rollout's return (>= 0)."""
        return self.episode_return - self.dp_return


@dataclass(frozen=True)
class _Plant:
    """The pendulum's ODE omega_dot = a sin(theta) - c omega + d u, its RK4 sub-stepping, the
    reward weights, the horizon and the initial state, read from the environment."""

    a: float
    c: float
    d: float
    h: float
    n_sub: int
    q_theta: float
    q_omega: float
    p: float
    steps: int
    theta0: float
    omega0: float
    u_low: float
    u_high: float


def _check_env(env: str) -> None:
    if env not in SUPPORTED_ENVS:
        raise ValueError(
            f"no optimum for environment {env!r}; supported: {', '.join(SUPPORTED_ENVS)}"
        )


def _make(env: str):
    import envs

    _check_env(env)
    return envs.make(env)


def _plant(environment) -> _Plant:
    """The ODE's coefficients from the MuJoCo model (hinge inertia with armature, gravity
    torque, joint damping, gear), and the task's reward, horizon and initial state."""
    import mujoco

    from envs import pendulum

    model = environment.physics.model
    if int(model.opt.integrator) != int(mujoco.mjtIntegrator.mjINT_RK4):
        raise ValueError("the pendulum model must use MuJoCo's RK4 integrator")
    body = int(model.jnt_bodyid[0])
    inertia = (
        float(model.dof_armature[0])
        + float(model.body_mass[body]) * float(model.body_ipos[body, 2]) ** 2
        + float(model.body_inertia[body, 1])
    )
    mgl = (
        float(model.body_mass[body])
        * -float(model.opt.gravity[2])
        * float(model.body_ipos[body, 2])
    )
    h = float(model.opt.timestep)
    low, high = (float(v) for v in model.actuator_ctrlrange[0])
    return _Plant(
        a=mgl / inertia,
        c=float(model.dof_damping[0]) / inertia,
        d=float(model.actuator_gear[0, 0]) / inertia,
        h=h,
        n_sub=round(float(environment.control_timestep()) / h),
        q_theta=float(pendulum.STATE_WEIGHTS[0]),
        q_omega=float(pendulum.STATE_WEIGHTS[1]),
        p=float(pendulum.INPUT_WEIGHT),
        steps=int(environment.step_limit),
        theta0=float(pendulum.SWINGUP_STATE[0]),
        omega0=float(pendulum.SWINGUP_STATE[1]),
        u_low=low,
        u_high=high,
    )


# --- compiled model ------------------------------------------------------------------------


@njit(cache=True)
def _wrap(theta: float) -> float:
    return (theta + math.pi) % TWO_PI - math.pi


@njit(cache=True)
def _step(
    theta: float, omega: float, u: float, a: float, c: float, d: float, h: float, n_sub: int
) -> tuple[float, float]:
    """One control step: ``n_sub`` classical RK4 steps of ``h`` with u held (unwrapped)."""
    for _ in range(n_sub):
        k1t = omega
        k1o = a * math.sin(theta) - c * omega + d * u
        t2 = theta + 0.5 * h * k1t
        o2 = omega + 0.5 * h * k1o
        k2t = o2
        k2o = a * math.sin(t2) - c * o2 + d * u
        t3 = theta + 0.5 * h * k2t
        o3 = omega + 0.5 * h * k2o
        k3t = o3
        k3o = a * math.sin(t3) - c * o3 + d * u
        t4 = theta + h * k3t
        o4 = omega + h * k3o
        k4t = o4
        k4o = a * math.sin(t4) - c * o4 + d * u
        theta = theta + h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
        omega = omega + h / 6.0 * (k1o + 2.0 * k2o + 2.0 * k3o + k4o)
    return theta, omega


@njit(cache=True)
def _locate(
    theta: float, omega: float, n_theta: int, n_omega: int, omega_bound: float
) -> tuple[int, float, int, float]:
    """Bilinear cell of a state: angle index and weight (periodic), velocity index and
    weight (clamped to the grid)."""
    s = (_wrap(theta) + math.pi) * (n_theta / TWO_PI)
    i = math.floor(s)
    wt = s - i
    if i >= n_theta:
        i, wt = n_theta - 1, 0.0
    elif i < 0:
        i, wt = 0, 0.0
    om = min(max(omega, -omega_bound), omega_bound)
    r = (om + omega_bound) * ((n_omega - 1) / (2.0 * omega_bound))
    j = min(math.floor(r), n_omega - 2)
    wo = r - j
    return i, wt, j, wo


@njit(cache=True)
def _interpolate(v: np.ndarray, i: int, wt: float, j: int, wo: float) -> float:
    i1 = i + 1 if i + 1 < v.shape[0] else 0
    return (1.0 - wt) * ((1.0 - wo) * v[i, j] + wo * v[i, j + 1]) + wt * (
        (1.0 - wo) * v[i1, j] + wo * v[i1, j + 1]
    )


@njit(cache=True)
def _transitions(
    thetas: np.ndarray,
    omegas: np.ndarray,
    inputs: np.ndarray,
    omega_bound: float,
    a: float,
    c: float,
    d: float,
    h: float,
    n_sub: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The bilinear cell of f(x, u) for every grid state and input (time-invariant)."""
    nt, no, nu = thetas.shape[0], omegas.shape[0], inputs.shape[0]
    ii = np.empty((nt, no, nu), np.int32)
    jj = np.empty((nt, no, nu), np.int32)
    wt = np.empty((nt, no, nu), np.float64)
    wo = np.empty((nt, no, nu), np.float64)
    for i in range(nt):
        for j in range(no):
            for k in range(nu):
                t, o = _step(thetas[i], omegas[j], inputs[k], a, c, d, h, n_sub)
                ci, cwt, cj, cwo = _locate(t, o, nt, no, omega_bound)
                ii[i, j, k], wt[i, j, k], jj[i, j, k], wo[i, j, k] = ci, cwt, cj, cwo
    return ii, wt, jj, wo


@njit(cache=True)
def _backup(
    v_next: np.ndarray,
    state_reward: np.ndarray,
    input_cost: np.ndarray,
    ii: np.ndarray,
    wt: np.ndarray,
    jj: np.ndarray,
    wo: np.ndarray,
    v_out: np.ndarray,
) -> None:
    """V_k(x) = r_x(x) + max_u [-P u^2 + V_{k+1}(f(x, u))] on the grid."""
    nt, no, nu = ii.shape
    for i in range(nt):
        for j in range(no):
            best = -np.inf
            for k in range(nu):
                q = _interpolate(v_next, ii[i, j, k], wt[i, j, k], jj[i, j, k], wo[i, j, k])
                q -= input_cost[k]
                if q > best:
                    best = q
            v_out[i, j] = state_reward[i, j] + best


@njit(cache=True)
def _policy(
    v_next: np.ndarray,
    theta: float,
    omega: float,
    inputs: np.ndarray,
    p: float,
    omega_bound: float,
    a: float,
    c: float,
    d: float,
    h: float,
    n_sub: int,
) -> float:
    """The input of ``inputs`` maximising -P u^2 + V_{k+1}(f(x, u)) at a state."""
    nt, no = v_next.shape
    best, best_u = -np.inf, 0.0
    for k in range(inputs.shape[0]):
        u = inputs[k]
        t, o = _step(theta, omega, u, a, c, d, h, n_sub)
        i, cwt, j, cwo = _locate(t, o, nt, no, omega_bound)
        q = _interpolate(v_next, i, cwt, j, cwo) - p * u * u
        if q > best:
            best, best_u = q, u
    return best_u


@njit(cache=True)
def _step_sensitivity(
    theta: float, omega: float, u: float, a: float, c: float, d: float, h: float, n_sub: int
) -> tuple[float, float, np.ndarray]:
    """``_step`` with its exact Jacobian d(theta', omega')/d(theta, omega, u), shape (2, 3):
    forward sensitivities through each RK4 stage, DF(z) S = [S_omega; a cos(t) S_theta -
    c S_omega + d e_u]."""
    s = np.zeros((2, 3))
    s[0, 0] = 1.0
    s[1, 1] = 1.0
    kt = np.empty(4)
    ko = np.empty(4)
    ks = np.empty((4, 2, 3))
    st = np.empty((2, 3))
    for _ in range(n_sub):
        t, o = theta, omega
        st[:, :] = s
        for stage in range(4):
            if stage > 0:
                frac = 0.5 * h if stage < 3 else h
                t = theta + frac * kt[stage - 1]
                o = omega + frac * ko[stage - 1]
                for col in range(3):
                    st[0, col] = s[0, col] + frac * ks[stage - 1, 0, col]
                    st[1, col] = s[1, col] + frac * ks[stage - 1, 1, col]
            kt[stage] = o
            ko[stage] = a * math.sin(t) - c * o + d * u
            ca = a * math.cos(t)
            for col in range(3):
                ks[stage, 0, col] = st[1, col]
                ks[stage, 1, col] = ca * st[0, col] - c * st[1, col]
            ks[stage, 1, 2] += d
        theta = theta + h / 6.0 * (kt[0] + 2.0 * kt[1] + 2.0 * kt[2] + kt[3])
        omega = omega + h / 6.0 * (ko[0] + 2.0 * ko[1] + 2.0 * ko[2] + ko[3])
        for row in range(2):
            for col in range(3):
                s[row, col] += (h / 6.0) * (
                    ks[0, row, col]
                    + 2.0 * ks[1, row, col]
                    + 2.0 * ks[2, row, col]
                    + ks[3, row, col]
                )
    return theta, omega, s


@njit(cache=True)
def _closed_loop(
    v: np.ndarray,
    u_ref: np.ndarray,
    x_ref: np.ndarray,
    gains: np.ndarray,
    theta0: float,
    omega0: float,
    q_theta: float,
    q_omega: float,
    p: float,
    u_low: float,
    u_high: float,
    a: float,
    c: float,
    d: float,
    h: float,
    n_sub: int,
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The model's return of the inputs u_k = clip(u_ref_k + v_k + gains_k . (x_k -
    x_ref_k)), its exact gradient with respect to v (the adjoint of the closed loop), the
    inputs, the (unwrapped) states x_0..x_n and the step Jacobians d x_{k+1} / d(x_k, u_k).

    With zero gains and reference inputs this is the open-loop return of u = clip(v)."""
    n = v.shape[0]
    jac = np.empty((n, 2, 3))
    states = np.empty((n + 1, 2))
    us = np.empty(n)
    free = np.empty(n)
    total = 0.0
    theta, omega = theta0, omega0
    for k in range(n):
        states[k, 0], states[k, 1] = theta, omega
        u = (
            u_ref[k]
            + v[k]
            + gains[k, 0] * (theta - x_ref[k, 0])
            + gains[k, 1] * (omega - x_ref[k, 1])
        )
        free[k] = 1.0
        if u < u_low:
            u, free[k] = u_low, 0.0
        elif u > u_high:
            u, free[k] = u_high, 0.0
        us[k] = u
        tw = _wrap(theta)
        total -= q_theta * tw * tw + q_omega * omega * omega + p * u * u
        theta, omega, jac[k] = _step_sensitivity(theta, omega, u, a, c, d, h, n_sub)
    states[n, 0], states[n, 1] = theta, omega
    grad = np.empty(n)
    lt, lo = 0.0, 0.0  # dJ/dx_{k+1}: the closed loop's rewards after step k
    for k in range(n - 1, -1, -1):
        du = (-2.0 * p * us[k] + jac[k, 0, 2] * lt + jac[k, 1, 2] * lo) * free[k]
        grad[k] = du
        tw = _wrap(states[k, 0])
        nlt = -2.0 * q_theta * tw + jac[k, 0, 0] * lt + jac[k, 1, 0] * lo + du * gains[k, 0]
        nlo = -2.0 * q_omega * states[k, 1] + jac[k, 0, 1] * lt + jac[k, 1, 1] * lo
        nlo += du * gains[k, 1]
        lt, lo = nlt, nlo
    return total, grad, us, states, jac


# --- the two stages ------------------------------------------------------------------------


def replay_return(inputs, env: str = "pendulum/swingup") -> float:
    """The environment's return of an input sequence: reset ``envs.make(env)``, step it with
    each input in turn and sum the rewards.

    Raises:
      ValueError: For an unsupported environment.
    """
    environment = _make(env)
    environment.reset()
    total = 0.0
    for u in inputs:
        total += environment.step(np.array([float(u)])).reward
    return total


def _dynamic_programming(
    plant: _Plant, n_theta: int, n_omega: int, omega_bound: float, n_inputs: int
) -> np.ndarray:
    """The value functions V_0..V_100 on the grid, shape (steps + 1, n_theta, n_omega)."""
    thetas = -math.pi + TWO_PI * np.arange(n_theta) / n_theta
    omegas = np.linspace(-omega_bound, omega_bound, n_omega)
    inputs = np.linspace(plant.u_low, plant.u_high, n_inputs)
    ii, wt, jj, wo = _transitions(
        thetas, omegas, inputs, omega_bound, plant.a, plant.c, plant.d, plant.h, plant.n_sub
    )
    state_reward = -(plant.q_theta * thetas[:, None] ** 2 + plant.q_omega * omegas[None, :] ** 2)
    input_cost = plant.p * inputs**2
    values = np.zeros((plant.steps + 1, n_theta, n_omega))
    for k in range(plant.steps - 1, -1, -1):
        _backup(values[k + 1], state_reward, input_cost, ii, wt, jj, wo, values[k])
    return values


def _dp_rollout(
    environment, plant: _Plant, values: np.ndarray, omega_bound: float, n_policy_inputs: int
) -> tuple[np.ndarray, float]:
    """The DP policy run through the environment: its inputs and the environment's return."""
    inputs = np.linspace(plant.u_low, plant.u_high, n_policy_inputs)
    timestep = environment.reset()
    us = np.empty(plant.steps)
    total = 0.0
    for k in range(plant.steps):
        theta = float(timestep.observation["angle"][0])
        omega = float(timestep.observation["velocity"][0])
        us[k] = _policy(
            values[k + 1], theta, omega, inputs, plant.p, omega_bound,
            plant.a, plant.c, plant.d, plant.h, plant.n_sub,
        )  # fmt: skip
        timestep = environment.step(np.array([us[k]]))
        total += timestep.reward
    return us, total


def _model_loop(
    plant: _Plant, v: np.ndarray, u_ref: np.ndarray, x_ref: np.ndarray, gains: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return _closed_loop(
        np.ascontiguousarray(v, dtype=np.float64), u_ref, x_ref, gains, plant.theta0,
        plant.omega0, plant.q_theta, plant.q_omega, plant.p, plant.u_low, plant.u_high,
        plant.a, plant.c, plant.d, plant.h, plant.n_sub,
    )  # fmt: skip


def _model_return(plant: _Plant, us: np.ndarray) -> tuple[float, np.ndarray, float]:
    """The model's open-loop return of the inputs, its gradient and the largest |omega|."""
    n = us.shape[0]
    total, grad, _, states, _ = _model_loop(
        plant, us, np.zeros(n), np.zeros((n + 1, 2)), np.zeros((n, 2))
    )
    return total, grad, float(np.max(np.abs(states[:n, 1])))


def _lqr_gains(plant: _Plant, jac: np.ndarray, saturated: np.ndarray) -> np.ndarray:
    """Time-varying LQR gains along a trajectory (the task's Q and P, no terminal cost; zero
    gain where the input is saturated): u - u_ref = gains_k . (x_k - x_ref_k)."""
    q = np.diag([2.0 * plant.q_theta, 2.0 * plant.q_omega])
    r = 2.0 * plant.p
    n = jac.shape[0]
    gains = np.zeros((n, 2))
    value = np.zeros((2, 2))
    for k in range(n - 1, -1, -1):
        a, b = jac[k, :, :2], jac[k, :, 2]
        if not saturated[k]:
            gains[k] = -(b @ value @ a) / (r + b @ value @ b)
        closed = a + np.outer(b, gains[k])
        value = q + r * np.outer(gains[k], gains[k]) + closed.T @ value @ closed
    return gains


def _refine(
    plant: _Plant, us0: np.ndarray, ftol: float, gtol: float, maxiter: int, rounds: int = 50
) -> tuple[np.ndarray, int]:
    """Maximises the model's return over the inputs from ``us0`` with L-BFGS-B; returns the
    inputs and the L-BFGS-B iterations taken in all.

    The open-loop return is extremely ill-conditioned: near upright the plant is unstable
    (e^(10.9 t)), so the gradient with respect to the early inputs reaches 1e7 and L-BFGS-B
    stalls at once.  So each round optimises the same inputs in better-conditioned
    coordinates v: u_k = clip(u_ref_k + v_k + K_k (x_k - x_ref_k)) around the current inputs
    u_ref and their trajectory x_ref, with time-varying LQR gains K_k (zero, and v_k boxed to
    keep u_k in [-3, 3], where u_ref_k is saturated; elsewhere v_k lies in [-6, 6] and the
    clip keeps u_k in [-3, 3]).  v = 0 is u_ref; the optimised closed loop's inputs are the
    next round's u_ref, until a round gains less than 1e-12.
    """
    n = us0.shape[0]
    us = np.clip(np.asarray(us0, np.float64), plant.u_low, plant.u_high)
    span = plant.u_high - plant.u_low
    iterations = 0
    zeros_x, zeros_k = np.zeros((n + 1, 2)), np.zeros((n, 2))
    best, _, _, states, jac = _model_loop(plant, us, np.zeros(n), zeros_x, zeros_k)
    for _ in range(rounds):
        saturated = (us <= plant.u_low + 1e-12) | (us >= plant.u_high - 1e-12)
        gains = _lqr_gains(plant, jac, saturated)
        u_ref, x_ref = us.copy(), states.copy()
        bounds = [
            (plant.u_low - u, plant.u_high - u) if sat else (-span, span)
            for u, sat in zip(u_ref, saturated, strict=True)
        ]

        def objective(v, u_ref=u_ref, x_ref=x_ref, gains=gains):
            total, grad, _, _, _ = _model_loop(plant, v, u_ref, x_ref, gains)
            return -total, -grad

        result = optimize.minimize(
            objective, np.zeros(n), jac=True, method="L-BFGS-B", bounds=bounds,
            options={"ftol": ftol, "gtol": gtol, "maxiter": maxiter, "maxfun": 4 * maxiter},
        )  # fmt: skip
        iterations += int(result.nit)
        _, _, candidate, _, _ = _model_loop(plant, result.x, u_ref, x_ref, gains)
        total, _, _, cand_states, cand_jac = _model_loop(
            plant, candidate, np.zeros(n), zeros_x, zeros_k
        )
        if not total > best:
            break
        gain, best = total - best, total
        us, states, jac = candidate, cand_states, cand_jac
        if gain < 1e-12:
            break
    return us, iterations


def compute_optimum(
    env: str = "pendulum/swingup",
    n_theta: int = N_THETA,
    n_omega: int = N_OMEGA,
    omega_bound: float = OMEGA_BOUND,
    n_inputs: int = N_INPUTS,
    n_policy_inputs: int = N_POLICY_INPUTS,
    ftol: float = FTOL,
    gtol: float = GTOL,
    maxiter: int = MAXITER,
) -> Optimum:
    """Computes the best return of ``env`` by DP on a grid refined by trajectory optimisation
    (the module's docstring says how).  The defaults take about 20 s on one core (the
    kernels' first compilation adds about 15 s); a 60 x 61 grid with 21 inputs takes 1 s and
    reaches the same optimum.

    Args:
      env: The environment (one of ``SUPPORTED_ENVS``).
      n_theta: DP grid angles in [-pi, pi) (periodic).
      n_omega: DP grid velocities in [-omega_bound, omega_bound].
      omega_bound: The velocity grid's bound, rad/s.
      n_inputs: DP backup inputs in [-3, 3].
      n_policy_inputs: Inputs the DP policy chooses from in its rollout.
      ftol: L-BFGS-B's relative tolerance on the return.
      gtol: L-BFGS-B's tolerance on the projected gradient.
      maxiter: L-BFGS-B's iteration limit.

    Returns:
      The ``Optimum``; its returns are the environment's replays.

    Raises:
      ValueError: For an unsupported environment or a grid too small.
      RuntimeError: When the model and the environment disagree on the optimum's return.
    """
    if min(n_theta, n_omega, n_inputs, n_policy_inputs) < 2 or not omega_bound > 0:
        raise ValueError("grid sizes must be >= 2 and omega_bound > 0")
    start = time.perf_counter()
    environment = _make(env)
    plant = _plant(environment)
    values = _dynamic_programming(plant, n_theta, n_omega, omega_bound, n_inputs)
    dp_inputs, dp_return = _dp_rollout(environment, plant, values, omega_bound, n_policy_inputs)
    del values
    refined, iterations = _refine(plant, dp_inputs, ftol, gtol, maxiter)
    refined_return = replay_return(refined, env)
    if refined_return >= dp_return:
        inputs, episode_return = refined, refined_return
    else:
        inputs, episode_return = dp_inputs, dp_return
    model_return, _, peak = _model_return(plant, inputs)
    if abs(model_return - episode_return) > 1e-6:
        raise RuntimeError(
            f"the model's return {model_return} differs from the environment's {episode_return}"
        )
    return Optimum(
        env=env,
        episode_return=float(episode_return),
        inputs=tuple(float(u) for u in inputs),
        dp_return=float(dp_return),
        model_return=float(model_return),
        n_theta=int(n_theta),
        n_omega=int(n_omega),
        omega_bound=float(omega_bound),
        n_inputs=int(n_inputs),
        n_policy_inputs=int(n_policy_inputs),
        ftol=float(ftol),
        gtol=float(gtol),
        iterations=iterations,
        max_velocity=float(peak),
        wall_time_s=round(time.perf_counter() - start, 2),
        date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    )


# --- the cache -----------------------------------------------------------------------------


def _read_cache(path: Path) -> dict:
    if not path.is_file():
        return {}
    with path.open(encoding="utf-8") as f:
        return json.load(f)


def write_cache(optimum: Optimum, path: Path | str = CACHE_PATH) -> Path:
    """Writes (or replaces) ``optimum``'s entry in the JSON cache, keyed by its environment;
    floats at full precision, so replaying the stored inputs reproduces the stored return.

    Returns:
      The cache's path.
    """
    path = Path(path)
    cache = _read_cache(path)
    entry = asdict(optimum)
    entry["inputs"] = list(optimum.inputs)
    del entry["env"]
    cache[optimum.env] = entry
    tmp = path.with_name(f".{path.name}.tmp")  # readers see the old cache or the new one
    tmp.write_text(json.dumps(cache, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    tmp.replace(path)
    return path


def load_optimum(env: str = "pendulum/swingup", path: Path | str = CACHE_PATH) -> Optimum | None:
    """The cached optimum of ``env``, or None where the cache has none.

    Raises:
      ValueError: For an unsupported environment.
    """
    _check_env(env)
    entry = _read_cache(Path(path)).get(env)
    if entry is None:
        return None
    entry = {**entry, "env": env, "inputs": tuple(float(u) for u in entry["inputs"])}
    return Optimum(**entry)


def optimum_return(env: str = "pendulum/swingup") -> float | None:
    """The cached optimum's return of ``env``, or None where the cache has none.

    Raises:
      ValueError: For an unsupported environment.
    """
    optimum = load_optimum(env)
    return None if optimum is None else optimum.episode_return
