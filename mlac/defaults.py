"""Defaults for any task: how the pendulum's settings carry over, and the sizes a task implies.

Table I was tuned for the paper's pendulum: 0.03 s control steps, 100-step episodes, an
input in [-3, 3] and a quadratic reward.  ``carry_over`` moves those per-step quantities to
another task by what they mean in time and in the task's units (``docs/other-plants.md``
gives the reasoning):

=====================  ==================================================================
quantity               carried over as
=====================  ==================================================================
action repeat          R = round(0.03 s / Ts), at least 1: the agent acts at the step
                       nearest the paper's (a suite task's 0.01 s: every 3rd step, 0.03 s);
                       Ts' = R Ts is the agent's step in the rows below.  At very small
                       steps the TD error's signal, r + gamma V(x') - V(x), drowns in the
                       approximators' noise: a step of the paper's size keeps its scale
gamma                  the same horizon in seconds: gamma' = gamma ** (Ts' / 0.03 s)
                       (0.97 is a time constant of -Ts / ln(gamma) = 0.985 s)
exploration sigma      the same share of the action range, and the same exploration
                       power per second: sigma' = sigma * (h' / 3) * sqrt(0.03 s / Ts'),
                       h' the mean half-range of the inputs, at most h'
exploration interval   unchanged (a draw every 3rd step, the authors' code)
reward scale           the agent learns from c r, c = 5 pi^2 (the pendulum's reward per
                       step doing nothing) / the task's per agent step (suite: R, its
                       rewards lie in [0, 1] per step), so that TD errors, values and
                       actor steps keep Table I's scale (``mlac.app.tasks.reward_scale``)
LLR memory N           the same number of episodes remembered, and sqrt(10) times more per
                       input beyond the role's on the pendulum (2 states, 3 with the action),
                       at most 10x: N' = N * steps' / 100 * min(10, sqrt(10) ** (d' - d))
LLR neighbours k       at least 2 (d + 1) for d inputs (twice a local linear fit's unknowns)
sizes                  left to ``resolve``: RBF centres and ranges, LLR distance weights
                       (each kind's ``carry_over`` and ``resolve``, in its settings class)
LLR translation        the critic's, actor's and reference model's distance weight of a
                       translational input (a slide's position or velocity, as the task
                       flags it) a tenth of 1 / span (``LLRConfig.translation_weight``)
=====================  ==================================================================

``resolve`` fills what a task implies and a configuration leaves empty: the input ranges
(``config.ranges``), RBF centres (``DEFAULT_CENTRES`` per input, refused beyond the feature
budget) and centre ranges, LLR distance weights 1 / span per input, where MLAC takes
dr/du from (the task's, or a learned reward model), and the colored exploration's sequence
length (its draws per episode).  Every filled value is written into the
configuration, so ``config.json`` records it; every one can be set instead by its dotted name.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mlac.agents.settings import STATE_ACTION_ROLES
from mlac.config import ExperimentConfig
from mlac.errors import ConfigError
from mlac.spec import TaskInfo

__all__ = [
    "ISSUE_20",
    "PAPER_ACTION_HALF_RANGE",
    "PAPER_STEPS",
    "PAPER_TIMESTEP",
    "RULES",
    "RULE_SETS",
    "SPARSE_ONLY",
    "Rules",
    "action_repeat",
    "carry_over",
    "resolve",
]

PAPER_TIMESTEP = 0.03  # s, the paper's Ts
PAPER_STEPS = 100  # control steps per episode (3 s)
PAPER_ACTION_HALF_RANGE = 3.0  # V: u in [-3, 3]


def action_repeat(control_timestep: float) -> int:
    """R = round(0.03 s / Ts), at least 1: the action repeat nearest the paper's step."""
    return max(1, round(PAPER_TIMESTEP / control_timestep))


