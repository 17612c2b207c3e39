"""Model-learning actor-critic algorithms: SAC, MLAC and RMAC with RBF or LLR approximators."""

__version__ = "0.1.0"
