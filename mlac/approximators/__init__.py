"""Function approximators linear in their parameters: the interface, normalized RBF and LLR."""

from mlac.approximators.base import Approximator, wrap_angle

__all__ = ["Approximator", "wrap_angle"]
