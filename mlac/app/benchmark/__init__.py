"""``mlac benchmark``: the paper's learners over suite tasks and plants, beside doing nothing,
random actions, published deep-RL levels and deep SAC run here (``docs/benchmark.md``).

- ``tasks``: the default task set, budgets in environment steps, each cell's configuration;
- ``run``: the jobs, the results store and the baselines;
- ``report``: ``BENCHMARK.md``, ``results.csv`` and the figures (aggregates by ``rliable``);
- ``published``: the published levels at 100k and 500k steps.
"""
