"""The DC-motor pendulum domain: swing-up and balance tasks (the paper's Section V)."""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence

import numpy as np
from dm_control import mujoco
from dm_control.suite import base
from dm_control.utils import containers

from envs import environment, models
from envs.environment import Environment

DEFAULT_TIME_LIMIT = 3.0  # seconds: 100 control steps
CONTROL_TIMESTEP = 0.03  # seconds (the paper's Ts)
N_SUB_STEPS = 10  # RK4 steps of 3 ms per control step
STATE_WEIGHTS = (5.0, 0.1)  # Q = diag(5, 0.1) of eq. (8)
INPUT_WEIGHT = 1.0  # P of eq. (8)
SWINGUP_STATE = (math.pi, 0.0)  # hanging down, at rest
BALANCE_OFFSET = 0.1  # rad: the largest initial angle of the balance task
VELOCITY_BOUND = 8 * math.pi  # rad/s: the paper's outer RBF centres (the motor reaches ~±20)
#: Return levels a task states for its yardsticks (``mlac.app.yardsticks``), at its default
#: keywords: an experiment whose mean return over its last 50 learning episodes lies below
#: the failure level failed (the paper's study: it never learnt to swing up and balance);
#: a return at the success level is swung up and balancing.
FAILURE_LEVELS = {"swingup": -1500.0}
SUCCESS_LEVELS = {"swingup": -1000.0}

SUITE = containers.TaggedTasks()


def get_model_and_assets() -> tuple[str, dict]:
    """Returns the model's MJCF string and its (empty) assets."""
    return models.read("pendulum.xml"), {}


def _environment(task: base.Task, time_limit: float, environment_kwargs: dict | None):
    physics = Physics.from_xml_string(*get_model_and_assets())
    defaults = {"control_timestep": CONTROL_TIMESTEP, "n_sub_steps": N_SUB_STEPS}
    return environment.build(physics, task, time_limit, defaults, environment_kwargs)


@SUITE.add("benchmarking", "paper")
def swingup(
    time_limit: float = DEFAULT_TIME_LIMIT,
    initial_state: Sequence[float] = SWINGUP_STATE,
    state_weights: Sequence[float] = STATE_WEIGHTS,
    input_weight: float = INPUT_WEIGHT,
    random=None,
    environment_kwargs: dict | None = None,
) -> Environment:
    """The paper's task: swing up from hanging at rest and balance, for 3 s.

    Args:
      time_limit: Episode length in seconds (3 s = 100 control steps).
      initial_state: (angle, velocity) at the start of every episode.
      state_weights: (q_angle, q_velocity), the diagonal of Q in eq. (8).
      input_weight: P in eq. (8).
      random: Seed or ``np.random.RandomState`` (this task draws nothing).
      environment_kwargs: ``control_timestep`` (0.03 s), ``n_sub_steps`` (10: RK4 steps per
        control step; fewer are faster and less exact -- 5 deviate by about 1e-6 rad over an
        episode) and any other ``control.Environment`` keyword.
    """
    task = SwingUp(initial_state, state_weights, input_weight, random=random)
    return _environment(task, time_limit, environment_kwargs)


@SUITE.add("benchmarking")
def balance(
    time_limit: float = DEFAULT_TIME_LIMIT,
    max_offset: float = BALANCE_OFFSET,
    state_weights: Sequence[float] = STATE_WEIGHTS,
    input_weight: float = INPUT_WEIGHT,
    random=None,
    environment_kwargs: dict | None = None,
) -> Environment:
    """Balance near upright: start at rest at an angle drawn uniformly in ±max_offset.

    Args:
      time_limit: Episode length in seconds.
      max_offset: Largest initial angle from upright, in rad.
      state_weights: (q_angle, q_velocity) of eq. (8).
      input_weight: P of eq. (8).
      random: Seed or ``np.random.RandomState`` for the initial angle.
      environment_kwargs: As for ``swingup``.
    """
    task = Balance(max_offset, state_weights, input_weight, random=random)
    return _environment(task, time_limit, environment_kwargs)


class Physics(mujoco.Physics):
    """Physics of the DC-motor pendulum, with named accessors.

    The accessors read the raw state arrays at the hinge's addresses (looked up by name once):
    they run on every control step, where dm-control's named indexing costs microseconds.
    """

    _addresses: tuple[int, int] | None = None

    def _hinge(self) -> tuple[int, int]:
        if self._addresses is None:
            joint = self.model.name2id("hinge", "joint")
            self._addresses = (
                int(self.model.jnt_qposadr[joint]),
                int(self.model.jnt_dofadr[joint]),
            )
        return self._addresses

    def angle(self) -> float:
        """The pendulum angle, 0 upright, wrapped to [-pi, pi)."""
        return (self.data.qpos[self._hinge()[0]] + math.pi) % (2 * math.pi) - math.pi

    def velocity(self) -> float:
        """The angular velocity in rad/s."""
        return float(self.data.qvel[self._hinge()[1]])

    def set_state_angle_velocity(self, angle: float, velocity: float) -> None:
        """Sets the joint angle and velocity (the rest of the state is zero)."""
        qpos, dof = self._hinge()
        self.data.qpos[qpos] = angle
        self.data.qvel[dof] = velocity


