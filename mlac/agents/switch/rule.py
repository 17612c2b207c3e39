"""When the switching agent switches from RMAC to MLAC: a pure function of its settings, the
episode about to start and its learning returns so far (shared by the fast agent and the
reference step, so both switch at the same episode)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from scipy import stats

from mlac.agents.switch.settings import SwitchConfig


def rise_p_value(returns: Sequence[float]) -> float:
    """The one-sided p value of a rise: the least-squares slope of ``returns`` against their
    index, tested against 0 (H0: slope <= 0) with Student's t on n - 2 degrees of freedom.

    1 for a slope <= 0 that is exactly flat; 0 for a strictly rising series without noise.
    """
    n = len(returns)
    if n < 3:
        raise ValueError(f"a slope test needs at least 3 returns, got {n}")
    t_mean = (n - 1) / 2.0
    y_mean = math.fsum(returns) / n
    sxx = math.fsum((i - t_mean) ** 2 for i in range(n))
    sxy = math.fsum((i - t_mean) * (y - y_mean) for i, y in enumerate(returns))
    slope = sxy / sxx
    residuals = math.fsum((y - y_mean - slope * (i - t_mean)) ** 2 for i, y in enumerate(returns))
    se = math.sqrt(residuals / (n - 2) / sxx)
    if se == 0.0:
        return 0.0 if slope > 0 else 1.0
    return float(stats.t.sf(slope / se, n - 2))


def switch_due(settings: SwitchConfig, episode: int, returns: Sequence[float]) -> bool:
    """Whether the agent switches to MLAC at the start of ``episode``, given the returns of
    its learning episodes so far (``SwitchConfig.switch_rule``)."""
    if episode >= settings.switch_episode:
        return True
    if settings.switch_rule == "episode" or len(returns) < settings.switch_horizon:
        return False
    window = returns[-settings.switch_horizon :]
    return rise_p_value(window) >= settings.switch_alpha


def switching_episode(settings: SwitchConfig, returns: Sequence[float]) -> int:
    """The episode at which an experiment of learning episodes with these ``returns``
    switched (``switch_due`` replayed at each episode's start), or -1 if it did not: what
    a study that keeps only the returns can tell of its switching agents."""
    for episode in range(len(returns) + 1):
        if switch_due(settings, episode, returns[:episode]):
            return episode
    return -1
