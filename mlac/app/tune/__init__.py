"""``mlac tune``: automatic tuning of a configuration on any plant with Optuna, its trials as
jobs of the execution layer, its study in a real database, its best configuration confirmed
on fresh seeds.

* ``space`` -- the search space (TOML by dotted field names), checked against the schema;
* ``search`` -- the study, the trials, the store of experiments, the confirmation;
* ``report`` -- ``tuning.md``, ``best.toml`` and Optuna's plots.

See ``docs/tuning.md``.
"""
