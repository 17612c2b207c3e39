"""MJCF plants shipped with mlac (installed as the package ``envs.models``)."""

from __future__ import annotations

from pathlib import Path

DIRECTORY = Path(__file__).resolve().parent


def available() -> list[str]:
    """Names of the shipped MJCF files."""
    return sorted(p.name for p in DIRECTORY.glob("*.xml"))


def path(name: str) -> Path:
    """Path of a shipped MJCF file, e.g. ``path("pendulum.xml")``."""
    p = DIRECTORY / name
    if not p.is_file():
        raise FileNotFoundError(f"no model {name!r} in {DIRECTORY}; available: {available()}")
    return p


def read(name: str) -> str:
    """Text of a shipped MJCF file."""
    return path(name).read_text()
