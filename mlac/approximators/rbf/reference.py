"""Reference normalized RBF approximator (paper Sec. IV-A, eqs. (6)-(7)) in plain numpy."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mlac.angles import wrap_angle


def grid_centres(lower: np.ndarray, upper: np.ndarray, n_centres: Sequence[int]) -> np.ndarray:
    """Centres c_i of the full tensor grid, first input dimension varying fastest.

    Args:
      lower: The first centre per input dimension, shape (in_dim,).
      upper: The last centre per input dimension, shape (in_dim,).
      n_centres: Number of equidistant centres N_j per input dimension (end points included).

    Returns:
      The centres, shape (prod_j N_j, in_dim); centre i has the grid index (n_0, n_1, ...)
      with i = n_0 + N_0 n_1 + N_0 N_1 n_2 + ...
    """
    axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(lower, upper, n_centres, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    # Fortran order of the ij-grid makes the first dimension vary fastest.
    return np.stack([g.reshape(-1, order="F") for g in mesh], axis=1)


def grid_precision(
    lower: np.ndarray, upper: np.ndarray, n_centres: Sequence[int], isect: float
) -> np.ndarray:
    """The diagonal of B^-1 in eq. (7): A_jj = -8 ln(isect) / d_j^2 (Sec. V).

    With this precision two neighbouring Gaussians, d_j = (upper_j - lower_j) / (N_j - 1)
    apart, meet at height ``isect`` halfway between their centres:
    exp(-A_jj (d_j / 2)^2 / 2) = isect.

    Returns:
      A_jj per input dimension, shape (in_dim,).
    """
    spacing = (upper - lower) / (np.asarray(n_centres, dtype=np.float64) - 1.0)
    return -8.0 * math.log(isect) / spacing**2


def normalized_features(x: np.ndarray, centres: np.ndarray, precision: np.ndarray) -> np.ndarray:
    """The normalized Gaussian features phi(x) of eqs. (6)-(7).

    phi_i = exp(q_i) / sum_j exp(q_j) with q_i = -(x - c_i)^T A (x - c_i) / 2. The largest
    q is subtracted first (which cancels in the ratio), so that phi stays finite and sums to
    one far outside the grid, where every unnormalized Gaussian underflows.

    Args:
      x: The input (angles already wrapped if they are to be), shape (in_dim,).
      centres: c_i, shape (n_features, in_dim).
      precision: The diagonal A of B^-1, shape (in_dim,).

    Returns:
      phi(x), shape (n_features,).
    """
    q = -0.5 * np.sum(precision * (x - centres) ** 2, axis=1)
    unnormalized = np.exp(q - q.max())
    return unnormalized / unnormalized.sum()


def feature_gradients(
    x: np.ndarray, centres: np.ndarray, precision: np.ndarray, phi: np.ndarray
) -> np.ndarray:
    """The gradients of the normalized features (Sec. IV-A).

    grad phi_i = -phi_i [A (x - c_i) + sum_j grad phi~_j / sum_j phi~_j]
               = phi_i [g_i - sum_j phi_j g_j],   with g_i = grad ln phi~_i = -A (x - c_i).

    Args:
      x: The input the features were computed at, shape (in_dim,).
      centres: c_i, shape (n_features, in_dim).
      precision: The diagonal A of B^-1, shape (in_dim,).
      phi: phi(x), shape (n_features,).

    Returns:
      d phi_i / d x_j, shape (n_features, in_dim).
    """
    g = -precision * (x - centres)
    return phi[:, None] * (g - phi @ g)


class ReferenceRBF:
    """y = theta^T phi(x) with the normalized RBFs of eqs. (6)-(7) on an equidistant grid.

    The reference for ``mlac.approximators.rbf.fast.RBF``: the same constructor arguments, the same
    results. Learning is the gradient step with accumulating eligibility traces,
    z <- trace_decay * z + phi(x), theta[:, o] += learning_rate * error[o] * z (eqs. (1b)-(1c),
    (2) and (5) of the paper, with ``error`` the TD error, delta * Delta u or the model's
    prediction error). theta starts at 0; the outputs are not clipped (``output_bounds`` is
    only stored). With ``wrap_angles``, angle inputs are wrapped to [-pi, pi) before the
    features are computed, and the Jacobian is taken with respect to the unwrapped input.

    Args:
      n_centres: Number of centres N_j >= 2 per input dimension (in_dim = its length).
      lower: The first centre per input dimension (e.g. -pi).
      upper: The last centre per input dimension (> lower).
      out_dim: Number of outputs (columns of theta).
      isect: Height in (0, 1) at which neighbouring Gaussians intersect (Sec. V).
      learning_rate: alpha >= 0.
      trace_decay: gamma * lambda in [0, 1] (0: no traces).
      angle_dims: One bool per input dimension, True for angles (None: none).
      output_bounds: (low, high) of the outputs: stored, never applied.
      wrap_angles: Wrap the angle inputs to [-pi, pi) before computing the features.
    """

    def __init__(
        self,
        n_centres: Sequence[int],
        lower: Sequence[float],
        upper: Sequence[float],
        *,
        out_dim: int = 1,
        isect: float = 0.5,
        learning_rate: float,
        trace_decay: float = 0.0,
        angle_dims: Sequence[bool] | np.ndarray | None = None,
        output_bounds: tuple | None = None,
        wrap_angles: bool = True,
    ) -> None:
        self.n_centres = tuple(int(n) for n in n_centres)
        self.in_dim = len(self.n_centres)
        self.out_dim = int(out_dim)
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        self.isect = float(isect)
        self.learning_rate = float(learning_rate)
        self.trace_decay = float(trace_decay)
        if angle_dims is None:
            angle_dims = np.zeros(self.in_dim, dtype=bool)
        self.angle_dims = np.asarray(angle_dims, dtype=bool)
        self.output_bounds = output_bounds
        self.wrap_angles = bool(wrap_angles)

        self.centres = grid_centres(self.lower, self.upper, self.n_centres)
        self.precision = grid_precision(self.lower, self.upper, self.n_centres, self.isect)
        self.n_features = self.centres.shape[0]
        self.theta = np.zeros((self.n_features, self.out_dim))
        self.traces = np.zeros(self.n_features)

    def _features_input(self, x: np.ndarray) -> np.ndarray:
        """x as a float vector, with the angles wrapped to [-pi, pi) if ``wrap_angles``."""
        x = np.array(x, dtype=np.float64).reshape(self.in_dim)
        if self.wrap_angles:
            x[self.angle_dims] = wrap_angle(x[self.angle_dims])
        return x

    def features(self, x: np.ndarray) -> np.ndarray:
        """phi(x) of eq. (6), shape (n_features,)."""
        return normalized_features(self._features_input(x), self.centres, self.precision)

    def value(self, x: np.ndarray) -> np.ndarray:
        """y = theta^T phi(x), shape (out_dim,)."""
        return self.theta.T @ self.features(x)

    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """y = theta^T phi(x), shape (out_dim,), and dy/dx = theta^T dphi/dx, (out_dim, in_dim).

        The wrap of the angles has derivative 1, so the Jacobian with respect to the
        unwrapped input is that at the wrapped one.
        """
        xf = self._features_input(x)
        phi = normalized_features(xf, self.centres, self.precision)
        dphi = feature_gradients(xf, self.centres, self.precision, phi)
        return self.theta.T @ phi, self.theta.T @ dphi

    def update(self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float) -> None:
        """The gradient step with accumulating traces (eqs. (1b)-(1c), (2), (5)).

        z <- trace_decay * z + phi(x), then theta[:, o] += learning_rate * error[o] * z
        (phi(x) is the gradient of theta^T phi(x) with respect to theta).

        Args:
          x: Input, shape (in_dim,).
          error: The factor per output (a number or shape (out_dim,)).
          target: Unused by the RBF (memory-based approximators store it).
        """
        del target
        error = np.broadcast_to(np.asarray(error, dtype=np.float64), (self.out_dim,))
        self.traces = self.trace_decay * self.traces + self.features(x)
        self.theta = self.theta + np.outer(self.traces, self.learning_rate * error)

    def adjust(self, x: np.ndarray, error: np.ndarray | float, learning_rate: float) -> None:
        """The gradient step without traces: theta[:, o] += learning_rate * error[o] * phi(x)."""
        error = np.broadcast_to(np.asarray(error, dtype=np.float64), (self.out_dim,))
        self.theta = self.theta + np.outer(self.features(x), learning_rate * error)

    def update_towards(self, x: np.ndarray, target: np.ndarray) -> None:
        """A supervised step towards ``target``: ``update(x, target - f(x), target)``."""
        target = np.asarray(target, dtype=np.float64)
        self.update(x, target - self.value(x), target)

    def reset_traces(self) -> None:
        """z = 0 (start of an episode)."""
        self.traces = np.zeros(self.n_features)

    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of ``theta`` (n_features, out_dim) and ``traces`` (n_features,)."""
        return {"theta": self.theta.copy(), "traces": self.traces.copy()}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restores ``theta`` and ``traces``, e.g. from a fast ``RBF.state_dict()``."""
        theta = np.asarray(state["theta"], dtype=np.float64)
        traces = np.asarray(state["traces"], dtype=np.float64)
        if theta.shape != self.theta.shape or traces.shape != self.traces.shape:
            raise ValueError(
                f"state must hold theta {self.theta.shape} and traces {self.traces.shape}, "
                f"got {theta.shape} and {traces.shape}"
            )
        self.theta = theta.copy()
        self.traces = traces.copy()
