"""Readable reference implementations: the place to read the algorithms.

Everything here is plain numpy (no numba, caches or packed arrays), written top to bottom for
clarity rather than speed. It is the specification the fast path (``mlac.approximators``,
``mlac.agents``) is tested against: from the same state, the fast and the reference code give
the same values, Jacobians, actions, TD errors and parameters to 1e-9
(``tests/test_reference_approximators.py``, ``tests/test_reference_agents.py``; one known
deviation of the fast LLR is tracked there as a strict xfail).

Each algorithm and approximator keeps its reference beside its fast implementation, in its
own folder:

* ``mlac/approximators/rbf/reference.py`` -- ``ReferenceRBF``, normalized radial basis
  functions on a grid (Sec. IV-A, eqs. (6)-(7)).
* ``mlac/approximators/llr/reference.py`` -- ``ReferenceLLR``, local linear regression over
  a sample memory (Sec. IV-B).
* ``mlac/agents/sac/reference.py``, ``mlac/agents/mlac/reference.py``,
  ``mlac/agents/rmac/reference.py`` -- one learning step of SAC (eq. (2)), MLAC (eq. (3),
  with the learned reward model) and RMAC (eq. (5)), in the order of Algorithm 1.
* ``mlac.rules`` -- the small rules both paths share: the TD error (eq. (1a)), saturation,
  the exploration schedule, the process model's target, the saturation mask.

Here:

* ``common`` -- the reference steps' glue: exploration draws, action selection, the critic
  and process-model updates (Algorithm 1, lines 17-22), and ``ReferenceStep``.
* ``episode.run_episode`` -- Algorithm 1's loop around any registered algorithm's step.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ReferenceLLR", "ReferenceRBF"]


def __getattr__(name: str) -> Any:
    if name == "ReferenceLLR":
        from mlac.approximators.llr.reference import ReferenceLLR

        return ReferenceLLR
    if name == "ReferenceRBF":
        from mlac.approximators.rbf.reference import ReferenceRBF

        return ReferenceRBF
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
