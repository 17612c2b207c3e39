"""TOML files: reading with one clear error (placeholder; the CLI work replaces it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mlac.errors import ConfigError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def read(path: str | Path) -> dict[str, Any]:
    """The tables of a TOML file.

    Raises:
      ConfigError: For an unreadable or malformed file.
    """
    try:
        return tomllib.loads(Path(path).read_text())
    except OSError as e:
        raise ConfigError(f"cannot read configuration file {path}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"configuration file {path} is not valid TOML: {e}") from None
