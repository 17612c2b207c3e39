"""Function approximators linear in their parameters: the interface, normalized RBF and LLR."""

from mlac.approximators.base import Approximator
from mlac.approximators.factory import ApproximatorConfig, LLRConfig, RBFConfig, make_approximator
from mlac.approximators.llr import LLR
from mlac.approximators.rbf import RBF

__all__ = [
    "LLR",
    "RBF",
    "Approximator",
    "ApproximatorConfig",
    "LLRConfig",
    "RBFConfig",
    "make_approximator",
]
