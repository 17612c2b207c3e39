"""The application around the algorithms: runner, training, study, report, statistics, CLI."""
