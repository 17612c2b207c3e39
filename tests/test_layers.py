"""The algorithms layer imports neither MuJoCo nor ``envs`` nor ``render``."""

import subprocess
import sys


def test_algorithms_do_not_import_mujoco_envs_or_render():
    code = (
        "import sys\n"
        "import mlac.approximators, mlac.agents, mlac.loop, mlac.config, mlac.spec\n"
        "bad = [m for m in ('mujoco', 'dm_control', 'envs', 'render') if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
