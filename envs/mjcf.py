"""A generic task over a user's MJCF model: ``load_mjcf("plant.xml")``.

What the model must contain:

* joints of type ``hinge`` or ``slide`` only (no ``free`` or ``ball`` joints), at least one;
* at least one actuator, every actuator with a control range, e.g. ``ctrlrange="-1 1"``
  (with the default ``ctrllimited="auto"`` a ``ctrlrange`` makes it limited;
  ``ctrllimited="false"`` is refused);
* optionally ``<key>`` keyframes, whose ``qpos`` and ``qvel`` can start every episode.

The model's option ``timestep`` is replaced by ``control_timestep / n_sub_steps`` (by default
``n_sub_steps`` is the number of model timesteps in a control step, rounded up, so the step is
at most the model's); its integrator and other options are kept.  Relative ``<include>`` and
asset paths resolve against the model file's folder.

What the task does: the state x is the joint positions, then the joint velocities, one element
per joint each, in the model's joint order; the position of an *unlimited* hinge is an angle,
wrapped to [-pi, pi) (limited hinges and slides are plain).  The observation is ``position``
then ``velocity``.  The action is the actuators' controls, saturated to their ``ctrlrange``.
The reward r = -((x - x*)^T Q (x - x*) + u^T P u) is of the state x before the step and the
applied input u, with angle differences wrapped to [-pi, pi); Q and P are diagonal.  Every
episode starts at ``initial_state``, a keyframe or the model's ``qpos0`` at rest, plus optional
Gaussian noise, and lasts ``time_limit`` seconds.
"""

from __future__ import annotations

import collections
import math
import os
from collections.abc import Sequence
from pathlib import Path

import mujoco as mj
import numpy as np
from dm_control import mujoco
from dm_control.suite import base

from envs import environment
from envs.environment import Environment

DEFAULT_TIME_LIMIT = 5.0  # seconds
CONTROL_TIMESTEP = 0.05  # seconds
POSITION_WEIGHT = 1.0  # default diagonal of Q for each joint position
VELOCITY_WEIGHT = 0.1  # default diagonal of Q for each joint velocity
INPUT_WEIGHT = 0.1  # default diagonal of P for each actuator
HINGE, SLIDE = int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_SLIDE)
_TWO_PI = 2.0 * math.pi


def load_mjcf(
    path: str | os.PathLike,
    time_limit: float = DEFAULT_TIME_LIMIT,
    target: Sequence[float] | None = None,
    state_weights: Sequence[float] | None = None,
    input_weights: Sequence[float] | None = None,
    initial_state: Sequence[float] | None = None,
    keyframe: str | None = None,
    initial_noise: float = 0.0,
    random=None,
    environment_kwargs: dict | None = None,
) -> Environment:
    """The generic quadratic-reward task over the MJCF model in a file.

    Args:
      path: The model's MJCF file.
      time_limit: Episode length in seconds.
      target: The target state x* (positions, then velocities); default all 0.
      state_weights: The diagonal of Q, one per state element; default 1 per position and 0.1
        per velocity.
      input_weights: The diagonal of P, one per actuator; default 0.1 each.
      initial_state: The state (positions, then velocities) at every episode's start; default
        the keyframe if one is named, else the model's ``qpos0`` at rest.
      keyframe: Name of a ``<key>`` of the model whose ``qpos`` and ``qvel`` start every
        episode (not together with ``initial_state``).
      initial_noise: Standard deviation of Gaussian noise added to every element of the
        initial state, drawn from the task's ``random``.
      random: Seed or ``np.random.RandomState``.
      environment_kwargs: ``control_timestep`` (0.05 s), ``n_sub_steps`` (default: the model's
        timesteps per control step, rounded up); no other keyword.

    Returns:
      The environment.

    Raises:
      ValueError: For a missing or unloadable file, a model this task cannot serve (see the
        module docstring) or a bad argument, saying which.
    """
    physics = _load_physics(path)
    task = MjcfTask(
        physics,
        target=target,
        state_weights=state_weights,
        input_weights=input_weights,
        initial_state=initial_state,
        keyframe=keyframe,
        initial_noise=initial_noise,
        random=random,
        source=f"model file {str(path)!r}",
    )
    control_timestep = (environment_kwargs or {}).get("control_timestep", CONTROL_TIMESTEP)
    defaults = {
        "control_timestep": CONTROL_TIMESTEP,
        "n_sub_steps": _sub_steps(control_timestep, float(physics.model.opt.timestep)),
    }
    return environment.build(physics, task, time_limit, defaults, environment_kwargs)


