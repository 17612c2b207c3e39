"""Temporally correlated exploration noise: Gaussian with power spectrum 1/f^beta.

The paper explores with white noise, Delta u_k ~ N(0, sigma^2) drawn afresh (Algorithm 1,
line 21).  On a task whose reward lies seconds of coordinated pushing away (a sparse
swing-up), white noise of every step averages out within a few steps; noise whose spectrum
falls as 1/f^beta moves the plant further: beta = 0 is white, 1 is pink (the default of
Eberhard et al., ICLR 2023, "Pink noise is all you need"), 2 is red (Brownian).  The
sequences come from the maintained ``colorednoise`` package (Timmer and Koenig's method, by
FFT), each of unit variance, seeded by the agent's generator.

Both paths use this one class: the fast agents (``mlac.agents.base.Exploration``) and the
reference episode (``mlac.reference.episode``), so they draw the same numbers.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_LENGTH", "ColoredNoise", "sequence_length"]

#: Draws per sequence where a configuration leaves ``exploration.length`` 0 and no task
#: filled it in (``mlac.app.tasks.resolve_config`` writes the agent's steps per episode).
DEFAULT_LENGTH = 1000


def sequence_length(length: int) -> int:
    """``exploration.length``, 0 read as ``DEFAULT_LENGTH``."""
    return int(length) or DEFAULT_LENGTH


class ColoredNoise:
    """Unit-variance 1/f^beta Gaussian noise, one sequence of ``length`` draws per action
    element at a time: a fresh sequence at the first draw of each episode (``restart``) and
    whenever one is used up, so episodes are independent and correlations reach over up to
    ``length`` draws.

    Args:
      beta: The spectrum's exponent (0 white, 1 pink, 2 red).
      action_dim: The number of action elements (independent sequences).
      length: Draws per sequence (the agent's steps per episode is the natural choice).
      rng: The generator the sequences are drawn from.
    """

    def __init__(self, beta: float, action_dim: int, length: int, rng: np.random.Generator):
        self.beta = float(beta)
        self.length = int(length)
        self._m = int(action_dim)
        self._rng = rng
        self._sequence = np.empty((0, self._m))
        self._next = 0

    def restart(self) -> None:
        """The next draw starts a fresh sequence (at the start of an episode)."""
        self._next = self._sequence.shape[0]

    def draw(self) -> np.ndarray:
        """The sequence's next value, shape (action_dim,), a new array."""
        if self._next >= self._sequence.shape[0]:
            from colorednoise import powerlaw_psd_gaussian

            drawn = powerlaw_psd_gaussian(self.beta, (self._m, self.length), random_state=self._rng)
            self._sequence = np.ascontiguousarray(np.asarray(drawn, np.float64).T)
            self._next = 0
        value = self._sequence[self._next].copy()
        self._next += 1
        return value
