"""The one interface every learned function (critic, actor, process and reference model) has."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from mlac.errors import NonFiniteError


def as_bool_mask(angle_dims: Sequence[bool] | np.ndarray | None, in_dim: int) -> np.ndarray:
    """Validates an angle mask: one bool per input dimension (None: no angles)."""
    if angle_dims is None:
        return np.zeros(in_dim, dtype=np.bool_)
    mask = np.asarray(angle_dims, dtype=np.bool_).reshape(-1)
    if mask.shape != (in_dim,):
        raise ValueError(
            f"angle_dims must have one entry per input dimension ({in_dim}), got {mask.shape[0]}"
        )
    return mask


def as_bounds(
    bounds: tuple[Sequence[float] | float, Sequence[float] | float] | None, out_dim: int
) -> tuple[np.ndarray, np.ndarray]:
    """Validates output bounds (low, high), each a scalar or one value per output."""
    if bounds is None:
        return np.full(out_dim, -np.inf), np.full(out_dim, np.inf)
    low = np.broadcast_to(np.asarray(bounds[0], dtype=np.float64), (out_dim,)).copy()
    high = np.broadcast_to(np.asarray(bounds[1], dtype=np.float64), (out_dim,)).copy()
    if np.any(np.isnan(low)) or np.any(np.isnan(high)) or np.any(low > high):
        raise ValueError(f"output_bounds must satisfy low <= high, got low={low}, high={high}")
    return low, high


class Approximator(ABC):
    """A function y = f(x) that is linear in its parameters (the paper's Section III).

    The agents use only this interface, so any approximator may serve as the critic
    V(x), the actor pi(x), the process model f(x, u) or the reference model R(x):

    * ``value(x)`` -- the output y, shape ``(out_dim,)``;
    * ``value_and_jacobian(x)`` -- y and the input Jacobian dy/dx, shape
      ``(out_dim, in_dim)`` (used for the MLAC policy gradient, eq. (3), and the
      RMAC Taylor inverse);
    * ``predict(X)`` -- batched outputs, shape ``(n, out_dim)``, and
      ``predict_and_jacobians(X)`` -- with their Jacobians, shape ``(n, out_dim, in_dim)``;
    * ``update(x, error, target)`` -- the gradient step with eligibility traces,
      ``z <- gamma*lambda*z + grad_params f(x)``, ``params <- params + alpha*error*z``
      (eqs. (1b)-(1c), (2), (5) and the process-model update); ``target`` is the
      output the caller associates with ``x`` (V(x_k), the applied action, the
      measured next state, x_r), which memory-based approximators store;
    * ``reset_traces()`` (per episode) and ``reset()`` (per learning experiment).

    Attributes:
      in_dim: Number of inputs.
      out_dim: Number of outputs.
      angle_dims: Bool mask of the inputs that are angles (periodic in 2*pi).
      output_low, output_high: Output bounds (e.g. the actor's saturation).
      learning_rate: alpha.
      trace_decay: gamma*lambda, the factor the eligibility traces decay by per update.
    """

    in_dim: int
    out_dim: int
    angle_dims: np.ndarray
    output_low: np.ndarray
    output_high: np.ndarray
    learning_rate: float
    trace_decay: float

    def _init_common(
        self,
        in_dim: int,
        out_dim: int,
        learning_rate: float,
        trace_decay: float,
        angle_dims: Sequence[bool] | np.ndarray | None,
        output_bounds: tuple | None,
    ) -> None:
        if int(in_dim) < 1:
            raise ValueError(f"in_dim must be >= 1, got {in_dim}")
        if int(out_dim) < 1:
            raise ValueError(f"out_dim must be >= 1, got {out_dim}")
        if not (math.isfinite(learning_rate) and learning_rate >= 0):
            raise ValueError(f"learning_rate must be a finite number >= 0, got {learning_rate}")
        if not (0.0 <= trace_decay <= 1.0):
            raise ValueError(f"trace_decay (gamma*lambda) must lie in [0, 1], got {trace_decay}")
        self.in_dim = int(in_dim)
        self.out_dim = int(out_dim)
        self.learning_rate = float(learning_rate)
        self.trace_decay = float(trace_decay)
        self.angle_dims = as_bool_mask(angle_dims, self.in_dim)
        self.output_low, self.output_high = as_bounds(output_bounds, self.out_dim)

    def _check_input(self, x: np.ndarray) -> np.ndarray:
        """Returns x as a contiguous float64 vector, or raises a clear error."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        if x.shape != (self.in_dim,):
            raise ValueError(
                f"{type(self).__name__} expects an input of shape ({self.in_dim},), "
                f"got shape {x.shape}"
            )
        if not np.isfinite(x).all():
            raise NonFiniteError(f"{type(self).__name__} input must be finite, got {x}")
        return x

    def _check_batch(self, xs: np.ndarray) -> np.ndarray:
        xs = np.ascontiguousarray(xs, dtype=np.float64)
        if xs.ndim != 2 or xs.shape[1] != self.in_dim:
            raise ValueError(
                f"{type(self).__name__} expects a batch of shape (n, {self.in_dim}), "
                f"got shape {xs.shape}"
            )
        if not np.isfinite(xs).all():
            raise NonFiniteError(f"{type(self).__name__} inputs must be finite")
        return xs

    def _check_error(self, error: np.ndarray | float) -> np.ndarray:
        e = np.ascontiguousarray(np.broadcast_to(np.asarray(error, np.float64), (self.out_dim,)))
        if not np.isfinite(e).all():
            raise NonFiniteError(f"{type(self).__name__} update error must be finite, got {e}")
        return e

    @abstractmethod
    def value(self, x: np.ndarray) -> np.ndarray:
        """Returns y = f(x), shape (out_dim,)."""

    @abstractmethod
    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Returns y = f(x), shape (out_dim,), and dy/dx, shape (out_dim, in_dim)."""

    @abstractmethod
    def predict(self, xs: np.ndarray) -> np.ndarray:
        """Returns f at each row of xs (shape (n, in_dim)) as shape (n, out_dim)."""

    def predict_and_jacobians(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Returns f and dy/dx at each row of xs (shape (n, in_dim)): shapes (n, out_dim) and
        (n, out_dim, in_dim). Subclasses may do it in one call."""
        pairs = [self.value_and_jacobian(x) for x in np.asarray(xs, np.float64)]
        values = np.array([y for y, _ in pairs]).reshape(len(pairs), self.out_dim)
        jacobians = np.array([j for _, j in pairs]).reshape(len(pairs), self.out_dim, self.in_dim)
        return values, jacobians

    @abstractmethod
    def update(self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float) -> None:
        """Moves the parameters by alpha * error * trace (traces decayed by gamma*lambda)."""

    def update_towards(self, x: np.ndarray, target: np.ndarray) -> None:
        """A supervised step towards ``target`` at x: ``update(x, target - f(x), target)``.

        The process model's update of Algorithm 1 (line 17) and the reference model's of
        eq. (5); subclasses may do it with one evaluation of f(x) instead of two.
        """
        self.update(x, np.asarray(target, np.float64) - self.value(x), target)

    def adjust(self, x: np.ndarray, error: np.ndarray | float, learning_rate: float) -> None:
        """A step of f at x by ``learning_rate * error`` that leaves the eligibility traces
        alone and stores no sample: for updates from replayed or imagined transitions
        (Dyna), which must not disturb the real episode's traces nor fill a memory with
        copies of its own samples. Subclasses say how their parameters move."""
        raise NotImplementedError(f"{type(self).__name__} has no adjust step")

    @abstractmethod
    def reset_traces(self) -> None:
        """Zeroes the eligibility traces (start of an episode)."""

    @abstractmethod
    def reset(self) -> None:
        """Returns to the initial parameters and zero traces (start of an experiment)."""

    @abstractmethod
    def state_dict(self) -> dict[str, np.ndarray]:
        """Returns the learned state as named arrays (saved to .npz, no pickle)."""

    @abstractmethod
    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restores the learned state returned by ``state_dict``."""
