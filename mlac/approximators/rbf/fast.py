"""Normalized radial basis functions on an equidistant grid, linear in parameters (Sec. IV-A)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mlac.approximators.base import Approximator
from mlac.approximators.rbf import _kernels as _k
from mlac.errors import NonFiniteError

_F64 = np.dtype(np.float64)


class RBF(Approximator):
    """Normalized Gaussian RBFs y = theta^T phi(x) (the paper's eqs. (6)-(7)).

    The centres form a full tensor grid: in input dimension j there are ``N_j``
    equidistant centres from ``lower[j]`` to ``upper[j]``, both end points included
    (the paper's Sec. V puts the outer centres at +-pi, +-8pi and +-3), spaced
    d_j = (upper_j - lower_j) / (N_j - 1). Feature i has the flat index
    ``n_0 + N_0 n_1 + N_0 N_1 n_2 + ...`` (the first dimension varies fastest, as in
    the reference code). The diagonal precision B^-1 = A of eq. (7) is chosen from the
    intersection height: A_jj = -8 ln(isect) / d_j^2, i.e. sigma_j = d_j / sqrt(-8 ln isect),
    so that two neighbouring (unnormalized) Gaussians meet at height ``isect`` halfway
    between their centres (Sec. V).

    Features are computed exactly through the factorization of the Gaussians and of
    the normalizer of eq. (6) over the input dimensions, with a log-sum-exp shift per
    dimension: far outside the grid phi stays finite and sums to one.

    Learning (``update``) is the gradient step with accumulating eligibility traces
    z <- trace_decay * z + phi(x), theta[:, o] += learning_rate * error[o] * z:
    eqs. (1b)-(1c) for the critic (error = delta), eq. (2) for the SAC actor
    (error = delta * Delta u) and the gradient steps of the process model and, eq. (5),
    the reference model. There is no learning-rate normalisation and the parameters
    start at 0 (as in the reference code).

    Angle inputs (``angle_dims``) are wrapped to [-pi, pi) before the features are
    computed when ``wrap_angles`` is True (the default). The reference code does not
    wrap (``wrap_angles=False`` reproduces it), which matters for model-predicted
    states slightly beyond +-pi. The centres at -pi and +pi are separate centres in
    both cases (as in the paper and the code); with wrapping, an input of +pi is read
    as -pi.

    ``output_bounds`` are stored (``output_low``/``output_high``) but neither the
    parameters nor the outputs are clipped, as in the reference code: the agents
    saturate the action themselves.

    The instance keeps scratch buffers, so one instance must not be used from several
    threads at once.

    Args:
      n_centres: Number of centres N_j >= 2 per input dimension (in_dim = its length).
      lower: Centre of the first RBF per dimension (the outer centre, e.g. -pi).
      upper: Centre of the last RBF per dimension (> lower).
      out_dim: Number of outputs (columns of theta).
      isect: Intersection height in (0, 1) (Sec. V).
      learning_rate: alpha >= 0.
      trace_decay: gamma * lambda in [0, 1] (0: no traces).
      angle_dims: One bool per input dimension, True for angles (None: none).
      output_bounds: (low, high) of the outputs, stored only (see above).
      wrap_angles: Wrap the angle inputs to [-pi, pi) before computing features.

    Raises:
      ValueError: If a parameter is outside its allowed range; the message names it.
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
        counts = self._validate_counts(n_centres)
        in_dim = len(counts)
        low = self._validate_edges(lower, "lower", in_dim)
        high = self._validate_edges(upper, "upper", in_dim)
        for j in range(in_dim):
            if not low[j] < high[j]:
                raise ValueError(
                    f"lower must be < upper in every dimension, got lower[{j}]={low[j]} "
                    f">= upper[{j}]={high[j]}"
                )
        isect_f = self._as_float(isect, "isect", "a number in (0, 1)")
        if not 0.0 < isect_f < 1.0:
            raise ValueError(f"isect (intersection height) must lie in (0, 1), got {isect}")
        if not isinstance(wrap_angles, bool | np.bool_):
            raise ValueError(f"wrap_angles must be a bool, got {wrap_angles!r}")
        if not isinstance(out_dim, int | np.integer) or isinstance(out_dim, bool):
            raise ValueError(f"out_dim must be an integer >= 1, got {out_dim!r}")
        lr = self._as_float(learning_rate, "learning_rate", "a finite number >= 0")
        decay = self._as_float(trace_decay, "trace_decay", "a number in [0, 1]")
        self._init_common(in_dim, int(out_dim), lr, decay, angle_dims, output_bounds)

        self.isect = isect_f
        self.wrap_angles = bool(wrap_angles)
        self.n_centres = tuple(counts)
        self.lower = low
        self.upper = high
        self.spacing = (high - low) / (np.asarray(counts, dtype=np.float64) - 1.0)
        self._prec = np.ascontiguousarray(-8.0 * math.log(isect_f) / self.spacing**2)
        self._widths = self.spacing / math.sqrt(-8.0 * math.log(isect_f))
        self._axes = [np.linspace(low[j], high[j], counts[j]) for j in range(in_dim)]
        self._cent = np.ascontiguousarray(np.concatenate(self._axes))

        n_features = int(np.prod(counts))
        meta = np.zeros((4, in_dim), dtype=np.int64)
        meta[0] = counts
        meta[1] = np.concatenate(([0], np.cumsum(counts)[:-1]))
        meta[2] = np.concatenate(([1], np.cumprod(counts)[:-1]))
        meta[3] = self.angle_dims & self.wrap_angles
        self._meta = meta
        self._n_features = n_features

        self._theta = np.zeros((self.out_dim, n_features))  # transposed: contiguous per output
        self._traces = np.zeros(n_features)
        self._pq = np.zeros((2, self._cent.shape[0]))
        self._iscr = np.zeros((3, in_dim), dtype=np.int64)
        self._phi = np.zeros(n_features)
        self._scratch_z = np.zeros(n_features)  # adjust's trace: phi(x) alone
        self._jac = np.zeros((self.out_dim, in_dim))
        self._jac_batch = self._jac[None]  # the scratch Jacobian of a batch without Jacobians
        self._err = np.zeros(self.out_dim)
        self._in_shape = (in_dim,)

    # ----------------------------------------------------------------- validation
    @staticmethod
    def _validate_counts(n_centres: Sequence[int]) -> list[int]:
        try:
            raw = list(n_centres)
        except TypeError:
            raise ValueError(
                f"n_centres must be a sequence of integers >= 2, got {n_centres!r}"
            ) from None
        if not raw:
            raise ValueError("n_centres must have at least one entry (one per input dimension)")
        counts = []
        for j, n in enumerate(raw):
            if isinstance(n, bool) or not isinstance(n, int | np.integer) or int(n) < 2:
                raise ValueError(f"n_centres[{j}] must be an integer >= 2, got {n!r}")
            counts.append(int(n))
        return counts

    @staticmethod
    def _as_float(value: float, name: str, allowed: str) -> float:
        if isinstance(value, bool):
            raise ValueError(f"{name} must be {allowed}, got {value!r}")
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be {allowed}, got {value!r}") from None

    @staticmethod
    def _validate_edges(edges: Sequence[float], name: str, in_dim: int) -> np.ndarray:
        try:
            arr = np.asarray(edges, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a sequence of {in_dim} finite numbers") from None
        if arr.shape != (in_dim,):
            raise ValueError(
                f"{name} must have one entry per input dimension (len(n_centres) = {in_dim}), "
                f"got {arr.shape[0]}"
            )
        if not np.isfinite(arr).all():
            raise ValueError(f"{name} must be finite, got {arr}")
        return arr

    def _input(self, x: np.ndarray) -> np.ndarray:
        # Fast path for the common case; finiteness is checked inside the kernels.
        if (
            type(x) is np.ndarray
            and x.dtype is _F64
            and x.shape == self._in_shape
            and x.flags.c_contiguous
        ):
            return x
        return self._check_input(x)

    def _raise_bad_input(self, x: np.ndarray) -> None:
        raise NonFiniteError(f"{type(self).__name__} input x must be finite, got {x}")

    # ---------------------------------------------------------------- properties
    @property
    def n_features(self) -> int:
        """Number of RBFs, prod_j N_j."""
        return self._n_features

    @property
    def centres(self) -> np.ndarray:
        """The centres c_i, shape (n_features, in_dim), first dimension varying fastest."""
        grids = np.meshgrid(*self._axes, indexing="ij")
        # Fortran order of the ij-grid makes the first dimension vary fastest.
        return np.stack([g.reshape(-1, order="F") for g in grids], axis=1)

    @property
    def widths(self) -> np.ndarray:
        """sigma_j = d_j / sqrt(-8 ln isect) per input dimension (B = diag(sigma^2) in eq. (7))."""
        return self._widths.copy()

    @property
    def precision(self) -> np.ndarray:
        """The diagonal of B^-1 in eq. (7), A_jj = -8 ln(isect) / d_j^2."""
        return self._prec.copy()

    @property
    def theta(self) -> np.ndarray:
        """Read-only view of the parameters, shape (n_features, out_dim)."""
        v = self._theta.T
        v.flags.writeable = False
        return v

    @property
    def traces(self) -> np.ndarray:
        """Read-only view of the eligibility traces z, shape (n_features,)."""
        v = self._traces.view()
        v.flags.writeable = False
        return v

    # ------------------------------------------------------------------ evaluation
    def features(self, x: np.ndarray) -> np.ndarray:
        """Returns the normalized features phi(x) of eq. (6), shape (n_features,).

        Args:
          x: Input, shape (in_dim,).

        Raises:
          ValueError: If x has the wrong shape or is not finite.
        """
        x = self._input(x)
        phi = np.empty(self._n_features)
        if _k.features(x, self._cent, self._prec, self._meta, self._pq, self._iscr, phi):
            self._raise_bad_input(x)
        return phi

    def value(self, x: np.ndarray) -> np.ndarray:
        """Returns y = theta^T phi(x) (eqs. (6)-(7)), shape (out_dim,).

        Args:
          x: Input, shape (in_dim,).

        Raises:
          ValueError: If x has the wrong shape or is not finite.
        """
        x = self._input(x)
        y = np.empty(self.out_dim)
        if _k.value_jacobian(
            x, self._cent, self._prec, self._meta, self._pq, self._iscr, self._theta, y,
            self._jac, False,
        ):  # fmt: skip
            self._raise_bad_input(x)
        return y

    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Returns y = theta^T phi(x), shape (out_dim,), and dy/dx, shape (out_dim, in_dim).

        Uses the paper's gradient of the normalized RBFs (Sec. IV-A),
        d phi_i / dx = -phi_i (A (x - c_i) - sum_j phi_j A (x - c_j)), and
        dy_o/dx = sum_i theta[i, o] d phi_i / dx. With angle wrapping, the Jacobian is
        taken with respect to the unwrapped input (the wrap has derivative 1).

        Args:
          x: Input, shape (in_dim,).

        Raises:
          ValueError: If x has the wrong shape or is not finite.
        """
        x = self._input(x)
        y = np.empty(self.out_dim)
        jac = np.empty((self.out_dim, self.in_dim))
        if _k.value_jacobian(
            x, self._cent, self._prec, self._meta, self._pq, self._iscr, self._theta, y, jac, True
        ):
            self._raise_bad_input(x)
        return y, jac

    def predict(self, xs: np.ndarray) -> np.ndarray:
        """Returns theta^T phi at each row of xs (shape (n, in_dim)) as shape (n, out_dim).

        Raises:
          ValueError: If xs has the wrong shape or is not finite.
        """
        return self._predict(xs, False)[0]

    def predict_and_jacobians(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Returns theta^T phi and its Jacobian (as ``value_and_jacobian``) at each row of xs:
        shapes (n, out_dim) and (n, out_dim, in_dim).

        Raises:
          ValueError: If xs has the wrong shape or is not finite.
        """
        return self._predict(xs, True)

    def _predict(self, xs: np.ndarray, with_jacobians: bool) -> tuple[np.ndarray, np.ndarray]:
        xs = self._check_batch(xs)
        ys = np.empty((xs.shape[0], self.out_dim))
        jacs = (
            np.empty((xs.shape[0], self.out_dim, self.in_dim))
            if with_jacobians
            else self._jac_batch
        )
        if _k.predict(
            xs, self._cent, self._prec, self._meta, self._pq, self._iscr, self._theta, ys,
            jacs, with_jacobians,
        ):  # fmt: skip
            raise NonFiniteError(f"{type(self).__name__} inputs must be finite")
        return ys, jacs

    # -------------------------------------------------------------------- learning
    def update(self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float) -> None:
        """Gradient step with accumulating traces (eqs. (1b)-(1c), (2), (5)).

        z <- trace_decay * z + phi(x), then theta[:, o] += learning_rate * error[o] * z.

        Args:
          x: Input, shape (in_dim,).
          error: The scalar factor per output (TD error delta for the critic,
            delta * Delta u for the SAC actor, prediction error for the models):
            a number or shape (out_dim,).
          target: The output the caller associates with x. The RBF does not use it
            (it is part of the interface for memory-based approximators); only its
            size (out_dim) is checked.

        Raises:
          ValueError: If x, error or target has the wrong shape, or x or error is not
            finite. Nothing is changed then.
        """
        x = self._input(x)
        err = self._err
        if isinstance(error, float):
            err.fill(error)
        elif type(error) is np.ndarray and error.dtype is _F64 and error.shape == err.shape:
            err = error
        else:
            shape = np.shape(error)
            if shape not in ((), (1,), (self.out_dim,)):
                raise ValueError(
                    f"{type(self).__name__} update error must be a number or have shape "
                    f"({self.out_dim},), got shape {shape}"
                )
            err = self._check_error(error)
        if not (isinstance(target, float) and self.out_dim == 1):
            size = target.size if type(target) is np.ndarray else np.size(target)
            if size != self.out_dim:
                raise ValueError(
                    f"{type(self).__name__} update target must have {self.out_dim} element(s), "
                    f"got shape {np.shape(target)}"
                )
        code = _k.update(
            x, self._cent, self._prec, self._meta, self._pq, self._iscr, self._phi, self._theta,
            self._traces, err, self.learning_rate, self.trace_decay,
        )  # fmt: skip
        if code == _k.BAD_INPUT:
            self._raise_bad_input(x)
        if code == _k.BAD_ERROR:
            raise NonFiniteError(f"{type(self).__name__} update error must be finite, got {err}")

    def adjust(self, x: np.ndarray, error: np.ndarray | float, learning_rate: float) -> None:
        """The gradient step without traces: theta[:, o] += learning_rate * error[o] * phi(x)
        (``update``'s kernel on a scratch trace with decay 0: z = phi(x))."""
        x = self._input(x)
        err = self._check_error(error)
        code = _k.update(
            x, self._cent, self._prec, self._meta, self._pq, self._iscr, self._phi, self._theta,
            self._scratch_z, err, float(learning_rate), 0.0,
        )  # fmt: skip
        if code == _k.BAD_INPUT:
            self._raise_bad_input(x)

    def reset_traces(self) -> None:
        """Zeroes the eligibility traces z (start of an episode)."""
        self._traces.fill(0.0)

    def reset(self) -> None:
        """Sets theta = 0 and z = 0 (start of a learning experiment)."""
        self._theta.fill(0.0)
        self._traces.fill(0.0)

    # ---------------------------------------------------------------- persistence
    def state_dict(self) -> dict[str, np.ndarray]:
        """Returns copies of the parameters ``theta`` (n_features, out_dim) and ``traces``."""
        return {"theta": self._theta.T.copy(), "traces": self._traces.copy()}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restores ``theta`` and ``traces`` from ``state_dict`` (shapes and finiteness checked).

        Raises:
          ValueError: If a key is missing or an array has the wrong shape or is not finite.
        """
        shapes = {"theta": (self._n_features, self.out_dim), "traces": self._traces.shape}
        new = {}
        for key, shape in shapes.items():
            if key not in state:
                raise ValueError(f"state must contain {key!r} (keys: {sorted(state)})")
            arr = np.asarray(state[key], dtype=np.float64)
            if arr.shape != shape:
                raise ValueError(f"state[{key!r}] must have shape {shape}, got {arr.shape}")
            if not np.isfinite(arr).all():
                raise ValueError(f"state[{key!r}] must be finite")
            new[key] = arr
        self._theta[...] = new["theta"].T
        self._traces[...] = new["traces"]

    def __repr__(self) -> str:
        return (
            f"RBF(n_centres={list(self.n_centres)}, lower={self.lower.tolist()}, "
            f"upper={self.upper.tolist()}, out_dim={self.out_dim}, isect={self.isect}, "
            f"learning_rate={self.learning_rate}, trace_decay={self.trace_decay}, "
            f"angle_dims={self.angle_dims.tolist()}, wrap_angles={self.wrap_angles})"
        )
