"""The base of every settings dataclass: each validates its own fields, naming the field."""

from __future__ import annotations

import math

from mlac.errors import ConfigError

__all__ = ["FieldError", "Settings"]


class FieldError(ConfigError):
    """A field's value is out of its range; ``field`` is its dotted name from the object it
    belongs to (``learning_rate``), prefixed on the way up (``critic.learning_rate``)."""

    def __init__(self, field: str, text: str) -> None:
        self.field, self.text = field, text
        super().__init__(f"{field} {text}")

    def within(self, prefix: str) -> FieldError:
        """The same error as seen from the object that holds this one under ``prefix``."""
        return FieldError(f"{prefix}{self.field}", self.text)


class Settings:
    """A settings dataclass that checks its fields' ranges when it is made (``__post_init__``)
    and again whenever ``check`` is called (the configuration calls it after setting fields
    from a file).  Subclasses override ``check``, calling ``super().check()`` first."""

    def __post_init__(self) -> None:
        self.check()

    def check(self) -> None:
        """Raises ``FieldError`` for a field out of its range (none here)."""

    def need(self, ok: bool, name: str, allowed: str) -> None:
        """Raises ``FieldError`` for the field ``name`` unless ``ok``."""
        if not ok:
            raise FieldError(name, f"must be {allowed}, got {getattr(self, name)!r}")

    def need_finite(self, name: str, low: float, strict: bool = False) -> None:
        """The field ``name`` must be a finite number >= ``low`` (> with ``strict``)."""
        value = getattr(self, name)
        ok = math.isfinite(value) and (value > low if strict else value >= low)
        self.need(ok, name, f"{'>' if strict else '>='} {low:g}")
