"""The errors the algorithms raise for a bad configuration and for a diverged experiment."""


class ConfigError(ValueError):
    """A configuration names a field that does not exist or gives it a bad value."""


class DivergenceError(RuntimeError):
    """A learning experiment produced a non-finite state, value or TD error."""
