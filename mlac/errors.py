"""The errors the algorithms raise for a bad configuration and for a diverged experiment, and
the executors' for workers lost."""


class ConfigError(ValueError):
    """A configuration names a field that does not exist or gives it a bad value."""


class DivergenceError(RuntimeError):
    """A learning experiment produced a non-finite state, value or TD error."""


class NonFiniteError(DivergenceError, ValueError):
    """An approximator was given a non-finite input, error or target: within a learning
    experiment a divergence (the experiment's result), for a direct caller a bad value."""


class WorkersLost(RuntimeError):
    """An experiment's workers died more often than the scheduler retries it."""
