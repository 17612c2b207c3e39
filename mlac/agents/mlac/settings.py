"""The settings of the model-learning actor-critic (MLAC, the paper's Section III-B)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from mlac.agents.settings import AgentConfig
from mlac.errors import ConfigError
from mlac.rules import reward_gradient_source


@dataclass
class MLACConfig(AgentConfig):
    """MLAC's settings.

    Attributes:
      update_order: "algorithm1": the next action comes from the actor before its update
        (the paper's Algorithm 1, line 9); "code": after it (the authors' code).
      gradient: "reward": the actor's error is d/du [r(x, u) + gamma V(f(x, u))] at the
        policy action (the authors' code); "eq3": the product of eq. (3), dV/dx df/du,
        without the reward term, with dV/dx taken at the predicted next state
        x' = f(x_k, u_pol) as in "reward" (eq. (3) as printed writes it at x_k).
      reward_gradient: Where "reward" takes dr/du from: "task": the task's known derivative
        (the pendulum's -2 P u); "learned": a reward model r(x, u) learned from the observed
        rewards (the ``reward`` approximator, the process model's input), for tasks that
        give no derivative or whose reward is of the next state (dm-control's suite);
        "auto": "task" where the task gives it, else "learned" (``mlac.defaults.resolve``).
      gradient_at: The policy action at which the gradient is taken: "current": the output
        of the actor being updated, pi_theta_k(x_k) (Algorithm 1, line 10: the gradient of
        the current actor); "selected": the action selected for x_k, which under
        ``update_order = "algorithm1"`` came from the actor before its previous update.  The
        two coincide under ``update_order = "code"``.
      saturation_threshold: Fraction of the action bound beyond which the process model's
        input Jacobian is zeroed (the code: 0.92).
      zero_gradient_near_bounds: Whether it is zeroed there (Section IV); the Table I
        presets set it for an RBF process model (the paper) and not for LLR (the authors'
        code zeroes it for both).
    """

    update_order: Literal["algorithm1", "code"] = "algorithm1"
    gradient: Literal["reward", "eq3"] = "reward"
    reward_gradient: Literal["auto", "task", "learned"] = "auto"
    gradient_at: Literal["current", "selected"] = "current"
    saturation_threshold: float = 0.92
    zero_gradient_near_bounds: bool = False

    RENAMED: ClassVar[dict[str, str]] = {
        "mlac_gradient": "gradient",
        "mlac_gradient_at": "gradient_at",
    }

    @classmethod
    def upgrade_agent(cls, agent: dict[str, Any], config: dict[str, Any]) -> None:
        """The zeroing rule of then becomes the switch the preset would set: "rbf" -> whether
        the process model is an RBF, "always" -> true, "never" -> false."""
        zero = agent.pop("zero_gradient_near_bounds", "rbf")
        process_kind = config.get("process", {}).get("kind", "llr")
        agent["zero_gradient_near_bounds"] = zero == "always" or (
            zero == "rbf" and process_kind == "rbf"
        )

    def carry_over(self) -> None:
        """On another task dr/du comes from wherever that task allows ("auto")."""
        self.reward_gradient = "auto"

    def resolve(self, config: Any, task: Any) -> None:
        """The source of dr/du: the task's where it gives one, else a learned reward model
        (the optional ``reward`` role, added with its default where it is missing)."""
        from mlac.config.schema import optional_role_default

        if self.gradient == "eq3":
            if config.reward is not None:
                raise ConfigError(
                    "reward (a learned reward model) is used only with agent.gradient = "
                    "'reward'; remove it or set agent.gradient = 'reward'"
                )
            return
        has_gradient = task.reward_input_gradient is not None
        self.reward_gradient = reward_gradient_source(self.reward_gradient, has_gradient)
        if self.reward_gradient == "task":
            if not has_gradient:
                raise ConfigError(
                    f"agent.reward_gradient = 'task', but {config.env} gives no reward "
                    f"derivative dr/du; set agent.reward_gradient = 'learned' (a learned reward "
                    f"model) or agent.gradient = 'eq3'"
                )
            if config.reward is not None:
                raise ConfigError(
                    "reward (a learned reward model) is used only with agent.reward_gradient "
                    "= 'learned'; remove it or set agent.reward_gradient = 'learned'"
                )
        elif config.reward is None:
            config.reward = optional_role_default(config, "reward")

    def check(self) -> None:
        super().check()
        self.need(0 < self.saturation_threshold <= 1, "saturation_threshold", "in (0, 1]")
