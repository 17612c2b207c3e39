"""The algorithms layer imports neither MuJoCo nor ``envs`` nor ``render``."""

import subprocess
import sys


def test_algorithms_do_not_import_mujoco_envs_or_render():
    code = (
        "import sys\n"
        "import mlac.approximators, mlac.agents, mlac.loop, mlac.config, mlac.spec\n"
        "import mlac.reference\n"
        "bad = [m for m in ('mujoco', 'dm_control', 'envs', 'render') if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_envs_imports_nothing_of_mlac():
    code = (
        "import sys\n"
        "import envs\n"
        "env = envs.load('pendulum', 'swingup')\n"
        "envs.flatten_observation(env.reset().observation), env.model_info\n"
        "bad = [m for m in sys.modules if m == 'mlac' or m.startswith('mlac.')]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_reference_implementations_are_plain_numpy():
    code = (
        "import sys\n"
        "import mlac.reference.episode\n"
        "bad = [m for m in sys.modules if m.startswith('mlac.approximators')\n"
        "       or m.startswith('mlac.agents') or m == 'numba']\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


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