def _load_physics(path: str | os.PathLike) -> Physics:
    file = Path(os.path.expanduser(path))
    if not file.exists():
        raise ValueError(f"model file {str(file)!r} does not exist")
    if not file.is_file():
        raise ValueError(f"model file {str(file)!r} is not a file")
    try:
        return Physics.from_xml_path(str(file))
    except ValueError as error:  # MuJoCo's compiler and XML parser raise ValueError
        message = " ".join(str(error).split())  # MuJoCo's message, on one line
        raise ValueError(f"cannot load model file {str(file)!r}: {message}") from error


def _sub_steps(control_timestep, timestep: float) -> int:
    """Model timesteps per control step, rounded up (1 for a nonsensical control_timestep,
    which the environment then reports)."""
    try:
        ratio = float(control_timestep) / timestep
    except (TypeError, ValueError, ZeroDivisionError):
        return 1
    if not (math.isfinite(ratio) and ratio > 0):
        return 1
    nearest = round(ratio)
    return max(1, nearest if math.isclose(ratio, nearest, rel_tol=1e-9) else math.ceil(ratio))


def _name(model, index: int, kind: str) -> str:
    name = model.id2name(index, kind)
    return repr(name) if name else f"{index} (unnamed)"


def _check_model(model, source: str) -> None:
    """Raises a ValueError, starting with ``source``, unless the model has only hinge and
    slide joints (at least one) and at least one actuator, each with a control range."""
    for j in range(model.njnt):
        kind = int(model.jnt_type[j])
        if kind not in (HINGE, SLIDE):
            kind_name = mj.mjtJoint(kind).name.removeprefix("mjJNT_").lower()
            raise ValueError(
                f"{source}: joint {_name(model, j, 'joint')} is a {kind_name} joint: "
                "only hinge and slide joints are supported"
            )
    if model.njnt == 0:
        raise ValueError(
            f"{source}: the model has no joints: it needs at least one hinge or slide joint"
        )
    if not (model.nq == model.nv == model.njnt):
        raise ValueError(
            f"{source}: the model has nq={model.nq}, nv={model.nv} and {model.njnt} joints; "
            "they must agree"
        )
    if model.nu == 0:
        raise ValueError(f"{source}: the model has no actuators")
    for i in range(model.nu):
        if model.actuator_ctrllimited[i]:
            continue
        actuator = f"{source}: actuator {_name(model, i, 'actuator')}"
        if model.actuator_ctrlrange[i].any():  # a range, switched off by ctrllimited="false"
            raise ValueError(
                f'{actuator} has a ctrlrange but ctrllimited="false": every actuator needs a '
                'control range (set ctrllimited="true" or leave it out)'
            )
        raise ValueError(
            f"{actuator} has no control range: every actuator needs ctrlrange "
            '(e.g. ctrlrange="-1 1")'
        )


def _numbers(name: str, value, count: int) -> np.ndarray:
    if np.ndim(value) != 1:
        raise ValueError(f"{name} must be a sequence of {count} finite numbers, got {value!r}")
    return np.array(environment.finite_numbers(name, value, count), dtype=np.float64)


def _weights(name: str, value, count: int) -> np.ndarray:
    weights = _numbers(name, value, count)
    if (weights < 0).any():
        raise ValueError(f"{name} must be >= 0, got {tuple(value)}")
    return weights


