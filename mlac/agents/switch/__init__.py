"""RMAC -> MLAC switching (the paper's Section VI: "starting with RMAC and switching to MLAC
when the performance does not significantly increase anymore"), in one folder.

``settings`` holds its settings class, ``rule`` the switching test (shared by both
implementations), ``reference`` its learning step in plain numpy (the specification),
``agent`` its fast agent (loads numba; imported on first use through ``mlac.registry``).
"""

from mlac.agents.switch.settings import SwitchConfig

__all__ = ["SwitchConfig"]
