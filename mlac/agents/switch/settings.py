"""The settings of RMAC -> MLAC switching (the paper's Section VI, future work)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from mlac.agents.mlac.settings import MLACConfig
from mlac.agents.rmac.settings import RMACConfig


@dataclass
class SwitchConfig(MLACConfig, RMACConfig):
    """The switching agent's settings: RMAC's and MLAC's (each phase reads its own), and when
    and how to switch.

    The agent starts as RMAC (its reference model and inverse process model act) and becomes
    MLAC (its actor acts) at the start of a learning episode, once
    (``mlac.agents.switch.rule``; a greedy or evaluation episode never switches):

    Attributes:
      switch_rule: "plateau": at the first episode boundary at which the agent's own learning
        returns have stopped rising significantly -- the least-squares slope of the last
        ``switch_horizon`` learning episodes' returns is not above 0 at level
        ``switch_alpha`` (a one-sided t test) -- and at the latest at ``switch_episode``;
        "episode": at episode ``switch_episode`` (the control).
      switch_episode: The fixed rule's switching episode, and the plateau rule's latest.
      switch_horizon: The learning episodes the plateau test looks back over (>= 3; the
        earliest switch is after that many).
      switch_alpha: The plateau test's level: a rise is significant when its one-sided p
        value is below it.
      actor_start: What the MLAC actor knows at the switch: "regression": while RMAC acts,
        the actor is trained by regression onto RMAC's policy actions at the visited states
        (``update_towards``, every learning step), so that MLAC starts from RMAC's
        behaviour; "zero": nothing (its initial parameters, as an MLAC agent's first
        episode) -- the alternative, measured.

    Greedy episodes learn what the acting algorithm's code rule says (RMAC: nothing; MLAC:
    all but the actor) under ``greedy_learning = "code"``.  The critic and the process model
    are shared: they learn throughout and carry over.
    """

    switch_rule: Literal["plateau", "episode"] = "plateau"
    switch_episode: int = 200
    switch_horizon: int = 20
    switch_alpha: float = 0.05
    actor_start: Literal["regression", "zero"] = "regression"

    RENAMED: ClassVar[dict[str, str]] = {}
    BEFORE_GREEDY_OPTIONS: ClassVar[dict[str, Any]] = {}

    @classmethod
    def upgrade_agent(cls, agent: dict[str, Any], config: dict[str, Any]) -> None:
        """Nothing: the algorithm is newer than every earlier version's configuration."""

    def check(self) -> None:
        super().check()
        self.need(self.switch_episode >= 0, "switch_episode", ">= 0")
        self.need(self.switch_horizon >= 3, "switch_horizon", ">= 3")
        self.need(0 < self.switch_alpha < 1, "switch_alpha", "in (0, 1)")
