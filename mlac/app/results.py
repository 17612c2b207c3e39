"""Result files: atomic writes, and one small, verifiable file per finished experiment."""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from mlac.agents.settings import ROLES
from mlac.config import SPEED_ONLY_FIELDS, ExperimentConfig, to_dict

#: Fields added after results were committed, with their defaults: left out of the digest
#: while at their default, so a configuration that does not use them keeps the digest it
#: had before they existed (the committed study's results stay valid and resumable).
LATER_FIELDS: dict[str, object] = {
    "agent.exploration.kind": "white",
    "agent.exploration.beta": 1.0,
    "agent.exploration.length": 0,
    "agent.reward_shift": 0.0,
    **{f"{role}.translation_weight": 1.0 for role in ROLES},
}


def atomic_write_text(path: Path, text: str) -> None:
    """Writes a text file so that readers see the old file or the new one, never a part."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def config_hash(config: ExperimentConfig) -> str:
    """A short digest of what determines a configuration's results: equal for configurations
    that differ only in ``SPEED_ONLY_FIELDS`` (so results stay valid across such settings),
    and blind to ``LATER_FIELDS`` at their defaults."""
    text = json.dumps(_results_fields(to_dict(config)), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _results_fields(data: object, prefix: str = "") -> object:
    """``data`` (nested dicts) without the speed-only fields and the later fields at their
    defaults."""
    if not isinstance(data, dict):
        return data
    kept = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key in SPEED_ONLY_FIELDS or (name in LATER_FIELDS and value == LATER_FIELDS[name]):
            continue
        kept[key] = _results_fields(value, f"{name}.")
    return kept


class CorruptResult(ValueError):
    """A result file that is truncated, unreadable or of another configuration."""


def experiment_contents(
    returns: np.ndarray,
    seed: int,
    digest: str,
    wall_time: float,
    error: str | None = None,
    evaluation: np.ndarray | None = None,
    cpu_time: float | None = None,
) -> dict[str, np.ndarray]:
    """The arrays of one experiment's result file: its returns, seed, configuration digest,
    wall time and, for a diverged experiment, why it stopped (else ""); the returns of its
    evaluation episodes and its CPU seconds where given."""
    contents = {
        "returns": np.asarray(returns, np.float64),
        "seed": np.array(seed),
        "config_hash": np.array(digest),
        "wall_time": np.array(wall_time),
        "error": np.array(error or ""),
    }
    if evaluation is not None:
        contents["evaluation"] = np.asarray(evaluation, np.float64)
    if cpu_time is not None:
        contents["cpu_time"] = np.array(cpu_time)
    return contents


def write_result(path: Path, contents: dict[str, np.ndarray]) -> None:
    """Writes a result file's arrays atomically as ``.npz`` (no pickle): readers see the
    whole file or none."""
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, **contents)
    tmp.replace(path)


def write_experiment(
    path: Path,
    returns: np.ndarray,
    seed: int,
    digest: str,
    wall_time: float,
    error: str | None = None,
) -> None:
    """Writes one experiment's returns atomically as ``.npz`` (no pickle); a diverged
    experiment's file holds the episodes it completed and ``error``, why it stopped."""
    write_result(path, experiment_contents(returns, seed, digest, wall_time, error))


def read_experiment(path: Path, episodes: int, digest: str) -> tuple[np.ndarray, float, str | None]:
    """Reads and checks one experiment file: (returns, wall time, why it diverged or None).

    A finished experiment holds ``episodes`` finite returns; a diverged one the finite
    returns of the episodes it completed (fewer) and the reason.

    Raises:
      CorruptResult: When it cannot be read, is of another configuration, or its returns
        are not as described.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            returns = np.asarray(data["returns"], np.float64)
            found = str(data["config_hash"])
            wall = float(data["wall_time"])
            error = str(data["error"]) if "error" in data.files else ""
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise CorruptResult(f"{path}: unreadable ({e})") from None
    if found != digest:
        raise CorruptResult(f"{path}: written for another configuration ({found} != {digest})")
    complete = returns.shape == (episodes,)
    partial = returns.ndim == 1 and returns.size < episodes and bool(error)
    if not (complete or partial) or not np.isfinite(returns).all():
        raise CorruptResult(f"{path}: expected {episodes} finite returns, got {returns.shape}")
    return returns, wall, error or None
