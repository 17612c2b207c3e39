"""Function approximators linear in their parameters: the interface, and one folder per kind
(``rbf``, ``llr``: settings, fast implementation, reference), registered in ``mlac.registry``.

Importing this package loads no numba: the implementations are imported on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from mlac.approximators.llr.settings import LLRConfig
from mlac.approximators.rbf.settings import RBFConfig
from mlac.approximators.settings import ApproximatorConfig, Shape

#: Lazily imported names -> their modules (the implementations load numba).
_LAZY = {
    "Approximator": "mlac.approximators.base",
    "make_approximator": "mlac.approximators.factory",
    "RBF": "mlac.approximators.rbf.fast",
    "LLR": "mlac.approximators.llr.fast",
}

__all__ = ["ApproximatorConfig", "LLRConfig", "RBFConfig", "Shape", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