@dataclass(frozen=True)
class Rules:
    """The carry-over rules where there is a choice (``docs/other-plants.md`` gives the
    measurements that chose ``RULES``; ``ISSUE_20`` are the rules before the benchmark).

    A task's reward is **sparse** when at least ``sparse_share`` of the steps of a warm-up
    of random actions give the same reward (``mlac.app.tasks.reward_sparsity``: the suite's
    pendulum swing-up, point mass, reacher, ball-in-cup, sparse cart-pole balance and
    acrobot; not the paper's pendulum, this package's cart-pole or the suite's dense
    cart-pole tasks).  A task with a dense reward gets the paper's rules: the pendulum's
    horizon in seconds (tau = 0.985 s) and white exploration, sigma the same share of the
    action range and the same power per second, every 3rd step.

    Attributes:
      sparse: What a task with a sparse reward gets: "red", exploration by 1/f^``beta``
        noise (``agent.exploration.kind = "colored"``) on every step over the whole
        half-range, which pushes the plant the same way for seconds and so meets a reward
        that white draws average away, and gamma's time constant the pendulum's share of its
        episode (0.985 s of 3 s, ``HORIZON_SHARE``; at least 0.985 s), so that a reward
        seconds away is within the horizon; or "paper", the dense task's rules.
      beta: The red rule's exponent (2: red, Brownian-like; 1 would be pink).
      sparse_share: The share of equal warm-up rewards from which a reward is sparse.
    memory_growth: The LLR memory's factor per input beyond the role's on the pendulum
      (sqrt(10): a decade per two inputs).  A nearest-neighbour memory covers a space of
      more dimensions thinly: on this package's cart-pole (4 states against the pendulum's
      2) the tunings of issue 22 chose memories of 15,000-25,000 against the carried 2,000.
    memory_cap: The largest memory factor (10: the search is linear in N).
    translation_weight: The critic's, actor's and reference model's distance weight of a
      translational input (``TaskInfo.translation_mask``) as a share of 1 / span.  1 / span
      treats a cart's position like a pole's angle, while the value and the policy of a
      cart-pole depend on the pole far more: the tunings chose about a twentieth for the
      cart's position and a tenth for its velocity, relative to the angle.
    """

    sparse: str = "red"
    beta: float = 2.0
    sparse_share: float = 0.5
    memory_growth: float = math.sqrt(10.0)
    memory_cap: float = 10.0
    translation_weight: float = 0.1

    def memory_factor(self, excess: int) -> float:
        """The LLR memory's factor for ``excess`` more inputs than the role has on the
        pendulum: ``memory_growth`` per input, at most ``memory_cap`` (1 for no more)."""
        return min(self.memory_cap, self.memory_growth ** max(0, excess))


#: The rules of ``carry_over`` by default.
RULES = Rules()
#: The rules of the carry-over before the benchmark (issue 20): the benchmark's "before".
ISSUE_20 = Rules(sparse="paper", memory_growth=1.0, translation_weight=1.0)
#: The rules of the benchmark's first run (the sparse rule only): the "before" of the
#: memory and translation rules.
SPARSE_ONLY = Rules(memory_growth=1.0, translation_weight=1.0)
#: Named rule sets, for measuring one rule's effect (``mlac benchmark --rules``).
RULE_SETS = {
    "default": RULES,
    "sparse-only": SPARSE_ONLY,
    "issue-20": ISSUE_20,
    "no-memory": Rules(memory_growth=1.0),
    "no-translation": Rules(translation_weight=1.0),
}
#: The roles whose outputs are a value or a policy, where the translation rule applies
#: (not the process and reward models: they predict the translational inputs too).
VALUE_POLICY_ROLES = ("critic", "actor", "reference")
#: Each role's inputs on the paper's pendulum: the state (2), with the action (3).
PAPER_STATE_DIM = 2
#: The pendulum's time constant as a share of its episode: 0.985 s of 3 s.
HORIZON_SHARE = -PAPER_TIMESTEP / math.log(0.97) / (PAPER_TIMESTEP * PAPER_STEPS)


