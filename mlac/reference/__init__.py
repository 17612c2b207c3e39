"""Readable reference implementations: the place to read the algorithms.

Everything here is plain numpy, written top to bottom for clarity rather than speed. It is
the specification the compiled kernels in ``mlac.approximators`` are tested against
(``tests/test_reference_approximators.py``): for the same constructor arguments and the same
sequence of calls, the reference and the fast classes give the same values, Jacobians and
parameters to 1e-9.

* ``ReferenceRBF`` -- normalized radial basis functions on a grid (paper Sec. IV-A,
  eqs. (6)-(7)); fast version ``mlac.approximators.rbf.RBF``.
* ``ReferenceLLR`` -- local linear regression over a sample memory (paper Sec. IV-B);
  fast version ``mlac.approximators.llr.LLR``.
"""

from mlac.reference.llr import ReferenceLLR
from mlac.reference.rbf import ReferenceRBF

__all__ = ["ReferenceLLR", "ReferenceRBF"]
