"""TEMPORARY shim during the layout move (to be removed)."""

from mlac.app.experiment import make_environment, run_experiment, task_info  # noqa: F401
