"""The errors the algorithms raise for a bad configuration and for a diverged experiment, and
the executors' for workers lost, and the interruption of a command."""

import signal


class ConfigError(ValueError):
    """A configuration names a field that does not exist or gives it a bad value."""


class DivergenceError(RuntimeError):
    """A learning experiment produced a non-finite state, value or TD error."""


class NonFiniteError(DivergenceError, ValueError):
    """An approximator was given a non-finite input, error or target: within a learning
    experiment a divergence (the experiment's result), for a direct caller a bad value."""


class WorkersLost(RuntimeError):
    """An experiment's workers died more often than the scheduler retries it."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) or SIGTERM, raised in the main thread by ``mlac``'s signal handlers.

    A runner the interruption passes through may say what it keeps (a plain
    ``KeyboardInterrupt`` takes the same attributes): ``finished``, the experiments this call
    finished; ``kept``, what is kept, in words (``mlac.app.cli`` prints it).

    Attributes:
      signum: The signal.
    """

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