def carry_over(
    config: ExperimentConfig,
    task: TaskInfo,
    control_timestep: float,
    steps: float,
    reward_scale: float = 1.0,
    rules: Rules = RULES,
    sparsity: float = 0.0,
) -> ExperimentConfig:
    """The (pendulum) configuration moved to a task of another time step, episode length,
    action range and reward scale (the module docstring's table); size fields are emptied
    for ``resolve``.

    Args:
      config: A configuration tuned for the paper's pendulum (a Table I preset).
      task: The task's action bounds and state size.
      control_timestep: The agent's seconds per step (the task's control step times the
        action repeat).
      steps: The agent's steps per episode (inf: treated as the paper's 100).
      reward_scale: The factor c the agent's rewards are multiplied by.
      rules: The rules where there is a choice (``Rules``).
      sparsity: The share of equal rewards in a warm-up (``Rules``: sparse from
        ``rules.sparse_share``).
    """
    config = copy.deepcopy(config)
    config.agent.reward_scale = float(reward_scale)
    ts_ratio = control_timestep / PAPER_TIMESTEP
    agent = config.agent
    agent.gamma = agent.gamma**ts_ratio
    red = rules.sparse == "red" and sparsity >= rules.sparse_share
    if red and math.isfinite(steps):
        tau = -control_timestep / math.log(agent.gamma)  # the pendulum's 0.985 s
        tau = max(tau, HORIZON_SHARE * steps * control_timestep)
        agent.gamma = math.exp(-control_timestep / tau)
    half_range = float(np.mean(0.5 * (task.action_high - task.action_low)))
    if red:
        agent.exploration.kind, agent.exploration.beta = "colored", float(rules.beta)
        agent.exploration.sigma, agent.exploration.interval = half_range, 1
    else:
        share = agent.exploration.sigma * half_range / PAPER_ACTION_HALF_RANGE
        agent.exploration.sigma = min(share / math.sqrt(ts_ratio), half_range)
    agent.carry_over()  # the algorithm's own rule (AgentConfig.carry_over)
    episode_ratio = steps / PAPER_STEPS if math.isfinite(steps) else 1.0
    n, m = task.state_dim, task.action_dim
    for role in config.roles:  # each kind's rule (ApproximatorConfig.carry_over)
        with_action = role in STATE_ACTION_ROLES
        inputs = n + m if with_action else n
        paper_inputs = PAPER_STATE_DIM + 1 if with_action else PAPER_STATE_DIM
        translation = rules.translation_weight if role in VALUE_POLICY_ROLES else 1.0
        getattr(config, role).carry_over(
            inputs, episode_ratio, rules.memory_factor(inputs - paper_inputs), translation
        )
    config.ranges.low, config.ranges.high = (), ()
    return config


def resolve(
    config: ExperimentConfig,
    task: TaskInfo,
    low: Sequence[float],
    high: Sequence[float],
    steps: float = math.inf,
) -> ExperimentConfig:
    """The configuration with every field a task implies filled where it is empty.

    Args:
      config: The configuration (its given fields are kept).
      task: The task as the agents see it (sizes, angles, action bounds, dr/du).
      low: The state's input ranges where ``config.ranges`` is empty, low side, finite.
      high: As ``low``, high side.
      steps: The agent's steps per episode: the colored exploration's sequence length is
        its draws per episode (steps / interval) where ``agent.exploration.length`` is 0.

    Raises:
      ConfigError: When a given field does not fit the task, an RBF grid exceeds its
        feature budget, or MLAC is to use a dr/du the task does not give.
    """
    config = copy.deepcopy(config)
    n = task.state_dim
    if not config.ranges.low and not config.ranges.high:
        angles = task.angle_mask.tolist()
        pairs = list(zip(low, high, angles, strict=True))
        config.ranges.low = tuple(-math.pi if a else float(lo) for lo, _, a in pairs)
        config.ranges.high = tuple(math.pi if a else float(hi) for _, hi, a in pairs)
    if len(config.ranges.low) != n or len(config.ranges.high) != n:
        raise ConfigError(
            f"ranges.low and ranges.high must give one value per state element ({n}), got "
            f"{len(config.ranges.low)} and {len(config.ranges.high)}"
        )
    config.agent.resolve(config, task)  # the algorithm's own rule (AgentConfig.resolve)
    explore = config.agent.exploration
    if explore.kind == "colored" and explore.length == 0 and math.isfinite(steps):
        explore.length = max(2, math.ceil(steps / explore.interval))  # draws per episode
    state_low, state_high = np.array(config.ranges.low), np.array(config.ranges.high)
    state = (state_low, state_high, task.translation_mask)
    with_action = (
        np.concatenate((state_low, task.action_low)),
        np.concatenate((state_high, task.action_high)),
        np.concatenate((task.translation_mask, np.zeros(task.action_dim, np.bool_))),
    )
    for role in config.roles:  # each kind's rule (ApproximatorConfig.resolve)
        inputs = with_action if role in STATE_ACTION_ROLES else state
        getattr(config, role).resolve(role, *inputs)
    return config
