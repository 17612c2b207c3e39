"""The settings every algorithm shares: discount, exploration, the greedy episode, reward scale."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from mlac.settings import Settings

__all__ = ["ROLES", "STATE_ACTION_ROLES", "AgentConfig", "ExplorationConfig"]

#: Every role an approximator may have, in a configuration's order: the critic V(x), the
#: actor pi(x), the process model f(x, u), the reference model R(x), the reward model r(x, u).
ROLES = ("critic", "actor", "process", "reference", "reward")
#: The roles whose input is (x, u): the state followed by the action.
STATE_ACTION_ROLES = ("process", "reward")


@dataclass
class ExplorationConfig(Settings):
    """Gaussian exploration added to the policy action (Algorithm 1, line 21).

    Attributes:
      sigma: Standard deviation of each draw.
      interval: A fresh draw every ``interval`` steps (k mod interval == 0) and zero in
        between (the authors' code: 3); 1 is the paper's Algorithm 1 literally.
      kind: The draws' distribution over time: "white" (the paper's: independent draws) or
        "colored" (``mlac.noise.ColoredNoise``: a sequence with power spectrum 1/f^beta, per
        action element, a fresh one each episode, so that successive draws push the same way
        for a while and reach rewards that lie seconds of pushing away).
      beta: The colored kind's exponent: 0 white, 1 pink (Eberhard et al., ICLR 2023), 2 red.
      length: The colored kind's draws per sequence (its longest correlation); 0: the draws
        of one episode, its steps / interval (filled in by ``mlac.app.tasks.resolve_config``).
    """

    sigma: float = 1.0
    interval: int = 3
    kind: Literal["white", "colored"] = "white"
    beta: float = 1.0
    length: int = 0

    def check(self) -> None:
        self.need_finite("sigma", 0)
        self.need(self.interval >= 1, "interval", ">= 1")
        self.need(self.kind in ("white", "colored"), "kind", '"white" or "colored"')
        self.need_finite("beta", 0)
        self.need(self.length == 0 or self.length >= 2, "length", "0 (an episode) or >= 2")


@dataclass
class AgentConfig(Settings):
    """The settings all algorithms share (each algorithm's settings class adds its own).

    Attributes:
      gamma: Discount factor.
      exploration: The exploration schedule.
      greedy_final_episode: The last episode of an experiment runs without exploration.
      greedy_learning: What learns in a greedy episode: "code": what the authors' code
        learns in its greedy final episode (``AlgorithmSpec.greedy_learning``; SAC: the
        critic and the actor, whose error delta Delta u is then 0 but whose LLR memory still
        stores a sample; MLAC: all but the actor; RMAC: nothing); "all": every update of a
        learning episode; "models": the critic and the process and reward models, not the
        actor or the reference model (the rule of this library's first studies, e.g.
        ``runs/paper-interval-1``); "none": nothing.
      reward_scale: The agent learns from c r instead of the task's reward r (the TD error,
        a learned reward model, a known dr/du); returns are reported unscaled.  1 on the
        paper's tasks; ``mlac.defaults.carry_over`` gives other tasks the pendulum's reward
        span, so that TD errors, values and actor steps keep Table I's scale.
      reward_shift: b: the agent learns from c (r - b) (``mlac.rules.learned_reward``); 0
        by default, and on the paper's tasks, whose best reward per step is 0 (a cost).  On
        a task whose rewards lie in [0, b] (the suite's: b = the action repeat) a shift of b
        gives them the pendulum's shape, and the critic's initial value 0 becomes optimistic
        as on the pendulum; the carry-over does not set it: on the suite's pendulum and
        cart-pole it measured worse (issue 21's probes).  On a task without terminal states
        a constant shift leaves every policy's ranking as it is; where an episode can
        terminate it changes it.
    """

    gamma: float = 0.97
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    greedy_final_episode: bool = True
    greedy_learning: Literal["code", "all", "models", "none"] = "code"
    reward_scale: float = 1.0
    reward_shift: float = 0.0

    #: Agent fields of earlier versions -> their names now (``mlac.config.migrate``).
    RENAMED: ClassVar[dict[str, str]] = {}
    #: The options this algorithm ran under before ``greedy_learning`` was an option.
    BEFORE_GREEDY_OPTIONS: ClassVar[dict[str, Any]] = {}

    @classmethod
    def upgrade_agent(cls, agent: dict[str, Any], config: dict[str, Any]) -> None:
        """Turns an earlier version's agent table (the options of every algorithm) into this
        algorithm's, in place; ``config`` is the whole configuration.  Nothing by default."""

    def carry_over(self) -> None:
        """This algorithm's own rule for moving its pendulum settings to another task
        (``mlac.defaults.carry_over`` moves the shared ones); nothing by default."""

    def resolve(self, config: Any, task: Any) -> None:
        """Fills, in the experiment's configuration ``config``, what this algorithm takes
        from the task (``mlac.defaults.resolve``); nothing by default.

        Raises:
          ConfigError: When the configuration does not fit the task.
        """

    def check(self) -> None:
        self.need(0 <= self.gamma < 1, "gamma", "in [0, 1)")
        self.need_finite("reward_scale", 0, strict=True)
        self.need(math.isfinite(self.reward_shift), "reward_shift", "a finite number")
