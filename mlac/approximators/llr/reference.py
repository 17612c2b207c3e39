"""Reference local linear regression over a sample memory (paper Sec. IV-B) in plain numpy."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mlac.angles import TWO_PI, wrap_angle, wrap_difference
from mlac.approximators.llr.settings import RCOND


def l1_distances(
    x: np.ndarray, inputs: np.ndarray, weights: np.ndarray, angle_dims: np.ndarray
) -> np.ndarray:
    """Weighted L1 distances sum_j w_j |x_j - input_ij|, angles the short way round the circle.

    Args:
      x: The query, angles wrapped to [-pi, pi), shape (in_dim,).
      inputs: Stored inputs, angles wrapped, shape (n, in_dim).
      weights: w_j >= 0, shape (in_dim,).
      angle_dims: Bool mask of the angle inputs, shape (in_dim,).

    Returns:
      The distances, shape (n,).
    """
    gap = np.abs(x - inputs)
    gap[:, angle_dims] = np.minimum(gap[:, angle_dims], TWO_PI - gap[:, angle_dims])
    return np.sum(weights * gap, axis=1)


@dataclass
class LocalModel:
    """The result of a query: the neighbours and the local linear model y = b + S D.

    Attributes:
      rows: Memory rows of the neighbours, nearest first, shape (kk,).
      distances: Their distances to the query, shape (kk,).
      offsets: Their query-centred inputs D_i = input_i - x (angles wrapped), (kk, in_dim).
      value: b, the model at the query, shape (out_dim,).
      slope: S = dy/dx, shape (out_dim, in_dim).
      fell_back: True if the nearest-neighbour fallback gave value and slope.
    """

    rows: np.ndarray
    distances: np.ndarray
    offsets: np.ndarray
    value: np.ndarray
    slope: np.ndarray
    fell_back: bool

    def fitted(self) -> np.ndarray:
        """The model's values b + S D_i at the neighbours, shape (kk, out_dim)."""
        return self.value + self.offsets @ self.slope.T


def fit_linear_model(
    offsets: np.ndarray, outputs: np.ndarray, weights: np.ndarray, rcond: float
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares fit of y = b + S D to the neighbours (paper Sec. IV-B, step 2).

    The slope is the minimum-norm least-squares solution of the mean-centred system
    (D_i - mean D) S^T = y_i - mean y, solved in the distance metric's units (column j
    scaled by the distance weight w_j, a zero weight taken as 1) with the singular values at
    most ``rcond`` times the largest one treated as zero. The bias then follows from the
    means: b = mean y - S mean D. With full rank this is ordinary least squares with a bias
    column; identical neighbour inputs give slope 0 and the mean of their outputs.

    Args:
      offsets: D, shape (kk, in_dim).
      outputs: The neighbours' stored outputs y_i, shape (kk, out_dim).
      weights: The distance weights, shape (in_dim,).
      rcond: The relative singular-value cut-off, in [0, 1).

    Returns:
      b, shape (out_dim,), and S, shape (out_dim, in_dim).
    """
    scale = np.where(weights > 0.0, weights, 1.0)
    mean_d = offsets.mean(axis=0)
    mean_y = outputs.mean(axis=0)
    # D - mean D, taken relative to the first neighbour, so that identical inputs have exactly
    # zero spread: the mean of equal numbers can be off in the last bit, and the relative
    # cut-off cannot tell such rounding noise from a real spread when it is all there is.
    spread = offsets - offsets[0]
    centred = spread - spread.mean(axis=0)
    scaled_slope_t = np.linalg.lstsq(centred * scale, outputs - mean_y, rcond=rcond)[0]
    slope = scaled_slope_t.T * scale
    return mean_y - slope @ mean_d, slope


def strictly_inside_box(offsets: np.ndarray) -> bool:
    """Whether the query (D = 0) lies strictly inside the neighbours' axis-aligned box."""
    return bool(np.all((offsets.min(axis=0) < 0.0) & (offsets.max(axis=0) > 0.0)))


