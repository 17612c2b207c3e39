"""Local linear regression (LLR): a memory of samples and local least-squares models."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mlac.approximators.base import Approximator
from mlac.approximators.llr import _index as _ix
from mlac.approximators.llr import _kernels as _k
from mlac.approximators.llr.settings import RCOND
from mlac.errors import NonFiniteError

_F64 = np.dtype(np.float64)
_NDARRAY = np.ndarray
_SCORES = {"distance": _k.SCORE_DISTANCE, "residual": _k.SCORE_RESIDUAL}
#: The neighbour searches (``search``).
SEARCHES = ("auto", "brute", "index")


def _as_count(value: object, name: str) -> int:
    """Returns value as an int, or raises a ValueError naming the parameter."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    return int(value)


class LLR(Approximator):
    """Local linear regression over a bounded sample memory (paper Sec. IV-B, the authors' code).

    The approximator holds up to ``memory_size`` input/output samples. A query at x
    (``value``, ``value_and_jacobian``, ``predict``):

    1. finds the k = min(fill, neighbours) nearest samples by the weighted L1 distance
       ``sum_j w_j |x_j - input_ij|`` (angle differences wrapped to [-pi, pi)), exactly
       (brute force, or an exact index: ``search``), sorted by distance with ties going to
       the lower row (as the authors' code);
       a repeated query takes its neighbours from the cache (``cache_size``), which every
       insertion keeps exact;
    2. fits a linear model y = b + S D to them in query-centred coordinates
       D_i = input_i - x (angles wrapped), by least squares with a bias (paper Sec. IV-B
       steps 1-3, as the authors' code). The slope is the minimum-norm solution of the
       mean-centred system (an SVD pseudo-inverse with the relative singular-value
       cut-off ``rcond``), so duplicate or collinear neighbours, or fewer neighbours than the
       in_dim + 1 parameters, give a finite model (duplicates: slope 0 and their mean;
       one sample: its output). With full rank this is the authors' OLS with a bias column;
       unlike their code a rank-deficient fit is not set to 0. A known deviation, kept so
       that results stay as they are: when all the neighbours share one input other than x,
       mean-centring leaves a last-bit spread that the relative cut-off keeps, so the fit
       gets a spurious slope (``mlac.reference.ReferenceLLR`` gives slope 0; a strict xfail
       test tracks it). With ``nearest_fallback`` such a query falls back instead, so only
       memories without it (the presets' process model) can meet it;
    3. returns the value b (the model at x) and the Jacobian dy/dx = S;
    4. with ``nearest_fallback`` (the authors' ``robust`` flag), if x is not strictly inside
       the axis-aligned box of its neighbours in every input, returns the nearest sample's
       output with a zero Jacobian instead. An empty memory gives 0 and a zero Jacobian.

    ``update(x, error, target)`` (as the authors' code, without their stale cache and without
    the trace exception of the most recent insertion): decays all traces by ``trace_decay``,
    queries x afresh (reusing the neighbours and fit of the last query when it was at this
    x and the memory has not changed since: the same result, one search less), sets each
    neighbour's trace to 1, overwrites each neighbour's output
    with its fitted value and smooths its score
    (``score_smoothing * old + (1 - score_smoothing) * new``, new being its distance to x
    or its squared residual), inserts (x, target) into the next free row or, once full,
    over the row with the smallest score (lowest row on ties; score of the new sample: the
    mean neighbour distance, or ||x|| for an empty memory, resp. ||f(x) - target||^2),
    then adds ``learning_rate * error * trace`` to every stored output (one trace per row
    serves all outputs) and clips the outputs to ``output_bounds``. Queries are not clipped.

    The settings are fixed at construction: the kernels keep their own copy of them, so
    rebinding ``output_low``, ``output_high`` or ``angle_dims`` afterwards has no effect.

    Args:
      in_dim: Number of inputs.
      out_dim: Number of outputs.
      memory_size: Most samples stored (N >= 1).
      neighbours: Neighbours per local model, in_dim + 1 <= k <= memory_size.
      learning_rate: alpha, the step on the stored outputs per update.
      trace_decay: gamma * lambda in [0, 1].
      distance_weights: Weight per input of the L1 distance (finite, >= 0; default ones).
      angle_dims: Bool per input, True for angles (stored and compared wrapped).
      output_bounds: (low, high), scalars or one per output, for the stored outputs.
      nearest_fallback: Use the nearest neighbour outside the neighbours' box.
      score: "distance" (the authors' measure 2) or "residual" (their measure 1).
      score_smoothing: Weight of the old score when a neighbour's score is updated, [0, 1].
      cache_size: Number of neighbour lists kept for repeated queries (0: none). A list is
        repaired on every insertion, so a cached search gives exactly the neighbours a
        fresh one would (unlike the authors' stale cache, which reuses lists unrepaired),
        and the local fit is always made afresh from the present outputs: the cache changes
        the cost of a query, never its result.
      rcond: Relative singular-value cut-off of the local least-squares fit, [0, 1): the
        directions in which the neighbours spread less than ``rcond`` times their widest
        spread (measured in the distance metric's units: inputs scaled by the distance
        weights) get no slope.  Near-collinear neighbours -- samples along one trajectory --
        otherwise give unbounded slopes, and a critic fitted to them can diverge.
      search: How the neighbours are found: "brute" (a scan of the memory), "index" (an
        exact k-d tree, ``_index``) or "auto" (on memories of at least ``_index.AUTO_FROM``
        rows, once they hold that many, the index where it wins: it counts the rows its
        searches look at and hands the searches to brute force for a spell when they are
        too many, ``_index.judge``; brute force below). Every search finds the same rows in
        the same order: a speed setting that never changes a result.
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
        search: str = "auto",
    ) -> None:
        self._init_common(in_dim, out_dim, learning_rate, trace_decay, angle_dims, output_bounds)
        d, m = self.in_dim, self.out_dim
        n_mem = _as_count(memory_size, "memory_size")
        if n_mem < 1:
            raise ValueError(f"memory_size must be >= 1, got {memory_size}")
        k = _as_count(neighbours, "neighbours")
        if k > n_mem:
            raise ValueError(
                f"neighbours must be <= memory_size ({n_mem}), got neighbours={neighbours}"
            )
        if k < d + 1:
            raise ValueError(
                f"neighbours must be >= in_dim + 1 = {d + 1} (the parameters of a local "
                f"linear model with bias), got neighbours={neighbours}"
            )
        if distance_weights is None:
            weights = np.ones(d)
        else:
            weights = np.asarray(distance_weights, dtype=np.float64).reshape(-1)
            if weights.shape != (d,):
                raise ValueError(
                    f"distance_weights must have one entry per input dimension ({d}), "
                    f"got {weights.shape[0]}"
                )
            if not (np.isfinite(weights).all() and (weights >= 0).all()):
                raise ValueError(f"distance_weights must be finite and >= 0, got {weights}")
        if score not in _SCORES:
            raise ValueError(f"score must be 'distance' or 'residual', got {score!r}")
        smoothing = float(score_smoothing)
        if not 0.0 <= smoothing <= 1.0:
            raise ValueError(f"score_smoothing must lie in [0, 1], got {score_smoothing}")
        rcond = float(rcond)
        if not 0.0 <= rcond < 1.0:
            raise ValueError(f"rcond must lie in [0, 1), got {rcond}")
        cache = _as_count(cache_size, "cache_size")
        if cache < 0:
            raise ValueError(f"cache_size must be >= 0, got {cache_size}")
        if search not in SEARCHES:
            raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}")
        index_from = {"brute": -1, "index": 0}.get(search, _ix.AUTO_FROM)
        if index_from > n_mem:  # auto on a memory too small to gain from an index
            index_from = -1
        self._search = search
        self._index_from = index_from
        self._memory_size = n_mem
        self._k = k
        self.angle_dims = np.ascontiguousarray(self.angle_dims, dtype=np.bool_)
        self._fallback = bool(nearest_fallback)
        self._score = score
        self._smoothing = smoothing
        self._cache_size = cache
        # Everything the kernels use lives in two arrays (one float, one integer), so that a
        # kernel call passes few arguments: settings, memory and scratch (``_k.views``).
        ws_size, meta_size = _k.layout(d, m, k, n_mem, cache, index_from >= 0)
        self._ws = np.zeros(ws_size)
        self._meta = np.zeros(meta_size, dtype=np.int64)
        _k.init_meta(
            self._meta, d, m, k, n_mem, cache, self._fallback, _SCORES[score], index_from,
            adapt=search == "auto",
        )  # fmt: skip
        _k.init_settings(
            self._ws, self._meta, weights, self.output_low, self.output_high, self.angle_dims,
            rcond, smoothing,
        )  # fmt: skip
        self._bind_views()
        self._xshape = (d,)
        self._yshape = (m,)
        self._jshape = (m, d)
        self._jbuf = np.zeros((m, d))
        self._no_jacobians = np.zeros((0, m, d))
        self._ebuf = np.zeros(m)
        self._tbuf = np.zeros(m)

    def _bind_views(self) -> None:
        """Points the array attributes at the kernels' memory (after construction or a copy:
        ``copy.deepcopy`` and pickle copy each array on its own)."""
        views = _k.views(self._ws, self._meta)
        self._weights = views.weights
        self.output_low, self.output_high = views.low, views.high
        self._inputs_t = views.inputs_t  # transposed: one contiguous row per input
        self._outputs = views.outputs
        self._scores = views.scores
        self._traces = views.traces

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()

    def __repr__(self) -> str:
        return (
            f"LLR(in_dim={self.in_dim}, out_dim={self.out_dim}, memory_size={self._memory_size}, "
            f"neighbours={self._k}, fill={self.fill})"
        )

    # ----------------------------------------------------------------- properties

    @property
    def fill(self) -> int:
        """Number of samples stored."""
        return int(self._meta[_k.META_FILL])

    @property
    def memory_size(self) -> int:
        """Most samples stored (N)."""
        return self._memory_size

    @property
    def neighbours(self) -> int:
        """Neighbours per local model (k)."""
        return self._k

    @property
    def cache_size(self) -> int:
        """Number of neighbour lists kept for repeated queries."""
        return self._cache_size

    @property
    def search(self) -> str:
        """The neighbour search asked for: "auto", "brute" or "index"."""
        return self._search

    @property
    def indexed(self) -> bool:
        """Whether the memory has a neighbour index (``search`` "index", or "auto" on a
        memory of at least ``_index.AUTO_FROM`` rows, from which fill it is used, where it
        wins)."""
        return self._index_from >= 0

    @property
    def nearest_fallback(self) -> bool:
        """Whether queries outside the neighbours' box use the nearest sample."""
        return self._fallback

    @property
    def score(self) -> str:
        """The redundancy score: "distance" or "residual"."""
        return self._score

    @property
    def score_smoothing(self) -> float:
        """Weight of the old score when a neighbour's score is updated."""
        return self._smoothing

    @property
    def distance_weights(self) -> np.ndarray:
        """Weight per input of the L1 distance (a copy)."""
        return self._weights.copy()

    def _view(self, a: np.ndarray) -> np.ndarray:
        v = a[: self.fill]
        v.flags.writeable = False
        return v

    @property
    def inputs(self) -> np.ndarray:
        """Stored inputs, (fill, in_dim), angles wrapped to [-pi, pi) (read-only view)."""
        return self._view(self._inputs_t.T)

    @property
    def outputs(self) -> np.ndarray:
        """Stored outputs, (fill, out_dim) (read-only view)."""
        return self._view(self._outputs)

    @property
    def scores(self) -> np.ndarray:
        """Redundancy scores, (fill,) (read-only view)."""
        return self._view(self._scores)

    @property
    def traces(self) -> np.ndarray:
        """Eligibility traces, (fill,) (read-only view)."""
        return self._view(self._traces)

    # ----------------------------------------------------------------- checks

    def _input(self, x: np.ndarray) -> np.ndarray:
        """Returns x for the kernels; finiteness is checked there (status BAD_INPUT)."""
        # Fast path for the common case; anything else goes through the base class check.
        if (
            x.__class__ is not _NDARRAY
            or x.dtype is not _F64
            or x.shape != self._xshape
            or not x.flags.c_contiguous
        ):
            x = self._check_input(x)
        return x

    def _output_vector(self, v: np.ndarray | float, buf: np.ndarray, name: str) -> np.ndarray:
        """Returns error or target as a float64 vector of shape (out_dim,) for the kernel."""
        cls = v.__class__
        if cls is float or cls is np.float64:
            buf.fill(v)
            return buf
        if cls is _NDARRAY and v.dtype is _F64 and v.shape == self._yshape and v.flags.c_contiguous:
            return v
        if name == "error":
            return self._check_error(v)
        try:
            e = np.broadcast_to(np.asarray(v, np.float64), self._yshape)
        except (ValueError, TypeError) as exc:
            raise ValueError(
                f"{type(self).__name__} update {name} must broadcast to shape "
                f"({self.out_dim},), got {np.shape(v)}"
            ) from exc
        return np.ascontiguousarray(e)

    def _raise_status(self, status: int, x: object, error: object, target: object) -> None:
        """Raises the ValueError that belongs to a kernel's non-zero status."""
        if status == _k.BAD_INPUT:
            self._check_input(x)
            raise NonFiniteError(f"{type(self).__name__} input must be finite, got {x}")
        if status == _k.BAD_ERROR:
            self._check_error(error)
            raise NonFiniteError(f"{type(self).__name__} update error must be finite, got {error}")
        if status == _k.BAD_TARGET:
            raise NonFiniteError(
                f"{type(self).__name__} update target must be finite, got {target}"
            )
        raise RuntimeError(f"LLR kernel failed with status {status}")  # pragma: no cover

    # ----------------------------------------------------------------- queries

    def _query(self, x: np.ndarray, jac: np.ndarray) -> np.ndarray:
        """The value at x; the slope goes into ``jac``."""
        x = self._input(x)
        y = np.empty(self.out_dim)
        status = _k.llr_query(x, self._ws, self._meta, y, jac)
        if status:
            self._raise_status(status, x, None, None)
        return y

    def value(self, x: np.ndarray) -> np.ndarray:
        """Returns y = f(x), shape (out_dim,)."""
        return self._query(x, self._jbuf)

    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Returns y = f(x), shape (out_dim,), and dy/dx, shape (out_dim, in_dim)."""
        jac = np.empty(self._jshape)
        return self._query(x, jac), jac

    def predict(self, xs: np.ndarray) -> np.ndarray:
        """Returns f at each row of xs (shape (n, in_dim)) as shape (n, out_dim)."""
        return self._predict(xs, self._no_jacobians)[0]

    def predict_and_jacobians(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Returns f and dy/dx at each row of xs: shapes (n, out_dim), (n, out_dim, in_dim)."""
        return self._predict(xs, None)

    def _predict(self, xs: np.ndarray, jacs: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        xs = np.ascontiguousarray(xs, dtype=np.float64)
        if xs.ndim != 2 or xs.shape[1] != self.in_dim:
            xs = self._check_batch(xs)
        out = np.empty((xs.shape[0], self.out_dim))
        if jacs is None:
            jacs = np.empty((xs.shape[0], self.out_dim, self.in_dim))
        status = _k.llr_predict(xs, self._ws, self._meta, out, jacs)
        if status:
            self._check_batch(xs)
            raise NonFiniteError(f"{type(self).__name__} inputs must be finite")
        return out, jacs

    # ----------------------------------------------------------------- learning

    def update(self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float) -> None:
        """Learning step: traces, neighbour smoothing, insertion of (x, target), alpha*error*z."""
        self._update(x, self._output_vector(error, self._ebuf, "error"), target, False)

    def update_towards(self, x: np.ndarray, target: np.ndarray) -> None:
        """``update(x, target - f(x), target)`` with f(x) from the update's own fit."""
        self._update(x, self._ebuf, target, True)

    def adjust(self, x: np.ndarray, error: np.ndarray | float, learning_rate: float) -> None:
        """The stored outputs of the neighbours of x (the nearest only after a fallback)
        move by ``learning_rate * error``, clipped to the output bounds; nothing is
        inserted, no trace or score changes. A query at x just before serves its search."""
        x = self._input(x)
        e = self._output_vector(error, self._ebuf, "error")
        status = _k.llr_adjust(x, e, self._ws, self._meta, float(learning_rate))
        if status:
            self._raise_status(status, x, e, None)

    def _update(self, x: np.ndarray, e: np.ndarray, target: object, towards: bool) -> None:
        x = self._input(x)
        t = self._output_vector(target, self._tbuf, "target")
        status = _k.llr_update(
            x, e, t, self._ws, self._meta, self.learning_rate, self.trace_decay, towards
        )
        if status:
            self._raise_status(status, x, e, target)

    def _clear_cache(self) -> None:
        """Empties the neighbour cache and drops the index, to be built again at the next
        search, and the last query's search (the memory's inputs changed outside an
        update)."""
        meta = self._meta
        meta[meta[_k.META_CACHE_AT] : meta[_k.META_LIVE_AT] : _k.list_size(self._k) + 1] = -1
        meta[_k.META_IX_BUILT] = 0
        meta[_k.META_QUERIED] = 0  # and an update at the last query's input searches afresh
        if meta[_k.META_SEARCH]:
            _ix.forget(meta[meta[_k.META_IX_AT] :])  # and the index's judgement

    def _list_traced(self, rows: np.ndarray | None) -> None:
        """Lists the rows whose traces may be non-zero (the update's trace steps go over
        them only): ``rows``, or none (all traces 0)."""
        meta, n = self._meta, self._memory_size
        if n < _k.LIST_FROM:  # a small memory keeps no list: its update steps every row
            return
        at = int(meta[_k.META_LIVE_AT])
        meta[at + n : at + 2 * n] = 0
        count = 0 if rows is None else len(rows)
        if count:
            meta[at : at + count] = rows
            meta[at + n + rows] = 1
        meta[_k.META_LIVE] = count

    def reset_traces(self) -> None:
        """Zeroes the eligibility traces (start of an episode)."""
        self._traces[:] = 0.0
        self._list_traced(None)

    def reset(self) -> None:
        """Empties the memory (start of an experiment)."""
        self._clear_cache()
        self._inputs_t[:] = 0.0
        self._outputs[:] = 0.0
        self._scores[:] = 0.0
        self._traces[:] = 0.0
        self._list_traced(None)
        self._meta[_k.META_LOW_BUILT] = 0  # the lowest scores' tree: built when next full
        self._meta[_k.META_FILL] = 0

    # ----------------------------------------------------------------- state

    def state_dict(self) -> dict[str, np.ndarray]:
        """Returns the filled rows of the memory and the fill count as arrays."""
        n = self.fill
        return {
            "inputs": self._inputs_t[:, :n].T.copy(),
            "outputs": self._outputs[:n].copy(),
            "scores": self._scores[:n].copy(),
            "traces": self._traces[:n].copy(),
            "fill": np.array(n, dtype=np.int64),
        }

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restores a memory returned by ``state_dict`` (shapes and values are validated)."""
        missing = {"inputs", "outputs", "scores", "traces", "fill"} - set(state)
        if missing:
            raise ValueError(f"LLR state is missing {sorted(missing)}")
        fill_arr = np.asarray(state["fill"])
        if fill_arr.shape != () or not np.issubdtype(fill_arr.dtype, np.integer):
            raise ValueError(f"LLR state fill must be an integer scalar, got {state['fill']!r}")
        n = int(fill_arr)
        if not 0 <= n <= self._memory_size:
            raise ValueError(f"LLR state fill must lie in [0, {self._memory_size}], got {n}")
        arrays = {}
        for name, cols in (("inputs", self.in_dim), ("outputs", self.out_dim)):
            a = np.asarray(state[name], dtype=np.float64)
            if a.ndim != 2 or a.shape[1] != cols or not n <= a.shape[0] <= self._memory_size:
                raise ValueError(
                    f"LLR state {name} must have shape (n, {cols}) with {n} <= n <= "
                    f"{self._memory_size}, got {a.shape}"
                )
            arrays[name] = a[:n]
        for name in ("scores", "traces"):
            a = np.asarray(state[name], dtype=np.float64)
            if a.ndim != 1 or not n <= a.shape[0] <= self._memory_size:
                raise ValueError(
                    f"LLR state {name} must have shape (n,) with {n} <= n <= "
                    f"{self._memory_size}, got {a.shape}"
                )
            arrays[name] = a[:n]
        for name, a in arrays.items():
            if not np.isfinite(a).all():
                raise ValueError(f"LLR state {name} must be finite")
        ang = arrays["inputs"][:, self.angle_dims]
        if ((ang < -math.pi) | (ang >= math.pi)).any():
            raise ValueError("LLR state inputs of angle dimensions must lie in [-pi, pi)")
        self.reset()
        self._inputs_t[:, :n] = arrays["inputs"].T
        self._outputs[:n] = arrays["outputs"]
        self._scores[:n] = arrays["scores"]
        self._traces[:n] = arrays["traces"]
        self._meta[_k.META_FILL] = n
        # every row listed: the next update steps and clips each of them, as it would
        # have before the memory was saved
        self._list_traced(np.arange(n))
