"""Readable reference implementations: the place to read the algorithms.

Everything here is plain numpy (no numba, caches or packed arrays), written top to bottom for
clarity rather than speed. It is the specification the fast path (``mlac.approximators``,
``mlac.agents``) is tested against: from the same state, the fast and the reference code give
the same values, Jacobians, actions, TD errors and parameters to 1e-9
(``tests/test_reference_approximators.py``, ``tests/test_reference_agents.py``; one known
deviation of the fast LLR is tracked there as a strict xfail).

* ``rbf.ReferenceRBF`` -- normalized radial basis functions on a grid (Sec. IV-A,
  eqs. (6)-(7)).
* ``llr.ReferenceLLR`` -- local linear regression over a sample memory (Sec. IV-B).
* ``common`` -- what the three algorithms share: the TD error (eq. (1a)), the critic and
  process-model updates, exploration and action selection (Algorithm 1, lines 7, 17-22).
* ``sac.sac_step``, ``mlac.mlac_step``, ``rmac.rmac_step`` -- one learning step of SAC
  (eq. (2)), MLAC (eq. (3)) and RMAC (eq. (5)), in the order of Algorithm 1.
* ``episode.run_episode`` -- Algorithm 1's loop around those steps.
"""

from mlac.reference.llr import ReferenceLLR
from mlac.reference.rbf import ReferenceRBF

__all__ = ["ReferenceLLR", "ReferenceRBF"]