def _wrap_at(values: np.ndarray, indices: tuple[int, ...]) -> None:
    """Wraps ``values[i]`` to [-pi, pi) in place for each i (a loop: faster than fancy
    indexing for the few angles of a plant)."""
    for i in indices:
        values[i] = (float(values[i]) + math.pi) % _TWO_PI - math.pi


class Physics(mujoco.Physics):
    """Physics of any model with hinge and slide joints only (nq = nv = number of joints).

    The accessors read the raw state arrays: joint j's position is ``qpos[j]`` and its velocity
    ``qvel[j]``.  They run on every control step, where dm-control's named indexing costs
    microseconds.
    """

    _angles: tuple[int, ...] | None = None

    def angle_indices(self) -> tuple[int, ...]:
        """Indices of the joints whose position is an angle: the unlimited hinges."""
        if self._angles is None:
            model = self.model
            hinge = model.jnt_type == HINGE
            unlimited = hinge & ~model.jnt_limited.astype(bool)
            self._angles = tuple(int(j) for j in np.flatnonzero(unlimited))
        return self._angles

    def positions(self) -> np.ndarray:
        """The joint positions (a new array), unlimited hinges wrapped to [-pi, pi)."""
        q = self.data.qpos.copy()
        _wrap_at(q, self.angle_indices())
        return q

    def velocities(self) -> np.ndarray:
        """The joint velocities (a new array)."""
        return self.data.qvel.copy()

    def set_state(self, state: np.ndarray) -> None:
        """Sets the joint positions and velocities from (positions, then velocities)."""
        n = self.model.nq
        self.data.qpos[:] = state[:n]
        self.data.qvel[:] = state[n:]


