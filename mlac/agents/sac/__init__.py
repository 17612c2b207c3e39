"""SAC, the standard actor-critic (the paper's Section III-A, eq. (2)), in one folder.

``settings`` holds its settings class, ``reference`` its learning step in plain numpy (the
specification), ``agent`` its fast agent (loads numba; imported on first use through
``mlac.registry``).
"""

from mlac.agents.sac.settings import SACConfig

__all__ = ["SACConfig"]
