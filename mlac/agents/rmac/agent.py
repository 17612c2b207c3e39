"""The fast RMAC agent: the reference-model actor-critic (Sec. III-C), compiled approximators."""

from __future__ import annotations

import itertools

import numpy as np

from mlac.agents.base import Agent
from mlac.agents.rmac.settings import RMACConfig
from mlac.angles import wrap_angle
from mlac.approximators.base import Approximator
from mlac.registry import AlgorithmSpec
from mlac.rules import explores
from mlac.spec import TaskInfo


class RMAC(Agent):
    """RMAC: a reference model R(x) of the desired next state and the inverse process model act.

    Action (Section III-C): the first-order Taylor expansion of the process model around
    (x_k, u_{k-1}), f(x_k, u_{k-1}) + df/du (u_k - u_{k-1}) = R(x_k), solved for u_k in the
    least-squares sense (several inputs) and saturated; u_{-1} = 0.  ``inverse = "code"``
    is the authors' LLR variant: the local model around the previous pair
    (x_{k-1}, u_{k-1}), extrapolated to x_k, solved for the absolute action (minimum norm, so
    a model without input slope gives u = 0 rather than u_{k-1}).
    Reference update, eq. (5): eta <- eta + alpha_r (x_r - R(x_k)) grad R(x_k), with x_r the
    prediction f(x_k, u) of highest value V over the corners u of the action box U_e (2^m of
    them; ties go to the first corner, lowest inputs).  ``reference_error = "stale"`` uses the
    R(x_k) computed at the previous step instead (the authors' code).  The action for
    x_{k+1} is chosen with R and f as they were before this step's updates (Algorithm 1).
    """

    NAME = "rmac"  # its name in mlac.registry

    def __init__(
        self,
        settings: RMACConfig,
        task: TaskInfo,
        approximators: dict[str, Approximator],
        rng: np.random.Generator,
        spec: AlgorithmSpec | None = None,
    ) -> None:
        super().__init__(settings, task, approximators, rng, spec)
        self.process = self.approximators["process"]
        self.reference = self.approximators["reference"]
        self.corners = np.array(list(itertools.product(*zip(self._low, self._high, strict=True))))
        self._corner_inputs = np.hstack((np.zeros((len(self.corners), self._n)), self.corners))
        self._u_start = self._saturate(np.zeros(self._m))
        self._stale = settings.reference_error == "stale"
        self._absolute = settings.inverse == "code"
        self._angle_index = np.flatnonzero(self._angles).tolist()
        self._reference_tm1 = np.zeros(self._n)
        self._shifted = settings.exploration_steps == "code"

    def _explores(self) -> bool:
        """The authors' RMAC schedule (``exploration_steps = "code"``) or SAC's."""
        return explores(self._k, self.episode, self.exploration.interval, self._shifted)

    def _start_episode(self) -> None:
        self._u = self._u_start.copy()

    def _policy(self, x: np.ndarray) -> np.ndarray:
        target = self.reference.value(x)
        self._reference_tm1 = target
        if self._absolute:  # the model around (x_k, u_k), extrapolated to x = x_k+1
            x_k = self._x_tm1
            f0, jacobian = self.process.value_and_jacobian(np.concatenate((x_k, self._u)))
            b = jacobian[:, self._n :]
            step = self._wrapped(x - x_k)
            rhs = self._wrapped(target - f0) - jacobian[:, : self._n] @ step + b @ self._u
            return self._saturate(self._solve(b, rhs))
        f0, jacobian = self.process.value_and_jacobian(np.concatenate((x, self._u)))
        return self._saturate(self._u + self.inverse_step(jacobian[:, self._n :], target - f0))

    def inverse_step(self, b: np.ndarray, error: np.ndarray) -> np.ndarray:
        """The least-squares increment du with b du = error (angles of the error wrapped)."""
        return self._solve(b, self._wrapped(error))

    def _wrapped(self, error: np.ndarray) -> np.ndarray:
        """error with its angle entries wrapped to [-pi, pi)."""
        if not self._angle_index:
            return error
        e = error.copy()
        for i in self._angle_index:
            e[i] = wrap_angle(e[i])
        return e

    def _solve(self, b: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """The minimum-norm least-squares solution v of b v = rhs (0 where b is zero)."""
        if self._m == 1:  # the closed form, in plain floats (this runs every step)
            column = b[:, 0].tolist()
            bb = sum(c * c for c in column)
            if bb <= 1e-300:
                return np.zeros(1)
            return np.array([sum(c * v for c, v in zip(column, rhs.tolist(), strict=True)) / bb])
        return np.linalg.lstsq(b, rhs, rcond=None)[0]

    def best_reachable_state(self, x: np.ndarray) -> np.ndarray:
        """x_r: the predicted next state of highest value over the corners of the action box."""
        inputs = self._corner_inputs
        inputs[:, : self._n] = x
        predictions = self.process.predict(inputs)
        values = self.critic.predict(predictions)[:, 0]
        return predictions[int(np.argmax(values))]

    def _learn(self) -> None:
        x = self._x_tm1
        reference_x = self._reference_tm1  # R(x_k) from before the last reference update
        x_r = self.best_reachable_state(x) if self.policy_learns else None
        self._next_policy = self._policy(self._x_t)  # Algorithm 1, lines 12-13
        if x_r is not None:
            if self._stale:
                self.reference.update(x, x_r - reference_x, x_r)
            else:
                self.reference.update_towards(x, x_r)
        self._process_step(self.process)
        self._critic_step()
