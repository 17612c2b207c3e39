"""Model-learning actor-critic algorithms (SAC, MLAC, RMAC) with linear-in-parameters approximators."""

__version__ = "0.1.0"
