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


def test_the_reference_implementations_use_no_numba_kernels():
    code = (
        "import sys\n"
        "import mlac.reference, mlac.reference.sac, mlac.reference.mlac, mlac.reference.rmac\n"
        "bad = [m for m in sys.modules if m.startswith('mlac.approximators._')\n"
        "       or m.startswith('mlac.agents')]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
