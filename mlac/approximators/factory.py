"""The approximators' configurations, and the factory that builds one for a role."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mlac.approximators.base import Approximator
from mlac.approximators.llr import LLR
from mlac.approximators.rbf import RBF
from mlac.errors import ConfigError


@dataclass
class RBFConfig:
    """A normalized RBF network (the paper's eqs. (6)-(7)).

    Attributes:
      kind: Always "rbf".
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per step.
      centres: Number of centres per input dimension (state dimensions, then the action
        dimensions for a process model); empty: ``DEFAULT_CENTRES`` per input.
      isect: Height at which neighbouring Gaussians intersect, in (0, 1).
      lower: Outer centres per input dimension, low side; empty: angles at -pi, actions at
        the action bound, any other dimension from the experiment's input ranges
        (``mlac.defaults``).
      upper: Outer centres, high side (as ``lower``).
      wrap_angles: Wrap angle inputs to [-pi, pi) before computing features (the authors'
        code does not).
      feature_budget: The most features (the product of ``centres``) the full tensor grid
        may have; a larger grid is refused with a suggestion (LLR, or fewer centres).
    """

    kind: Literal["rbf"] = "rbf"
    learning_rate: float = 0.1
    lam: float = 0.0
    centres: tuple[int, ...] = ()
    isect: float = 0.5
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    wrap_angles: bool = True
    feature_budget: int = 20_000


@dataclass
class LLRConfig:
    """Local linear regression on a memory of samples (the paper's Section IV-B).

    Attributes:
      kind: Always "llr".
      learning_rate: alpha.
      lam: Trace decay lambda; the traces decay by gamma*lambda per update.
      memory_size: N, the number of samples kept.
      neighbours: k, the number of nearest neighbours of a local fit.
      distance_weights: Weights of the L1 distance per input dimension; empty: all ones.
      nearest_fallback: Fall back to the nearest neighbour outside the neighbours' bounding
        box (the authors' "robust" flag).
      score: Redundancy score deciding which sample a full memory replaces: "distance"
        (mean neighbour distance) or "residual" (squared fit error).
      rcond: Relative singular-value cut-off of the local fits (in the distance metric's
        units); guards against unbounded slopes from near-collinear neighbours.
      cache_size: Neighbour lists kept for repeated queries, repaired on every insertion:
        a speed setting that never changes a result (0: no cache). Not the authors' stale
        cache, which reused neighbour lists without repairing them.
    """

    kind: Literal["llr"] = "llr"
    learning_rate: float = 0.1
    lam: float = 0.0
    memory_size: int = 2000
    neighbours: int = 20
    distance_weights: tuple[float, ...] = ()
    nearest_fallback: bool = True
    score: Literal["distance", "residual"] = "distance"
    rcond: float = 1e-5
    cache_size: int = 4


ApproximatorConfig = RBFConfig | LLRConfig
#: Centres per input of an RBF whose ``centres`` are left empty (Table I's smallest grid).
DEFAULT_CENTRES = 10


def make_approximator(
    config: RBFConfig | LLRConfig,
    *,
    name: str,
    angle_dims: np.ndarray,
    out_dim: int,
    gamma: float,
    action_low: np.ndarray | None = None,
    action_high: np.ndarray | None = None,
    output_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    periodic: bool = True,
    implementations: Mapping[str, type] | None = None,
) -> Approximator:
    """An RBF or LLR approximator for one role (critic, actor, process or reference model).

    Args:
      config: Its configuration.
      name: The role, for error messages (``critic``, ``actor``, ...).
      angle_dims: Bool per input: angles.  A process model's inputs are the state followed
        by the action; ``action_low``/``action_high`` then give the action inputs' ranges.
      out_dim: Number of outputs.
      gamma: Discount; the traces decay by ``gamma * config.lam``.
      action_low: Bounds of the trailing action inputs (RBF centre range defaults).
      action_high: As ``action_low``.
      output_bounds: Output bounds (the actor's saturation), or None.
      periodic: Whether the approximator treats the angle inputs as periodic (wrapped
        differences); False passes them as plain inputs (the angles still set the default
        RBF centre range, -pi to pi).
      implementations: The classes to build for "rbf" and "llr" (default: the fast ``RBF``
        and ``LLR``; ``mlac.reference`` builds its own from the same configuration).

    Raises:
      ConfigError: When the configuration does not fit the role's dimensions.
    """
    classes = {"rbf": RBF, "llr": LLR, **(implementations or {})}
    in_dim = int(angle_dims.size)
    decay = gamma * config.lam
    wrapped = angle_dims if periodic else np.zeros(in_dim, np.bool_)
    try:
        if isinstance(config, RBFConfig):
            lower, upper = _rbf_ranges(config, name, angle_dims, action_low, action_high)
            centres = config.centres or (DEFAULT_CENTRES,) * in_dim
            if len(centres) != in_dim:
                raise ConfigError(
                    f"{name}.centres must give one count per input ({in_dim}: "
                    f"{'state' if action_low is None else 'state, then action'}), "
                    f"got {list(centres)}"
                )
            check_feature_budget(name, centres, config.feature_budget)
            return classes["rbf"](
                centres,
                lower,
                upper,
                out_dim=out_dim,
                isect=config.isect,
                learning_rate=config.learning_rate,
                trace_decay=decay,
                angle_dims=wrapped,
                output_bounds=output_bounds,
                wrap_angles=config.wrap_angles,
            )
        weights = config.distance_weights or None
        if weights is not None and len(weights) != in_dim:
            raise ConfigError(
                f"{name}.distance_weights must give one weight per input ({in_dim}), "
                f"got {list(weights)}"
            )
        return classes["llr"](
            in_dim,
            out_dim,
            memory_size=config.memory_size,
            neighbours=config.neighbours,
            learning_rate=config.learning_rate,
            trace_decay=decay,
            distance_weights=weights,
            angle_dims=wrapped,
            output_bounds=output_bounds,
            nearest_fallback=config.nearest_fallback,
            score=config.score,
            rcond=config.rcond,
            cache_size=config.cache_size,
        )
    except ConfigError:
        raise
    except ValueError as e:
        raise ConfigError(f"{name}: {e}") from None


def check_feature_budget(name: str, centres: tuple[int, ...], budget: int) -> None:
    """Refuses a full tensor grid of more than ``budget`` features, suggesting what to do."""
    features = math.prod(centres)
    if features > budget:
        fewer = max(2, int(budget ** (1 / len(centres))))
        raise ConfigError(
            f"{name}: an RBF grid of {' x '.join(map(str, centres))} = {features:,} features "
            f"exceeds its feature budget of {budget:,} ({name}.feature_budget); use LLR "
            f"(--approx llr) or fewer centres (e.g. {name}.centres = "
            f"{[fewer] * len(centres)})"
        )


def _rbf_ranges(config, name, angle_dims, action_low, action_high):
    n_state = angle_dims.size - (0 if action_low is None else action_low.size)
    if config.lower:
        if len(config.lower) != angle_dims.size:
            raise ConfigError(
                f"{name}.lower and {name}.upper must give one value per input "
                f"({angle_dims.size}), got {len(config.lower)}"
            )
        return config.lower, config.upper
    lower, upper = [], []
    for j, is_angle in enumerate(angle_dims):
        if j >= n_state:
            lower.append(float(action_low[j - n_state]))
            upper.append(float(action_high[j - n_state]))
        elif is_angle:
            lower.append(-math.pi)
            upper.append(math.pi)
        else:
            raise ConfigError(
                f"{name}.lower and {name}.upper must be given: input {j} is not an angle, "
                f"so its RBF centre range is unknown (mlac.defaults.resolve sets it from the "
                f"experiment's input ranges)"
            )
    return tuple(lower), tuple(upper)