class SwingUp(base.Task):
    """Swing the pendulum up and balance it; reward eq. (8) of the pre-step state.

    The reward r_{k+1} = -(q_1 phi_k^2 + q_2 phidot_k^2 + P u_k^2) is of the state x_k
    *before* the transition and of the *applied* (saturated) input u_k.  dm-control computes
    the reward after the physics step, so ``before_step`` records both.
    """

    def __init__(
        self,
        initial_state: Sequence[float] = SWINGUP_STATE,
        state_weights: Sequence[float] = STATE_WEIGHTS,
        input_weight: float = INPUT_WEIGHT,
        random=None,
    ) -> None:
        """Initializes the task.

        Args:
          initial_state: (angle, velocity) at the start of every episode.
          state_weights: (q_angle, q_velocity), the diagonal of Q in eq. (8).
          input_weight: P of eq. (8).
          random: Seed or ``np.random.RandomState``.
        """
        super().__init__(random=random)
        self._initial_state = environment.finite_numbers("initial_state", initial_state, 2)
        self._q = environment.finite_numbers("state_weights", state_weights, 2)
        self._p = environment.input_weight(input_weight)
        self._x = np.zeros(2)
        self._u = np.zeros(1)
        self._bounds: tuple[np.ndarray, np.ndarray] | None = None

    def initialize_episode(self, physics: Physics) -> None:
        physics.set_state_angle_velocity(*self._initial_episode_state())
        super().initialize_episode(physics)

    def _initial_episode_state(self) -> tuple[float, float]:
        return self._initial_state

    def before_step(self, action, physics: Physics) -> None:
        """Validates and saturates the action; records x_k and the applied u_k."""
        if self._bounds is None:
            self._bounds = environment.control_bounds(physics)
        self._u[:] = environment.apply_control(action, self._bounds, physics)
        self._x[0] = physics.angle()
        self._x[1] = physics.velocity()

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        """Returns ``angle`` (wrapped to [-pi, pi)) and ``velocity``, each shape (1,)."""
        obs = collections.OrderedDict()
        obs["angle"] = np.array([physics.angle()])
        obs["velocity"] = np.array([physics.velocity()])
        return obs

    def get_reward(self, physics: Physics) -> float:
        """Eq. (8) of the recorded pre-step state and applied input."""
        phi, phidot = self._x
        u = self._u[0]
        return -(self._q[0] * phi * phi + self._q[1] * phidot * phidot + self._p * u * u)

    def angle_observations(self) -> dict[str, bool]:
        """Which observation entries are angles."""
        return {"angle": True, "velocity": False}

    def observation_ranges(self) -> dict[str, tuple[float, float]]:
        """The angle's range and the velocity's documented bound (``VELOCITY_BOUND``)."""
        return {"angle": (-math.pi, math.pi), "velocity": (-VELOCITY_BOUND, VELOCITY_BOUND)}

    def reward_input_gradient(self, observation: np.ndarray, action: np.ndarray) -> np.ndarray:
        """dr/du of eq. (8) at any state: -2 P u."""
        return -2.0 * self._p * np.asarray(action, dtype=np.float64)


class Balance(SwingUp):
    """Keep the pendulum upright from a small random initial angle."""

    def __init__(
        self,
        max_offset: float = BALANCE_OFFSET,
        state_weights: Sequence[float] = STATE_WEIGHTS,
        input_weight: float = INPUT_WEIGHT,
        random=None,
    ) -> None:
        """Initializes the task.

        Args:
          max_offset: Largest initial angle from upright, in rad (uniform in ±max_offset).
          state_weights: (q_angle, q_velocity) of eq. (8).
          input_weight: P of eq. (8).
          random: Seed or ``np.random.RandomState`` for the initial angle.
        """
        if not (math.isfinite(max_offset) and 0 <= max_offset <= math.pi):
            raise ValueError(f"max_offset must lie in [0, pi], got {max_offset}")
        super().__init__((0.0, 0.0), state_weights, input_weight, random=random)
        self._max_offset = float(max_offset)

    def _initial_episode_state(self) -> tuple[float, float]:
        return self.random.uniform(-self._max_offset, self._max_offset), 0.0


def energy_pumping_policy(physics: Physics, gains: Sequence[float] = (10.0, 0.5)):
    """A hand-made swing-up controller (``mlac demo``): full voltage along the velocity while
    the pendulum has less energy than at rest upright, nothing once it has that much, and a
    PD law u = -(k_p phi + k_d phidot) within 0.5 rad of upright.

    Its constants are the model's: the inertia about the hinge (the joint's armature, the
    body's own inertia and m l^2), m g l and the voltage limit (``ctrlrange``).

    Args:
      physics: The pendulum's ``Physics``.
      gains: (k_p, k_d) of the balancing law.

    Returns:
      observation -> action, for this domain's observations (``angle``, ``velocity``).
    """
    model = physics.model
    joint, body = model.name2id("hinge", "joint"), model.name2id("pendulum", "body")
    mass, arm = float(model.body_mass[body]), float(np.linalg.norm(model.body_ipos[body]))
    axis = int(np.argmax(np.abs(model.jnt_axis[joint])))
    inertia = (
        float(model.dof_armature[model.jnt_dofadr[joint]])
        + float(model.body_inertia[body][axis])
        + mass * arm * arm
    )
    weight = mass * float(np.linalg.norm(model.opt.gravity)) * arm  # m g l
    u_max = float(model.actuator_ctrlrange[0, 1])
    k_p, k_d = gains

    def policy(observation) -> np.ndarray:
        angle, velocity = float(observation["angle"][0]), float(observation["velocity"][0])
        # Energy relative to resting upright: J w^2 / 2 + m g l (cos(phi) - 1).
        energy = 0.5 * inertia * velocity**2 + weight * (math.cos(angle) - 1.0)
        if abs(angle) < 0.5:  # near upright: balance
            return np.array([-(k_p * angle + k_d * velocity)])
        if energy < 0:  # pump energy: push along the velocity
            return np.array([u_max if velocity >= 0 else -u_max])
        return np.zeros(1)

    return policy