class ReferenceLLR:
    """Local linear regression over a memory of at most ``memory_size`` samples (Sec. IV-B).

    The reference for ``mlac.approximators.llr.fast.LLR``: the same constructor arguments, the same
    results. Each memory row holds an input (angles wrapped to [-pi, pi)), an output, a
    redundancy score and an eligibility trace. A query at x (``query``):

    1. takes the kk = min(fill, neighbours) nearest rows by the weighted L1 distance, sorted
       by (distance, row);
    2. fits the local linear model y = b + S D, D = input - x (``fit_linear_model``);
    3. returns b as the value and S as the Jacobian. With ``nearest_fallback``, a query not
       strictly inside the neighbours' box in every input gets the nearest row's output and
       a zero Jacobian instead. An empty memory gives 0 and a zero Jacobian.

    See ``update`` for learning. The fast class's neighbour cache never changes a result, so
    ``cache_size`` is accepted and ignored here.

    Args:
      in_dim: Number of inputs.
      out_dim: Number of outputs.
      memory_size: Most samples stored (N >= 1).
      neighbours: Neighbours per local model, in_dim + 1 <= k <= memory_size.
      learning_rate: alpha, the step on the stored outputs per update.
      trace_decay: gamma * lambda in [0, 1].
      distance_weights: Weight per input of the L1 distance (default ones).
      angle_dims: Bool per input, True for angles.
      output_bounds: (low, high), scalars or one per output, for the stored outputs.
      nearest_fallback: Use the nearest row's output outside the neighbours' box.
      score: "distance" or "residual", the redundancy score that decides replacement.
      score_smoothing: Weight of the old score when a neighbour's score is updated, [0, 1].
      rcond: Relative singular-value cut-off of the local fit, [0, 1).
      cache_size: Ignored (the fast class's neighbour cache).
    """

    def __init__(
        self,
        in_dim: int,
        out_dim: int = 1,
        *,
        memory_size: int,
        neighbours: int,
        learning_rate: float,
        trace_decay: float = 0.0,
        distance_weights: Sequence[float] | np.ndarray | None = None,
        angle_dims: Sequence[bool] | np.ndarray | None = None,
        output_bounds: tuple | None = None,
        nearest_fallback: bool = True,
        score: str = "distance",
        score_smoothing: float = 0.95,
        rcond: float = RCOND,
        cache_size: int = 4,
        search: str = "brute",
    ) -> None:
        del cache_size, search  # speed settings: the reference searches by brute force
        if score not in ("distance", "residual"):
            raise ValueError(f"score must be 'distance' or 'residual', got {score!r}")
        self.in_dim = int(in_dim)
        self.out_dim = int(out_dim)
        self.memory_size = int(memory_size)
        self.neighbours = int(neighbours)
        self.learning_rate = float(learning_rate)
        self.trace_decay = float(trace_decay)
        if distance_weights is None:
            distance_weights = np.ones(self.in_dim)
        self.distance_weights = np.asarray(distance_weights, dtype=np.float64)
        if angle_dims is None:
            angle_dims = np.zeros(self.in_dim, dtype=bool)
        self.angle_dims = np.asarray(angle_dims, dtype=bool)
        low, high = (-np.inf, np.inf) if output_bounds is None else output_bounds
        self.output_low = np.broadcast_to(np.asarray(low, np.float64), (self.out_dim,)).copy()
        self.output_high = np.broadcast_to(np.asarray(high, np.float64), (self.out_dim,)).copy()
        self.nearest_fallback = bool(nearest_fallback)
        self.score = score
        self.score_smoothing = float(score_smoothing)
        self.rcond = float(rcond)
        self.reset()

    # ------------------------------------------------------------------ memory

    def reset(self) -> None:
        """Empties the memory (start of an experiment)."""
        self.fill = 0
        self._inputs = np.zeros((self.memory_size, self.in_dim))
        self._outputs = np.zeros((self.memory_size, self.out_dim))
        self._scores = np.zeros(self.memory_size)
        self._traces = np.zeros(self.memory_size)

    @property
    def inputs(self) -> np.ndarray:
        """Stored inputs, (fill, in_dim), angles wrapped to [-pi, pi)."""
        return self._inputs[: self.fill]

    @property
    def outputs(self) -> np.ndarray:
        """Stored outputs, (fill, out_dim)."""
        return self._outputs[: self.fill]

    @property
    def scores(self) -> np.ndarray:
        """Redundancy scores, (fill,)."""
        return self._scores[: self.fill]

    @property
    def traces(self) -> np.ndarray:
        """Eligibility traces, (fill,)."""
        return self._traces[: self.fill]

    def reset_traces(self) -> None:
        """Zeroes the eligibility traces (start of an episode)."""
        self._traces[:] = 0.0

    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of the filled rows of the memory and the fill count (as ``LLR.state_dict``)."""
        return {
            "inputs": self.inputs.copy(),
            "outputs": self.outputs.copy(),
            "scores": self.scores.copy(),
            "traces": self.traces.copy(),
            "fill": np.array(self.fill, dtype=np.int64),
        }

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restores a memory, e.g. from a fast ``LLR.state_dict()``."""
        n = int(state["fill"])
        if not 0 <= n <= self.memory_size:
            raise ValueError(f"fill must lie in [0, {self.memory_size}], got {n}")
        self.reset()
        self.fill = n
        self._inputs[:n] = np.asarray(state["inputs"], np.float64)[:n]
        self._outputs[:n] = np.asarray(state["outputs"], np.float64)[:n]
        self._scores[:n] = np.asarray(state["scores"], np.float64)[:n]
        self._traces[:n] = np.asarray(state["traces"], np.float64)[:n]

    # ------------------------------------------------------------------ queries

    def _wrapped(self, x: np.ndarray) -> np.ndarray:
        """x as a float vector with the angles wrapped to [-pi, pi), as the memory stores it."""
        x = np.array(x, dtype=np.float64).reshape(self.in_dim)
        x[self.angle_dims] = wrap_angle(x[self.angle_dims])
        return x

    def query(self, x: np.ndarray) -> LocalModel:
        """The neighbours of x and the local linear model there (Sec. IV-B, steps 1-3).

        Args:
          x: The query, shape (in_dim,) (angles need not be wrapped).
        """
        x = self._wrapped(x)
        distances = l1_distances(x, self.inputs, self.distance_weights, self.angle_dims)
        rows = np.argsort(distances, kind="stable")[: self.neighbours]
        offsets = self.inputs[rows] - x
        offsets[:, self.angle_dims] = wrap_difference(offsets[:, self.angle_dims])
        model = LocalModel(
            rows=rows,
            distances=distances[rows],
            offsets=offsets,
            value=np.zeros(self.out_dim),
            slope=np.zeros((self.out_dim, self.in_dim)),
            fell_back=False,
        )
        if len(rows) == 0:
            return model
        if self.nearest_fallback and not strictly_inside_box(offsets):
            model.value = self.outputs[rows[0]].copy()
            model.fell_back = True
            return model
        model.value, model.slope = fit_linear_model(
            offsets, self.outputs[rows], self.distance_weights, self.rcond
        )
        return model

    def value(self, x: np.ndarray) -> np.ndarray:
        """y = f(x), shape (out_dim,)."""
        return self.query(x).value

    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """y = f(x), shape (out_dim,), and dy/dx (the local slope), shape (out_dim, in_dim)."""
        model = self.query(x)
        return model.value, model.slope

    # ------------------------------------------------------------------ learning

    def update(self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float) -> None:
        """One learning step: move the neighbours, insert (x, target), step by alpha*error*trace.

        1. Decay every trace by ``trace_decay``.
        2. Query x (``query``).
        3. Set the neighbours' traces to 1 (only the nearest one after a fallback).
        4. Smooth the neighbours: overwrite each one's output with the local model's value
           there (not after a fallback) and smooth its score,
           score <- score_smoothing * score + (1 - score_smoothing) * new, with new its
           distance to x ("distance") or its squared residual ("residual"; 0 after a
           fallback).
        5. Insert (x, target) into the next free row or, once the memory is full, over the
           row with the smallest score (the lowest row on ties). Its score: the mean
           neighbour distance (||x|| in an empty memory), resp. ||f(x) - target||^2. Its
           trace: 1.
        6. Add learning_rate * error * trace to every stored output.
        7. Clip the stored outputs to the output bounds.

        Args:
          x: Input, shape (in_dim,).
          error: The factor per output (a number or shape (out_dim,)).
          target: The output stored with x (a number or shape (out_dim,)).
        """
        error = np.broadcast_to(np.asarray(error, dtype=np.float64), (self.out_dim,))
        self._learn(x, error, target)

    def update_towards(self, x: np.ndarray, target: np.ndarray) -> None:
        """``update(x, target - f(x), target)`` with f(x) from this update's own query."""
        self._learn(x, None, target)

    def adjust(self, x: np.ndarray, error: np.ndarray | float, learning_rate: float) -> None:
        """The stored outputs of the neighbours of x (the nearest only after a fallback, as
        ``update``'s step 3) move by ``learning_rate * error``, clipped to the output
        bounds; nothing is inserted, and no trace or score changes."""
        error = np.broadcast_to(np.asarray(error, dtype=np.float64), (self.out_dim,))
        model = self.query(x)
        rows = model.rows[:1] if model.fell_back else model.rows
        stepped = self._outputs[rows] + learning_rate * error
        self._outputs[rows] = np.clip(stepped, self.output_low, self.output_high)

    def _learn(self, x: np.ndarray, error: np.ndarray | None, target: np.ndarray | float) -> None:
        """``update``; ``error`` None: the error is target - f(x) (``update_towards``)."""
        x = self._wrapped(x)
        target = np.broadcast_to(np.asarray(target, dtype=np.float64), (self.out_dim,))
        # 1. Decay the traces.
        self._traces[: self.fill] *= self.trace_decay
        # 2. Query.
        model = self.query(x)
        rows, distances = model.rows, model.distances
        if model.fell_back:
            rows, distances = rows[:1], distances[:1]
        # 3. Replacing traces of the neighbours.
        self._traces[rows] = 1.0
        # 4. Smoothing of the neighbours.
        if model.fell_back:
            residuals2 = np.zeros(len(rows))
        else:
            fitted = model.fitted()
            residuals2 = np.sum((self._outputs[rows] - fitted) ** 2, axis=1)
            self._outputs[rows] = fitted
        new_scores = distances if self.score == "distance" else residuals2
        w = self.score_smoothing
        self._scores[rows] = w * self._scores[rows] + (1.0 - w) * new_scores
        # 5. Insertion of (x, target).
        if self.score == "residual":
            new_score = np.sum((model.value - target) ** 2)
        elif len(rows) > 0:
            new_score = np.mean(distances)
        else:
            new_score = np.linalg.norm(x)
        if self.fill < self.memory_size:
            pos = self.fill
            self.fill += 1
        else:
            pos = int(np.argmin(self._scores))
        self._inputs[pos] = x
        self._outputs[pos] = target
        self._scores[pos] = new_score
        self._traces[pos] = 1.0
        # 6.-7. Eligibility-trace step on every stored output, then clipping.
        if error is None:
            error = target - model.value
        n = self.fill
        stepped = self._outputs[:n] + self._traces[:n, None] * (self.learning_rate * error)
        self._outputs[:n] = np.clip(stepped, self.output_low, self.output_high)
