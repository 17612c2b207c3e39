"""The fast MLAC agent: the model-learning actor-critic (Sec. III-B), compiled approximators."""

from __future__ import annotations

import numpy as np

from mlac.agents._kernels import chain_rule_gradient
from mlac.agents.base import Agent
from mlac.agents.mlac.settings import MLACConfig
from mlac.approximators.base import Approximator
from mlac.errors import ConfigError
from mlac.registry import AlgorithmSpec
from mlac.rules import reward_gradient_source, saturation_limits
from mlac.spec import TaskInfo


class MLAC(Agent):
    """MLAC: a learned process model x' = f(x, u) gives the actor an analytic policy gradient.

    Actor error at (x_k, u_pol), u_pol the saturated policy action (the default,
    ``gradient = "reward"``, the authors' code)::

        g = d/du [r(x_k, u) + gamma V(f(x_k, u))] = dr/du + gamma dV/dx'(x') df/du(x_k, u_pol)

    with x' = f(x_k, u_pol) and dr/du from the task, or from the input Jacobian of a learned
    reward model r(x, u) (the ``reward`` approximator, trained on (x_k, u_k) -> r_{k+1} as
    the process model is on x_{k+1}).  ``gradient = "eq3"`` leaves out the reward term:
    g = dV/dx'(x') df/du (eq. (3)).  The actor moves by alpha_a * g * grad pi(x_k).
    The gradient is taken at the saturated output of the actor being updated,
    u_pol = pi_theta_k(x_k) (``gradient_at = "current"``; under Algorithm 1's order the
    action applied at x_k came from the actor before its previous update, so the actor is
    queried again), or at the selected action (``"selected"``).
    Input saturation (Section IV-A): with ``zero_gradient_near_bounds`` (the presets: for an
    RBF process model), df/du is zeroed for the inputs whose u_pol lies beyond
    ``saturation_threshold`` of the bound.  The process model learns (x_k, u_k) -> x_{k+1}
    with the applied input and the unwrapped next state.  Gradient, process, actor and critic
    steps all use the approximators as they were at the start of the step (Algorithm 1).
    The last step's g is kept in ``actor_error``; ``prediction`` holds f(x_k, u_pol).
    """

    NAME = "mlac"  # its name in mlac.registry

    def __init__(
        self,
        settings: MLACConfig,
        task: TaskInfo,
        approximators: dict[str, Approximator],
        rng: np.random.Generator,
        spec: AlgorithmSpec | None = None,
    ) -> None:
        super().__init__(settings, task, approximators, rng, spec)
        self.actor = self.approximators["actor"]
        self.process = self.approximators["process"]
        self.actor_error = np.zeros(self._m)
        self.prediction = np.zeros(self._n)  # f(x_k, u_pol) of the last step
        self._zero_near_bounds = settings.zero_gradient_near_bounds
        centre, limit = saturation_limits(self._low, self._high, settings.saturation_threshold)
        self._centre_list, self._limit_list = centre.tolist(), limit.tolist()
        self._next_before_update = settings.update_order == "algorithm1"
        self._requery = self._next_before_update and settings.gradient_at == "current"
        self._use_reward = settings.gradient == "reward"
        self.reward_model = self.approximators.get("reward")
        source = reward_gradient_source(
            settings.reward_gradient, task.reward_input_gradient is not None
        )
        if source == "learned" and self.reward_model is None:
            raise ConfigError("agent.reward_gradient = 'learned' needs a reward approximator")
        self._learned_reward = source == "learned"
        self._reward_gradient = task.reward_input_gradient
        self._z = np.empty(self._n + self._m)  # the process model's input (x, u_pol)
        self._zeroed = np.zeros(self._m, dtype=np.bool_)  # inputs whose df/du is zeroed
        self._no_reward = np.zeros(self._m)
        self._reward_target = np.zeros(1)  # r_{k+1}, the reward model's target
        self._actor_pair = np.empty((2, self._n))  # (x_k+1, x_k) for one batched actor call
        self._critic_states = np.empty((3, self._n))  # (x', x_k+1, x_k)

    def _policy(self, x: np.ndarray) -> np.ndarray:
        return self.actor.value(x)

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
        if self._zero_near_bounds:  # mlac.rules.near_bounds, in plain floats
            bounds = zip(u_pol.tolist(), self._centre_list, self._limit_list, strict=True)
            zeroed[:] = [abs(u - c) > limit for u, c, limit in bounds]
        g = np.empty(self._m)
        if self._use_reward:
            if self._learned_reward:  # dr/du of the reward model at (x, u_pol): the process
                _, reward_jacobian = self.reward_model.value_and_jacobian(self._z)  # input
                reward_gradient = reward_jacobian[0, self._n :]
            elif self._reward_gradient is not None:
                reward_gradient = np.asarray(self._reward_gradient(x, u_pol), dtype=np.float64)
                if self._reward_scale != 1.0:
                    reward_gradient = self._reward_scale * reward_gradient
            else:  # mlac.defaults.resolve refuses such a configuration before a run
                raise ConfigError(
                    "MLAC's gradient needs the reward's input derivative dr/du, which this task "
                    "does not provide; set agent.reward_gradient = 'learned' (a learned reward "
                    "model) or agent.gradient = 'eq3'"
                )
            chain_rule_gradient(dv, jacobian, self._n, zeroed, self.gamma, reward_gradient, g)
        else:
            chain_rule_gradient(dv, jacobian, self._n, zeroed, 1.0, self._no_reward, g)
        return g

    def _learn(self) -> None:
        x = self._x_tm1
        u_pol = self._u_pol
        learns = self.policy_learns
        requery = learns and self._requery and self._k > 0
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
        if learns:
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
            # Without a requery or an exploration draw, the prediction was made at (x_k, u_k).
            same_input = not (requery or self._explored) and self._u.tolist() == u_pol.tolist()
        self._process_step(self.process, self.prediction if same_input else None)
        if self.reward_model is not None:  # r(x_k, u_k) -> r_{k+1}, at the process input
            self._reward_target[0] = self._r
            self.reward_model.update_towards(self._z_process, self._reward_target)
        if g is not None:
            self.actor_error = g
            self.actor.update(x, g, self._u)
        if not self._next_before_update:
            self._next_policy = self.actor.value(self._x_t)
        self._critic_step(td_values)
