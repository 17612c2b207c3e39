"""A dm-control environment that also tells model-based agents what they need to know."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from dm_control.rl import control
from dm_env import specs


def flatten_observation(observation: Mapping[str, np.ndarray] | np.ndarray) -> np.ndarray:
    """The flattened observation: the entries of an observation dictionary, each raveled,
    concatenated in the dictionary's order, as float64 (an array passes through raveled).

    This order is the contract of ``ModelInfo``; agents flatten observations the same way.
    """
    if isinstance(observation, np.ndarray):
        return observation.astype(np.float64, copy=False).reshape(-1)
    x = np.concatenate(tuple(observation.values()), axis=None)
    return x if x.dtype == np.float64 else x.astype(np.float64)


@dataclass(frozen=True)
class ModelInfo:
    """What a model-based agent needs beyond the dm_env TimeStep.

    All arrays refer to the *flattened* observation (``flatten_observation``): the
    observation's entries concatenated in their (ordered) dictionary order, each raveled.

    Attributes:
      action_low: Lower action bounds, shape (m,) -- the actuators' ``ctrlrange``.
      action_high: Upper action bounds, shape (m,).
      angle_mask: Bool per flattened observation element: True where it is an angle
        (wrapped to [-pi, pi), so differences must be wrapped too).
      observation_names: Name of the observation entry each flattened element comes from.
      translation_mask: Bool per flattened observation element: True where it is a
        translational coordinate (a slide joint's position or velocity, e.g. a cart's), as
        the task states it; all False where the task does not (the suite's tasks).
      reward_input_gradient: ``(observation, action) -> dr/du``, shape (m,): the derivative of
        the reward r(x_k, u_k) with respect to the input, at the flattened observation x_k and
        the action u_k (e.g. ``-2 P u`` for the quadratic reward of eq. (8)); None when the
        task does not provide it.
      observation_low: The range each flattened element is known to stay in, low side: from a
        bounded observation spec or the task's ``observation_ranges()``; NaN where unknown.
      observation_high: As ``observation_low``, high side.
      control_timestep: Seconds per control step.
      step_limit: Control steps per episode (inf without a time limit).
    """

    action_low: np.ndarray
    action_high: np.ndarray
    angle_mask: np.ndarray
    observation_names: tuple[str, ...]
    reward_input_gradient: Callable[[np.ndarray, np.ndarray], np.ndarray] | None
    observation_low: np.ndarray
    observation_high: np.ndarray
    control_timestep: float = math.nan
    step_limit: float = math.inf
    translation_mask: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.translation_mask is None:
            object.__setattr__(self, "translation_mask", np.zeros_like(self.angle_mask))


#: dm-control's bound of an unlimited actuator (MuJoCo's mjMAXVAL): read as no bound.
UNBOUNDED = 1e10


def model_info(env: control.Environment) -> ModelInfo:
    """Describes any dm-control environment for a model-based agent.

    Tasks may implement ``angle_observations() -> Mapping[str, bool | array]`` (which
    observation entries are angles), ``translation_observations()`` (of the same form: which
    are translational coordinates), ``observation_ranges() -> Mapping[str, (low, high)]``
    (the range of an entry, NaN where unknown) and ``reward_input_gradient(observation,
    action)`` (dr/du at a flattened observation and an action).  Tasks that do not are
    described with no angles, no translations, the ranges of bounded observation specs only,
    and no reward gradient.

    Args:
      env: A dm-control ``control.Environment`` (the suite's or this package's).

    Returns:
      The environment's ``ModelInfo``.
    """
    spec = env.action_spec()
    low = np.broadcast_to(np.asarray(spec.minimum, np.float64), spec.shape).ravel().copy()
    high = np.broadcast_to(np.asarray(spec.maximum, np.float64), spec.shape).ravel().copy()
    # dm-control gives an unlimited actuator the bounds +-mjMAXVAL (1e10): unbounded.
    low[low <= -UNBOUNDED], high[high >= UNBOUNDED] = -math.inf, math.inf
    task = env.task
    angles = task.angle_observations() if hasattr(task, "angle_observations") else {}
    slides = task.translation_observations() if hasattr(task, "translation_observations") else {}
    ranges = task.observation_ranges() if hasattr(task, "observation_ranges") else {}
    mask, translation, names, lows, highs = [], [], [], [], []
    for name, obs_spec in env.observation_spec().items():
        size = int(np.prod(obs_spec.shape))
        mask.append(np.broadcast_to(np.asarray(angles.get(name, False), np.bool_), (size,)))
        translation.append(np.broadcast_to(np.asarray(slides.get(name, False), np.bool_), (size,)))
        names.extend([name] * size)
        if name in ranges:
            entry_low, entry_high = ranges[name]
        elif isinstance(obs_spec, specs.BoundedArray):
            entry_low, entry_high = obs_spec.minimum, obs_spec.maximum
        else:
            entry_low = entry_high = math.nan
        lows.append(np.broadcast_to(np.asarray(entry_low, np.float64), obs_spec.shape).ravel())
        highs.append(np.broadcast_to(np.asarray(entry_high, np.float64), obs_spec.shape).ravel())
    # Through an action repeat (envs.wrappers) a step's reward is several of the task's.
    one_step = getattr(env, "repeat", 1) == 1
    gradient = getattr(task, "reward_input_gradient", None) if one_step else None
    step_limit = getattr(env, "_step_limit", math.inf)
    return ModelInfo(
        action_low=low,
        action_high=high,
        angle_mask=np.concatenate(mask) if mask else np.zeros(0, np.bool_),
        observation_names=tuple(names),
        reward_input_gradient=gradient,
        observation_low=_finite_or_nan(np.concatenate(lows) if lows else np.zeros(0)),
        observation_high=_finite_or_nan(np.concatenate(highs) if highs else np.zeros(0)),
        control_timestep=float(env.control_timestep()),
        step_limit=float(step_limit) if math.isfinite(step_limit) else math.inf,
        translation_mask=np.concatenate(translation) if translation else np.zeros(0, np.bool_),
    )


def _finite_or_nan(values: np.ndarray) -> np.ndarray:
    """``values`` with infinite entries (an unbounded spec side) as NaN, i.e. unknown."""
    values = np.array(values, np.float64)
    values[~np.isfinite(values)] = math.nan
    return values


class Environment(control.Environment):
    """``control.Environment`` with an exact integer step limit and a ``model_info``.

    dm-control derives the step limit from ``time_limit / control_timestep`` in floating
    point; here it is the nearest integer, so a 3 s episode of 0.03 s steps is exactly 100
    steps.  The last step of an episode is a truncation (discount 1), as in dm-control.
    """

    def __init__(
        self,
        physics,
        task,
        *,
        time_limit: float,
        control_timestep: float,
        n_sub_steps: int,
        **kwargs,
    ) -> None:
        if int(n_sub_steps) != n_sub_steps or n_sub_steps < 1:
            raise ValueError(f"n_sub_steps must be an integer >= 1, got {n_sub_steps!r}")
        if not control_timestep > 0:
            raise ValueError(f"control_timestep must be > 0, got {control_timestep!r}")
        if not time_limit > 0:
            raise ValueError(f"time_limit must be > 0, got {time_limit!r}")
        physics.model.opt.timestep = control_timestep / n_sub_steps
        super().__init__(physics, task, n_sub_steps=int(n_sub_steps), **kwargs)
        if np.isfinite(time_limit):
            self._step_limit = max(1, round(time_limit / control_timestep))
        self._model_info: ModelInfo | None = None

    @property
    def step_limit(self) -> float:
        """Number of control steps per episode."""
        return self._step_limit

    @property
    def model_info(self) -> ModelInfo:
        """Action bounds, angle observations and the reward's input gradient."""
        if self._model_info is None:
            self._model_info = model_info(self)
        return self._model_info


def check_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """Returns the action as a float array of the given shape, or raises a clear error."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got shape {a.shape}")
    if not all(map(math.isfinite, a.ravel().tolist())):  # faster than numpy for a few elements
        raise ValueError(f"action must be finite (no NaN or inf), got {a}")
    return a


def control_bounds(physics) -> tuple[np.ndarray, np.ndarray]:
    """The actuators' control ranges (``ctrlrange``) as (low, high), each shape (m,)."""
    ranges = physics.model.actuator_ctrlrange
    return ranges[:, 0].copy(), ranges[:, 1].copy()


def apply_control(action, bounds: tuple[np.ndarray, np.ndarray], physics) -> np.ndarray:
    """Validates the action, saturates it to ``bounds`` and sets it as the control; returns
    the applied input (what a reward of the applied input is of)."""
    low, high = bounds
    u = np.minimum(np.maximum(check_action(action, low.shape), low), high)
    physics.set_control(u)
    return u


def finite_numbers(name: str, value, count: int) -> tuple[float, ...]:
    """``value`` as ``count`` floats, or a clear error naming ``name``."""
    values = tuple(float(v) for v in value)
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} must be {count} finite numbers, got {value!r}")
    return values


def input_weight(value: float) -> float:
    """The weight P of the input in a quadratic reward, checked: finite and >= 0."""
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"input_weight must be a finite number >= 0, got {value}")
    return float(value)


#: The environment keywords of this package's tasks.
ENVIRONMENT_KEYWORDS = ("control_timestep", "n_sub_steps")


def build(physics, task, time_limit: float, defaults: dict, environment_kwargs: dict | None):
    """An ``Environment`` of a plant: ``environment_kwargs`` over the plant's ``defaults``
    (``control_timestep``, ``n_sub_steps``), without dm-control's legacy step (observations
    need qpos and qvel only).

    Raises:
      ValueError: For an environment keyword other than ``ENVIRONMENT_KEYWORDS``.
    """
    unknown = sorted(set(environment_kwargs or {}) - set(ENVIRONMENT_KEYWORDS))
    if unknown:
        raise ValueError(
            f"unknown environment keyword argument(s) {', '.join(unknown)}; allowed: "
            f"{', '.join(ENVIRONMENT_KEYWORDS)}"
        )
    kwargs = {"legacy_step": False, **defaults, **(environment_kwargs or {})}
    return Environment(physics, task, time_limit=time_limit, **kwargs)
