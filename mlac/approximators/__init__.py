"""Function approximators linear in their parameters: the interface, normalized RBF and LLR."""

from mlac.approximators.base import Approximator, wrap_angle
from mlac.approximators.llr import LLR
from mlac.approximators.rbf import RBF

__all__ = ["LLR", "RBF", "Approximator", "wrap_angle"]
