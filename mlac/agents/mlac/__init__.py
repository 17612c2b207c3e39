"""MLAC, the model-learning actor-critic (the paper's Section III-B, eq. (3)), in one folder.

``settings`` holds its settings class, ``reference`` its learning step in plain numpy (the
specification), ``agent`` its fast agent (loads numba; imported on first use through
``mlac.registry``).
"""

from mlac.agents.mlac.settings import MLACConfig

__all__ = ["MLACConfig"]
