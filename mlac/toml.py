"""TOML for configuration files, grid files and ``--set`` values: read, parse, write, flatten."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mlac.errors import ConfigError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["dumps", "flat", "format_value", "loads", "nested", "read", "tomllib", "value"]


def read(path: str | Path, what: str = "configuration file") -> dict[str, Any]:
    """The tables of a TOML file.

    Args:
      path: The file.
      what: What the file is, for the message ("grid file").

    Raises:
      ConfigError: For an unreadable or malformed file: one line naming the file and why.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise ConfigError(f"cannot read {what} {path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} {path} is not a text file (not UTF-8)") from None
    return loads(text, f"{what} {path}")


def loads(text: str, source: str = "TOML text") -> dict[str, Any]:
    """The tables of a TOML text.

    Raises:
      ConfigError: For malformed TOML, naming ``source`` and the place.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source} is not valid TOML: {e}") from None


def value(text: str) -> Any:
    """The value of ``--set NAME=VALUE``: VALUE read as a TOML value (``0.3``, ``[10, 5]``,
    ``true``, ``"current"``), else the plain string (``current``)."""
    try:
        parsed = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return text
    return parsed["v"] if len(parsed) == 1 else text  # "1\nw = 2" is a string, not 1


def format_value(value: Any) -> str:
    """A value as TOML text: booleans, integers, floats (``inf``, ``nan``), strings, lists
    and tuples of them, numpy scalars.

    Raises:
      TypeError: For a value TOML cannot hold (None, a table).
    """
    item = getattr(value, "item", None)  # a numpy scalar (np.float64 is also a float)
    if callable(item) and getattr(value, "shape", None) == ():
        return format_value(item())
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, int | str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def dumps(values: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """Dotted name -> value as a TOML file of nested tables (what ``mlac train --config``
    reads), top-level keys first, ``header`` as comment lines at the top."""
    tables: dict[str, dict[str, Any]] = {}
    for dotted, item in values.items():
        table, _, key = dotted.rpartition(".")
        tables.setdefault(table, {})[key] = item
    lines = [f"# {line}" for line in header]
    for table in sorted(tables, key=lambda t: (t != "", t)):
        if table:
            lines += ["", f"[{table}]"]
        lines += [f"{key} = {format_value(v)}" for key, v in tables[table].items()]
    return "\n".join(lines) + "\n"


def flat(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` (a nested TOML table) and ``{"a.b": 1}`` alike as ``{"a.b": 1}``."""
    found: dict[str, Any] = {}
    for key, item in table.items():
        if isinstance(item, Mapping):
            found |= flat(item, f"{prefix}{key}.")
        else:
            found[f"{prefix}{key}"] = item
    return found


def nested(values: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted name -> value as the nested tables of a TOML file (``flat``'s inverse), so that
    they apply at once as a file does (a role's ``kind`` and its fields together, whatever
    their order).

    Raises:
      ConfigError: When a name continues below a value (``a = 1`` and ``a.b = 2``).
    """
    data: dict[str, Any] = {}
    for dotted, item in values.items():
        node = data
        *parents, last = dotted.split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{dotted}: {part} is a value, not a table")
        if isinstance(node.get(last), dict):
            raise ConfigError(f"{dotted} is a table, not a value")
        node[last] = item
    return data
