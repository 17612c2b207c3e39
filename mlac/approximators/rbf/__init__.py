"""RBF approximators in one folder: ``settings`` (their configuration and the rules of the
kind), ``fast`` (the compiled implementation, loads numba), ``reference`` (plain numpy)."""

from mlac.approximators.rbf.settings import RBFConfig

__all__ = ["RBFConfig"]