class MjcfTask(base.Task):
    """The quadratic-reward task over a model checked by ``load_mjcf``.

    dm-control computes the reward after the physics step, so ``before_step`` records the
    state x_k and the applied (saturated) input u_k that the reward is of.
    """

    def __init__(
        self,
        physics: Physics,
        target: Sequence[float] | None = None,
        state_weights: Sequence[float] | None = None,
        input_weights: Sequence[float] | None = None,
        initial_state: Sequence[float] | None = None,
        keyframe: str | None = None,
        initial_noise: float = 0.0,
        random=None,
        source: str = "model",
    ) -> None:
        """Initializes the task for the model of ``physics``.

        Args:
          physics: The ``Physics`` of the model the task runs on.
          target: x* (positions, then velocities); default all 0.
          state_weights: The diagonal of Q; default 1 per position, 0.1 per velocity.
          input_weights: The diagonal of P; default 0.1 per actuator.
          initial_state: The state at every episode's start (not with ``keyframe``).
          keyframe: Name of the model's ``<key>`` that starts every episode.
          initial_noise: Standard deviation of the Gaussian noise on the initial state.
          random: Seed or ``np.random.RandomState``.
          source: Where the model comes from, for error messages (e.g. its file).

        Raises:
          ValueError: For a model this task cannot serve or a bad argument.
        """
        super().__init__(random=random)
        model = physics.model
        _check_model(model, source)
        n, m = model.njnt, model.nu
        self._n = n
        self._angles = physics.angle_indices()
        self._angle_mask = np.zeros(n, dtype=bool)
        self._angle_mask[list(self._angles)] = True
        self._slide_mask = model.jnt_type == SLIDE
        if target is None:
            self._target = np.zeros(2 * n)
        else:
            self._target = _numbers("target", target, 2 * n)
        if state_weights is None:
            self._q = np.concatenate([np.full(n, POSITION_WEIGHT), np.full(n, VELOCITY_WEIGHT)])
        else:
            self._q = _weights("state_weights", state_weights, 2 * n)
        if input_weights is None:
            self._p = np.full(m, INPUT_WEIGHT)
        else:
            self._p = _weights("input_weights", input_weights, m)
        self._initial_state = self._start(model, initial_state, keyframe)
        if not (math.isfinite(initial_noise) and initial_noise >= 0):
            raise ValueError(f"initial_noise must be a finite number >= 0, got {initial_noise!r}")
        self._noise = float(initial_noise)
        limited = model.jnt_limited.astype(bool)
        low = np.where(limited, model.jnt_range[:, 0], np.nan)
        high = np.where(limited, model.jnt_range[:, 1], np.nan)
        low[self._angle_mask], high[self._angle_mask] = -math.pi, math.pi
        self._position_range = (low, high)
        # The reward is a weighted sum of squares of z - offset, z = (x_k, u_k) recorded in
        # before_step, offset = (x*, 0), weights the diagonals of Q and P.
        self._z = np.zeros(2 * n + m)
        self._offset = np.concatenate([self._target, np.zeros(m)])
        self._weights = np.concatenate([self._q, self._p])
        self._bounds = environment.control_bounds(physics)

    @staticmethod
    def _start(model, initial_state, keyframe: str | None) -> np.ndarray:
        n = model.njnt
        if initial_state is not None and keyframe is not None:
            raise ValueError("give initial_state or keyframe, not both")
        if initial_state is not None:
            return _numbers("initial_state", initial_state, 2 * n)
        if keyframe is None:
            return np.concatenate([model.qpos0, np.zeros(n)])
        names = [model.id2name(k, "key") for k in range(model.nkey)]
        if keyframe not in names:
            available = ", ".join(repr(k) for k in names if k) or "none"
            raise ValueError(f"unknown keyframe {keyframe!r}; the model's keyframes: {available}")
        k = names.index(keyframe)
        return np.concatenate([model.key_qpos[k], model.key_qvel[k]])

    def initialize_episode(self, physics: Physics) -> None:
        """Sets the initial state (plus noise, if any); dm-control then runs ``forward``."""
        state = self._initial_state
        if self._noise > 0:
            state = state + self._noise * self.random.normal(size=state.shape)
        physics.set_state(state)
        super().initialize_episode(physics)

    def before_step(self, action, physics: Physics) -> None:
        """Validates and saturates the action; records x_k and the applied u_k."""
        n, z = self._n, self._z
        z[2 * n :] = environment.apply_control(action, self._bounds, physics)
        z[:n] = physics.data.qpos
        z[n : 2 * n] = physics.data.qvel

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        """``position`` (unlimited hinges wrapped to [-pi, pi)) then ``velocity``, each with one
        element per joint."""
        obs = collections.OrderedDict()
        obs["position"] = physics.positions()
        obs["velocity"] = physics.velocities()
        return obs

    def get_reward(self, physics: Physics) -> float:
        """-((x - x*)^T Q (x - x*) + u^T P u) of the recorded x_k and applied u_k."""
        d = self._z - self._offset
        _wrap_at(d, self._angles)
        return -float(d @ (self._weights * d))

    def angle_observations(self) -> dict[str, np.ndarray | bool]:
        """Which observation elements are angles: the positions of unlimited hinges."""
        return {"position": self._angle_mask.copy(), "velocity": False}

    def translation_observations(self) -> dict[str, np.ndarray]:
        """Which observation elements are translational coordinates: the positions and
        velocities of slide joints."""
        slide = self._slide_mask.copy()
        return {"position": slide, "velocity": slide.copy()}

    def observation_ranges(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(low, high) per observation entry: (-pi, pi) for an unlimited hinge, ``jnt_range``
        for a limited joint, NaN where unknown (unlimited slides and all velocities)."""
        nan = np.full(self._n, np.nan)
        low, high = self._position_range
        return {"position": (low.copy(), high.copy()), "velocity": (nan, nan.copy())}

    def reward_input_gradient(self, observation: np.ndarray, action: np.ndarray) -> np.ndarray:
        """dr/du at any state: -2 P u."""
        return -2.0 * self._p * np.asarray(action, dtype=np.float64).reshape(self._p.shape)
