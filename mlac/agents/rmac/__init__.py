"""RMAC, the reference-model actor-critic (the paper's Section III-C, eq. (5)), in one folder.

``settings`` holds its settings class, ``reference`` its learning step in plain numpy (the
specification), ``agent`` its fast agent (loads numba; imported on first use through
``mlac.registry``).
"""

from mlac.agents.rmac.settings import RMACConfig

__all__ = ["RMACConfig"]
