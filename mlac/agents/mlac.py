"""Model-learning actor-critic (MLAC, the paper's Section III-B)."""

from __future__ import annotations

import numpy as np

from mlac.agents._kernels import chain_rule_gradient
from mlac.agents.base import Agent


class MLAC(Agent):
    """MLAC: a learned process model x' = f(x, u) gives the actor an analytic policy gradient.

    Actor error at (x_k, u_pol), u_pol the saturated policy action (the default,
    ``mlac_gradient = "reward"``, the authors' code)::

        g = d/du [r(x_k, u) + gamma V(f(x_k, u))] = dr/du + gamma dV/dx'(x') df/du(x_k, u_pol)

    with x' = f(x_k, u_pol) and dr/du from the task.  ``mlac_gradient = "eq3"`` uses eq. (3)
    literally: g = dV/dx'(x') df/du.  The actor moves by alpha_a * g * grad pi(x_k).
    The gradient is taken at the saturated output of the actor being updated,
    u_pol = pi_theta_k(x_k) (``mlac_gradient_at = "current"``; under Algorithm 1's order the
    action applied at x_k came from the actor before its previous update, so the actor is
    queried again), or at the selected action (``"selected"``).
    Input saturation (Section IV): df/du is zeroed for the inputs whose u_pol lies beyond
    ``saturation_threshold`` of the bound, for an RBF process model by default
    (``zero_gradient_near_bounds``).  The process model learns (x_k, u_k) -> x_{k+1} with
    the applied input and the unwrapped next state.  Gradient, process, actor and critic
    steps all use the approximators as they were at the start of the step (Algorithm 1).
    """

    ROLES = ("critic", "actor", "process")
    NAME = "MLAC"

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.actor = self.approximators["actor"]
        self.process = self.approximators["process"]
        options = self.options
        zero = options.zero_gradient_near_bounds
        self._zero_near_bounds = zero == "always" or (
            zero == "rbf" and self.config.process.kind == "rbf"
        )
        centre = 0.5 * (self._low + self._high)
        limit = options.saturation_threshold * (self._high - centre)
        self._centre_list, self._limit_list = centre.tolist(), limit.tolist()
        self._next_before_update = options.update_order == "algorithm1"
        self._requery = self._next_before_update and options.mlac_gradient_at == "current"
        self._reward_gradient = self.task.reward_input_gradient
        self._use_reward = options.mlac_gradient == "reward"
        self._z = np.empty(self._n + self._m)  # the process model's input (x, u_pol)
        self._zeroed = np.zeros(self._m, dtype=np.bool_)  # inputs whose df/du is zeroed
        self._no_reward = np.zeros(self._m)
        self._actor_pair = np.empty((2, self._n))  # (x_k+1, x_k) for one batched actor call
        self._critic_states = np.empty((3, self._n))  # (x', x_k+1, x_k)

    def _policy(self, x: np.ndarray) -> np.ndarray:
        return self.actor.value(x)

    def action_gradient(self, x: np.ndarray, u_pol: np.ndarray) -> np.ndarray:
        """The actor's error g at state x and saturated policy action u_pol (shape (m,)).

        The learning step computes the same g with one critic call for x' and the TD
        error's states; this is the stand-alone form. Sets ``prediction`` to f(x, u_pol).
        """
        jacobian = self._predict_next_state(x, u_pol)
        _, dv = self.critic.value_and_jacobian(self.prediction)
        return self._chain_rule(x, u_pol, jacobian, dv)

    def _predict_next_state(self, x: np.ndarray, u_pol: np.ndarray) -> np.ndarray:
        """x' = f(x, u_pol), kept in ``prediction`` (the process update reuses it when the
        applied action is u_pol); returns the Jacobian df/d(x, u) there."""
        z = self._z
        z[: self._n] = x
        z[self._n :] = u_pol
        self.prediction, jacobian = self.process.value_and_jacobian(z)
        return jacobian

    def _chain_rule(
        self, x: np.ndarray, u_pol: np.ndarray, jacobian: np.ndarray, dv: np.ndarray
    ) -> np.ndarray:
        """g from df/d(x, u) at (x, u_pol) and the critic's gradient dV/dx' at x', (1, n)."""
        zeroed = self._zeroed
        if self._zero_near_bounds:
            bounds = zip(u_pol.tolist(), self._centre_list, self._limit_list, strict=True)
            zeroed[:] = [abs(u - c) > limit for u, c, limit in bounds]
        g = np.empty(self._m)
        if self._use_reward:
            if self._reward_gradient is None:
                raise ValueError(
                    "MLAC's default gradient needs the reward's input derivative, which this "
                    "task does not provide; set agent.mlac_gradient = 'eq3'"
                )
            reward_gradient = np.asarray(self._reward_gradient(x, u_pol), dtype=np.float64)
            chain_rule_gradient(dv, jacobian, self._n, zeroed, self.gamma, reward_gradient, g)
        else:
            chain_rule_gradient(dv, jacobian, self._n, zeroed, 1.0, self._no_reward, g)
        return g

    def _learn(self) -> None:
        x = self._x_tm1
        u_pol = self._u_pol
        requery = self.exploring and self._requery and self._k > 0
        if requery:  # the selected action predates the last actor update: query it again,
            pair = self._actor_pair  # with line 9's next action (the actor update reuses x_k)
            pair[0] = self._x_t
            pair[1] = x
            self._next_policy, current = self.actor.predict(pair)
            u_pol = self._saturate(current)
        elif self._next_before_update:  # Algorithm 1, line 9 (nothing has learnt yet this step)
            self._next_policy = self.actor.value(self._x_t)
        g = None
        td_values = None
        same_input = False
        if self.exploring:
            jacobian = self._predict_next_state(x, u_pol)
            # The critic does not change before its own update (line 19): one call gives
            # V and dV/dx at x' for the gradient and V(x_k+1), V(x_k) for the TD error.
            states = self._critic_states
            states[0] = self.prediction
            states[1] = self._x_t
            states[2] = x
            values, jacobians = self.critic.predict_and_jacobians(states)
            td_values = values[1:, 0].tolist()
            g = self._chain_rule(x, u_pol, jacobian, jacobians[0])
            # Without an exploration draw the applied action is the selected policy action.
            same_input = u_pol is self._u_pol and self._du is self.exploration.zero
        self._process_step(self.process, self.prediction if same_input else None)
        if g is not None:
            self.actor.update(x, g, self._u)
        if not self._next_before_update:
            self._next_policy = self.actor.value(self._x_t)
        self._critic_step(td_values)
