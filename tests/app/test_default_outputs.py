"""No command writes into the committed results unless told to: each command's default
output, run in a fresh clone of this repository, leaves ``git status`` clean -- no tracked
file changed, nothing untracked that git does not ignore (``runs/local/``, ``runs/train/``,
videos beside agent files)."""

from __future__ import annotations

import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
QUICK = "--experiments 1 --episodes 2 --workers 1 --quiet"
SPACE = '"critic.learning_rate" = { low = 0.05, high = 1.0, log = true }\n'
GRID = 'algo = "sac"\napprox = "rbf"\n[grid]\n"critic.learning_rate" = [0.1, 0.2]\n'

#: Each command with its default output folder (no --out), quick; {tmp}: the test's folder.
COMMANDS = {
    "train+render": [
        "train --algo sac --approx rbf --episodes 2 --seed 0 --workers 1 --quiet",
        "render --agent runs/train/pendulum-swingup/sac-rbf-quick --size 64x48",
    ],
    "reproduce": [f"reproduce --tuning quick --reference '' {QUICK}"],
    # without --steps: the budgets of the committed run (once rewritten by this, in 7 s)
    "benchmark": [
        "benchmark --tasks pendulum/swingup --algos sac-rbf --experiments 1 --workers 1 --quiet"
    ],
    "tune": [
        "tune --algo sac --approx rbf --space {tmp}/space.toml --trials 1 --experiments 1 "
        "--episodes 2 --confirm 0 --workers 1 --quiet"
    ],
    "sweep": [f"sweep --grid {{tmp}}/grid.toml {QUICK}"],
    "sensitivity": [
        f"sensitivity --algo sac --approx rbf --params critic.learning_rate --factors 0.5 {QUICK}"
    ],
    "optimum+demo": ["optimum", "demo"],
}


def _git(*args: str, cwd: Path) -> str:
    result = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.mark.slow
@pytest.mark.render
@pytest.mark.parametrize("name", list(COMMANDS))
def test_a_command_run_with_its_defaults_in_a_fresh_clone_leaves_git_status_clean(tmp_path, name):
    assert (ROOT / ".git").exists(), "the tests run in a git checkout of mlac"
    clone = tmp_path / "clone"
    _git("clone", "-q", str(ROOT), str(clone), cwd=tmp_path)
    (tmp_path / "space.toml").write_text(SPACE)
    (tmp_path / "grid.toml").write_text(GRID)
    for line in COMMANDS[name]:
        argv = shlex.split(line.replace("{tmp}", str(tmp_path)))
        result = subprocess.run(
            [sys.executable, "-m", "mlac.app.cli", *argv],
            cwd=clone,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert result.returncode == 0, result.stderr
    assert _git("status", "--porcelain", "--untracked-files=all", cwd=clone) == ""
    written = _git("status", "--porcelain", "--ignored", "--untracked-files=all", cwd=clone)
    if name not in ("optimum+demo",):  # they wrote, into ignored folders
        assert written.strip(), "the command wrote nothing"
    if name == "train+render":
        assert "runs/train/pendulum-swingup/sac-rbf-quick/agent-seed0.mp4" in written
