"""The layers: the algorithms import neither MuJoCo nor ``envs`` nor ``render``, ``envs``
imports nothing of ``mlac``, and the reference implementations are plain numpy."""

import ast
import subprocess
import sys


def modules_loaded_by(imports: str, bad: str) -> list[str]:
    """The modules matching the expression ``bad`` (of a module name ``m``) that a fresh
    interpreter has loaded after running ``imports``."""
    code = f"import sys\n{imports}\nprint([m for m in sorted(sys.modules) if {bad}])\n"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return ast.literal_eval(result.stdout)


def test_algorithms_do_not_import_mujoco_envs_or_render():
    imports = (
        "import mlac.approximators, mlac.agents, mlac.loop, mlac.config, mlac.spec, mlac.reference"
    )
    bad = "m.split('.')[0] in ('mujoco', 'dm_control', 'envs', 'render')"
    assert modules_loaded_by(imports, bad) == []


def test_envs_imports_nothing_of_mlac():
    imports = (
        "import envs\n"
        "env = envs.load('pendulum', 'swingup')\n"
        "envs.flatten_observation(env.reset().observation), env.model_info"
    )
    assert modules_loaded_by(imports, "m.split('.')[0] == 'mlac'") == []


#: The fast path: numba, the compiled kernels, the fast agents and approximators.
FAST = (
    "m.split('.')[0] == 'numba' or m.endswith(('._kernels', '.fast', '.agent', '.factory'))"
    " or m in ('mlac.agents.base', 'mlac.approximators.base')"
)


def test_the_configuration_loads_no_numba_and_no_agent():
    assert modules_loaded_by("import mlac.config", FAST) == []
    assert "mlac.config" in modules_loaded_by("import mlac.config", "m.startswith('mlac')")


def test_the_reference_implementations_are_plain_numpy():
    """The reference episode, every registered algorithm's reference step and every
    approximator's reference class load nothing of the fast path."""
    imports = (
        "import mlac.reference.episode\n"
        "from mlac import registry\n"
        "[registry.algorithm(a).reference_class() for a in registry.algorithm_names()]\n"
        "[registry.approximator(a).reference_class() for a in registry.approximator_names()]"
    )
    assert modules_loaded_by(imports, FAST) == []
    loaded = modules_loaded_by(imports, "m.startswith('mlac.')")
    assert "mlac.agents.rmac.reference" in loaded and "mlac.approximators.llr.reference" in loaded


def test_envs_and_the_agents_flatten_observations_alike():
    import numpy as np

    import envs
    from mlac.spec import flatten_observation

    observations = [
        {"angle": np.array([0.5]), "velocity": np.array([-2.0])},
        {"b": np.arange(6, dtype=np.float32).reshape(2, 3), "a": np.array(4.0), "c": np.ones(2)},
        np.arange(3.0),
        envs.load("pendulum", "swingup").reset().observation,
    ]
    for observation in observations:
        expected = envs.flatten_observation(observation)
        np.testing.assert_array_equal(flatten_observation(observation), expected)
        assert expected.dtype == np.float64
