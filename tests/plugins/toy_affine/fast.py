"""The affine approximator (its own reference: it is plain numpy)."""

from __future__ import annotations

import numpy as np

from mlac.approximators.base import Approximator


class Affine(Approximator):
    """y = clip(W (x, 1)) with traces z <- decay z + (x, 1) and W <- W + alpha error z^T."""

    def __init__(self, in_dim, out_dim, *, learning_rate, trace_decay, output_bounds=None):
        self._init_common(in_dim, out_dim, learning_rate, trace_decay, None, output_bounds)
        self.reset()

    def reset(self) -> None:
        self.w = np.zeros((self.out_dim, self.in_dim + 1))
        self.traces = np.zeros(self.in_dim + 1)

    def reset_traces(self) -> None:
        self.traces[:] = 0.0

    def value(self, x):
        z = np.append(self._check_input(x), 1.0)
        return np.clip(self.w @ z, self.output_low, self.output_high)

    def value_and_jacobian(self, x):
        return self.value(x), self.w[:, :-1].copy()

    def predict(self, xs):
        xs = self._check_batch(xs)
        z = np.hstack((xs, np.ones((len(xs), 1))))
        return np.clip(z @ self.w.T, self.output_low, self.output_high)

    def update(self, x, error, target):
        z = np.append(self._check_input(x), 1.0)
        self.traces = self.trace_decay * self.traces + z
        self.w += self.learning_rate * np.outer(self._check_error(error), self.traces)

    def state_dict(self):
        return {"w": self.w.copy(), "traces": self.traces.copy()}

    def load_state_dict(self, state):
        self.w, self.traces = state["w"].copy(), state["traces"].copy()
