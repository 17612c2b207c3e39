"""LLR approximators in one folder: ``settings`` (their configuration and the rules of the
kind), ``fast`` (the compiled implementation, loads numba), ``reference`` (plain numpy)."""

from mlac.approximators.llr.settings import LLRConfig

__all__ = ["LLRConfig"]
