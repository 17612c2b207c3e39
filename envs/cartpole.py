"""The cart-pole domain: a cart driven by a force-limited motor, swing-up from hanging down."""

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

DEFAULT_TIME_LIMIT = 5.0  # seconds: 100 control steps
CONTROL_TIMESTEP = 0.05  # seconds
N_SUB_STEPS = 10  # RK4 steps of 5 ms per control step
STATE_WEIGHTS = (0.1, 5.0, 0.01, 0.1)  # Q = diag of (position, angle, velocity, angular velocity)
INPUT_WEIGHT = 0.1  # P, of the motor command u in [-1, 1]
SWINGUP_STATE = (0.0, math.pi, 0.0, 0.0)  # (x, angle, x velocity, angular velocity)
#: Documented bounds of (position m, velocity m/s, angular velocity rad/s) that a swing-up
#: stays within (a pole falling from upright reaches about 7.7 rad/s at the bottom).
POSITION_BOUND, VELOCITY_BOUND, ANGULAR_VELOCITY_BOUND = 3.0, 5.0, 10.0

SUITE = containers.TaggedTasks()


def get_model_and_assets() -> tuple[str, dict]:
    """Returns the model's MJCF string and its (empty) assets."""
    return models.read("cartpole.xml"), {}


@SUITE.add("benchmarking")
def swingup(
    time_limit: float = DEFAULT_TIME_LIMIT,
    initial_state: Sequence[float] = SWINGUP_STATE,
    state_weights: Sequence[float] = STATE_WEIGHTS,
    input_weight: float = INPUT_WEIGHT,
    random=None,
    environment_kwargs: dict | None = None,
) -> Environment:
    """Swing the pole up from hanging at rest and balance it, for 5 s.

    The reward r = -(x^T Q x + P u^2) is of the pre-step state x = (position, angle, velocity,
    angular velocity), the angle wrapped to [-pi, pi), and of the applied command u.

    Args:
      time_limit: Episode length in seconds (5 s = 100 control steps).
      initial_state: (position, angle, velocity, angular velocity) at every episode's start.
      state_weights: The diagonal of Q.
      input_weight: P.
      random: Seed or ``np.random.RandomState`` (this task draws nothing).
      environment_kwargs: ``control_timestep`` (0.05 s), ``n_sub_steps`` (10 RK4 steps per
        control step) and any other ``control.Environment`` keyword.
    """
    task = SwingUp(initial_state, state_weights, input_weight, random=random)
    physics = Physics.from_xml_string(*get_model_and_assets())
    defaults = {"control_timestep": CONTROL_TIMESTEP, "n_sub_steps": N_SUB_STEPS}
    return environment.build(physics, task, time_limit, defaults, environment_kwargs)


class Physics(mujoco.Physics):
    """Physics of the cart-pole, with named accessors (addresses looked up by name once)."""

    _addresses: tuple[int, int, int, int] | None = None

    def _joints(self) -> tuple[int, int, int, int]:
        if self._addresses is None:
            slider = self.model.name2id("slider", "joint")
            hinge = self.model.name2id("hinge", "joint")
            self._addresses = (
                int(self.model.jnt_qposadr[slider]),
                int(self.model.jnt_qposadr[hinge]),
                int(self.model.jnt_dofadr[slider]),
                int(self.model.jnt_dofadr[hinge]),
            )
        return self._addresses

    def cart_position(self) -> float:
        """The cart's position on the track in m."""
        return float(self.data.qpos[self._joints()[0]])

    def pole_angle(self) -> float:
        """The pole angle, 0 upright, wrapped to [-pi, pi)."""
        return (self.data.qpos[self._joints()[1]] + math.pi) % (2 * math.pi) - math.pi

    def velocities(self) -> tuple[float, float]:
        """The cart's velocity (m/s) and the pole's angular velocity (rad/s)."""
        _, _, slider, hinge = self._joints()
        return float(self.data.qvel[slider]), float(self.data.qvel[hinge])

    def set_state(self, state: Sequence[float]) -> None:
        """Sets (position, angle, velocity, angular velocity)."""
        x_adr, th_adr, x_dof, th_dof = self._joints()
        self.data.qpos[x_adr], self.data.qpos[th_adr] = state[0], state[1]
        self.data.qvel[x_dof], self.data.qvel[th_dof] = state[2], state[3]


class SwingUp(base.Task):
    """Swing the pole up and balance it; a quadratic reward of the pre-step state.

    dm-control computes the reward after the physics step, so ``before_step`` records the
    state x_k and the applied (saturated) command u_k that the reward is of.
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
          initial_state: (position, angle, velocity, angular velocity) at the start.
          state_weights: The diagonal of Q.
          input_weight: P.
          random: Seed or ``np.random.RandomState``.
        """
        super().__init__(random=random)
        self._initial_state = environment.finite_numbers("initial_state", initial_state, 4)
        self._q = np.array(environment.finite_numbers("state_weights", state_weights, 4))
        if (self._q < 0).any():
            raise ValueError(f"state_weights must be >= 0, got {tuple(state_weights)}")
        self._p = environment.input_weight(input_weight)
        self._x = np.zeros(4)
        self._u = np.zeros(1)
        self._bounds: tuple[np.ndarray, np.ndarray] | None = None

    def initialize_episode(self, physics: Physics) -> None:
        physics.set_state(self._initial_state)
        super().initialize_episode(physics)

    def before_step(self, action, physics: Physics) -> None:
        """Validates and saturates the action; records x_k and the applied u_k."""
        if self._bounds is None:
            self._bounds = environment.control_bounds(physics)
        self._u[:] = environment.apply_control(action, self._bounds, physics)
        self._x[0] = physics.cart_position()
        self._x[1] = physics.pole_angle()
        self._x[2:] = physics.velocities()

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        """``position`` (1,), ``angle`` (1,, wrapped to [-pi, pi)) and ``velocity`` (2,: the
        cart's, then the pole's)."""
        obs = collections.OrderedDict()
        obs["position"] = np.array([physics.cart_position()])
        obs["angle"] = np.array([physics.pole_angle()])
        obs["velocity"] = np.array(physics.velocities())
        return obs

    def get_reward(self, physics: Physics) -> float:
        """-(x^T Q x + P u^2) of the recorded pre-step state and applied command."""
        x, u = self._x, self._u[0]
        return -(float(self._q @ (x * x)) + self._p * u * u)

    def angle_observations(self) -> dict[str, bool]:
        """Which observation entries are angles."""
        return {"position": False, "angle": True, "velocity": False}

    def translation_observations(self) -> dict[str, np.ndarray | bool]:
        """Which observation elements are translational coordinates: the cart's position and
        velocity (the slide joint's)."""
        return {"position": True, "angle": False, "velocity": np.array([True, False])}

    def observation_ranges(self) -> dict[str, tuple]:
        """The angle's range and the documented bounds of the others (``POSITION_BOUND``...)."""
        speeds = np.array([VELOCITY_BOUND, ANGULAR_VELOCITY_BOUND])
        return {
            "position": (-POSITION_BOUND, POSITION_BOUND),
            "angle": (-math.pi, math.pi),
            "velocity": (-speeds, speeds),
        }

    def reward_input_gradient(self, observation: np.ndarray, action: np.ndarray) -> np.ndarray:
        """dr/du at any state: -2 P u."""
        return -2.0 * self._p * np.asarray(action, dtype=np.float64)
