"""A search space of ``mlac tune``: dotted configuration fields and the values each may take,
read from TOML, checked against the configuration schema, and handed to Optuna as
distributions.

The space file names fields by their dotted names (quoted, or as nested tables)::

    "critic.learning_rate" = { low = 0.05, high = 1.0, log = true }
    "critic.memory_size" = { low = 500, high = 20000, log = true, int = true }
    "critic.distance_weights" = { each = { low = 0.01, high = 1.0, log = true } }
    "agent.exploration.kind" = ["white", "colored"]

- ``{ low, high }``: a number in [low, high]; ``log = true`` samples it on a log scale,
  ``int = true`` makes it an integer, ``step`` a grid of that spacing;
- ``[a, b, ...]``: one of these values (numbers, strings or true/false);
- ``{ each = {...} }``: a list field (a role's ``distance_weights``, say), each of its
  components drawn on its own from the inner range (as many as the field has in the
  starting configuration);
- ``{ each = [c0, c1, ...] }``: a list field component by component, one entry per
  component: a range or list of choices drawn for it, or a number that holds it fixed
  (``[{ low = 0.01, high = 1.0, log = true }, 1.0, ...]`` searches the other components'
  weights relative to the second's, which the nearest-neighbour distance only needs);
- ``{ like = "other.field" }``: the field takes the value drawn for another field of the
  space (the actor's ``distance_weights`` like the critic's, say): one parameter, not two.

Every field must exist in the starting configuration and every value the space can give
must be one the field allows: both ends of a range, and every choice, are set on the
starting configuration and checked before anything runs (``load``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mlac import config as cfg
from mlac import toml
from mlac.config import ConfigError, ExperimentConfig

#: The keys of a range (``each`` makes a list field's components ranges of their own,
#: ``like`` ties a field to another's value).
RANGE_KEYS = frozenset({"low", "high", "log", "int", "step"})
SPECIAL_KEYS = frozenset({"each", "like"})


class SpaceError(ValueError):
    """A malformed search space, or one naming a field or value the configuration does not
    allow."""


@dataclass(frozen=True)
class Range:
    """Numbers in [low, high], on a log scale if ``log``, integers if ``integer``."""

    low: float
    high: float
    log: bool = False
    integer: bool = False
    step: float | None = None

    def distribution(self):
        import optuna

        if self.integer:
            return optuna.distributions.IntDistribution(
                int(self.low), int(self.high), log=self.log, step=int(self.step or 1)
            )
        return optuna.distributions.FloatDistribution(
            self.low, self.high, log=self.log, step=self.step
        )

    def ends(self) -> tuple[Any, Any]:
        cast = int if self.integer else float
        return cast(self.low), cast(self.high)

    def holds(self, value: Any) -> bool:
        return (
            isinstance(value, int | float)
            and not isinstance(value, bool)
            and self.low <= value <= self.high
        )

    def to_json(self) -> dict:
        return {"low": self.low, "high": self.high, "log": self.log, "int": self.integer,
                "step": self.step}  # fmt: skip


@dataclass(frozen=True)
class Choice:
    """One of ``values``."""

    values: tuple[Any, ...]

    def distribution(self):
        import optuna

        return optuna.distributions.CategoricalDistribution(self.values)

    def ends(self) -> tuple[Any, ...]:
        return self.values

    def holds(self, value: Any) -> bool:
        return any(type(value) is type(v) and value == v for v in self.values)

    def to_json(self) -> dict:
        return {"choices": list(self.values)}


#: A component of a list field drawn component by component: a domain, or a fixed number.
Component = Range | Choice | float


@dataclass(frozen=True)
class Parameter:
    """One field of the space.

    Attributes:
      field: Its dotted name.
      domain: Its values (``Range`` or ``Choice``); for a list field drawn component by
        component, one ``Component`` per list entry; ``None`` for a tie (``like``).
      count: For a list field drawn component by component (``each``): its length; else 0.
      like: For a tie: the field whose value this one takes.
    """

    field: str
    domain: Range | Choice | tuple[Component, ...] | None
    count: int = 0
    like: str | None = None

    @property
    def components(self) -> tuple[Component, ...]:
        """A list field's components, one domain or fixed number each."""
        if isinstance(self.domain, tuple):
            return self.domain
        return (self.domain,) * self.count

    @property
    def names(self) -> tuple[str, ...]:
        """The names of its Optuna parameters: the field, or ``field[i]`` per drawn
        component; none for a tie."""
        if self.like:
            return ()
        if not self.count:
            return (self.field,)
        return tuple(f"{self.field}[{i}]" for i, c in enumerate(self.components)
                     if not isinstance(c, float))  # fmt: skip

    def domains(self) -> dict[str, Range | Choice]:
        """Optuna parameter name -> its domain."""
        if not self.count:
            return dict.fromkeys(self.names, self.domain)
        drawn = [c for c in self.components if not isinstance(c, float)]
        return dict(zip(self.names, drawn, strict=True))

    def value(self, params: Mapping[str, Any]) -> Any:
        """The field's value from a trial's Optuna parameters (not for a tie)."""
        if not self.count:
            return _plain(params[self.field])
        return [c if isinstance(c, float) else _plain(params[f"{self.field}[{i}]"])
                for i, c in enumerate(self.components)]  # fmt: skip

    def to_json(self) -> dict:
        if self.like:
            return {"field": self.field, "like": self.like}
        if isinstance(self.domain, tuple):
            each = [c if isinstance(c, float) else c.to_json() for c in self.domain]
            return {"field": self.field, "count": self.count, "each": each}
        return {"field": self.field, "count": self.count, **self.domain.to_json()}


@dataclass(frozen=True)
class Space:
    """A search space: its parameters, in the file's order."""

    parameters: tuple[Parameter, ...]

    def distributions(self) -> dict[str, Any]:
        """Optuna parameter name -> distribution (for ``Study.ask``)."""
        return {n: d.distribution() for p in self.parameters for n, d in p.domains().items()}

    def values(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """A trial's Optuna parameters as dotted field name -> value (a list field's
        components gathered into one list, a tie given its field's value)."""
        found = {p.field: p.value(params) for p in self.parameters if not p.like}
        for p in self.parameters:
            if p.like:
                found[p.field] = found[p.like]
        return found

    def params_of(self, config: ExperimentConfig) -> dict[str, Any]:
        """The Optuna parameters of ``config``'s values that lie in the space (to enqueue
        the starting configuration as a trial); the others are left out."""
        found: dict[str, Any] = {}
        for p in self.parameters:
            if p.like:
                continue
            value = cfg.get_field(config, p.field)
            items = list(value) if p.count else [value]
            domains = p.components if p.count else (p.domain,)
            pairs = list(zip(items, domains, strict=True))
            if any(isinstance(d, float) and d != item for item, d in pairs):
                continue  # a component held at another value: the field is not in the space
            for i, (item, domain) in enumerate(pairs):
                name = f"{p.field}[{i}]" if p.count else p.field
                if not isinstance(domain, float) and domain.holds(item):
                    found[name] = item
        return found

    def to_json(self) -> list:
        return [p.to_json() for p in self.parameters]

    def identity(self) -> str:
        return json.dumps(self.to_json(), sort_keys=True)

    @classmethod
    def from_json(cls, entries: list) -> Space:
        """The space of ``to_json``'s list (as a tuning's manifest stores it)."""

        def domain(d: Mapping[str, Any]) -> Range | Choice:
            if "choices" in d:
                return Choice(tuple(d["choices"]))
            return Range(d["low"], d["high"], d["log"], d["int"], d["step"])

        parameters = []
        for e in entries:
            if "like" in e:
                parameters.append(Parameter(e["field"], None, like=e["like"]))
            elif "each" in e:
                each = tuple(c if isinstance(c, float) else domain(c) for c in e["each"])
                parameters.append(Parameter(e["field"], each, e["count"]))
            else:
                parameters.append(Parameter(e["field"], domain(e), e["count"]))
        return cls(tuple(parameters))


def _plain(value: Any) -> Any:
    """Optuna's numpy scalars as Python numbers (TOML and JSON take those)."""
    return value.item() if hasattr(value, "item") else value


def load(path: str | Path, base: ExperimentConfig) -> Space:
    """Reads a space file and checks it against ``base``, the starting configuration.

    Raises:
      SpaceError: For an unreadable or malformed file, an unknown field, a malformed range
        or choice, or a value the field does not allow (naming the field and the value).
    """
    path = Path(path)
    try:
        data = toml.read(path, "space file")
    except ConfigError as e:
        raise SpaceError(str(e)) from None
    names = cfg.field_names(base)
    entries = _entries(data, "", set(names))
    if not entries:
        raise SpaceError(f"space file {path}: names no field (e.g. \"critic.lam\" = "
                         f"{{ low = 0.5, high = 0.99 }})")  # fmt: skip
    parameters = []
    for field, spec in entries.items():
        if field not in names:
            table = field.rpartition(".")[0]
            near = [n for n in names if n.rpartition(".")[0] == table] or names
            raise SpaceError(
                f"space file {path}: unknown field {field!r} of {base.algo.upper()}; the "
                f"fields {'of ' + table if table and near is not names else 'are'}: "
                f"{', '.join(near)}"
            )
        parameters.append(_parameter(path, field, spec, base))
    _check_fills(path, list(entries))
    _check_ties(path, parameters, base)
    return Space(tuple(parameters))


#: Fields read only while resolving a configuration, to fill another where it is empty (a
#: carried-over task's distance weights): a space drawing both draws the first for nothing.
FILLS = {"translation_weight": "distance_weights"}


def _check_fills(path: Path, fields: list[str]) -> None:
    """Refuses a field the space makes inert by also drawing the field it fills."""
    for field in fields:
        role, _, name = field.rpartition(".")
        filled = f"{role}.{FILLS[name]}" if name in FILLS else None
        if filled in fields:
            raise SpaceError(
                f"space file {path}: {field!r} only fills {filled} where it is empty, and "
                f"the space draws {filled!r} too, so drawing {field!r} changes nothing; "
                f"draw one of them"
            )


def _check_ties(path: Path, parameters: list[Parameter], base: ExperimentConfig) -> None:
    """Each ``like`` names a drawn field of the space whose values its own field allows."""
    drawn = {p.field: p for p in parameters if not p.like}
    for p in parameters:
        if not p.like:
            continue
        where = f"space file {path}: {p.field!r}"
        if p.like not in drawn:
            raise SpaceError(
                f"{where}: like = {p.like!r} must name another field the space draws; it "
                f"draws: {', '.join(drawn) or 'none'}"
            )
        other = drawn[p.like]
        mine, theirs = cfg.get_field(base, p.field), cfg.get_field(base, p.like)
        if _shape(mine) != _shape(theirs):
            raise SpaceError(
                f"{where}: like = {p.like!r} ties fields of one shape, and "
                f"{p.field!r} is {mine!r}, {p.like!r} is {theirs!r}"
            )
        for value in _ends(other):
            try:
                cfg.set_field(base, p.field, value)
            except ConfigError as e:
                raise SpaceError(f"{where}: the value {value!r} is not allowed ({e})") from None


def _entries(data: Mapping[str, Any], prefix: str, names: set[str]) -> dict[str, Any]:
    """Dotted field name -> its spec: a key (or a path of nested tables) that names a field
    of the configuration, or holds a table of range keys, holds a spec; any other table is
    a level of dotted names."""
    found: dict[str, Any] = {}
    for key, item in data.items():
        name = f"{prefix}{key}"
        spec = isinstance(item, Mapping) and set(item) <= RANGE_KEYS | SPECIAL_KEYS
        if name not in names and isinstance(item, Mapping) and item and not spec:
            found |= _entries(item, f"{name}.", names)
        else:
            found[name] = item
    return found


def _shape(value: Any) -> int | None:
    """A list field's length; ``None`` for a single value."""
    return len(value) if isinstance(value, tuple) else None


def _parameter(path: Path, field: str, spec: Any, base: ExperimentConfig) -> Parameter:
    where = f"space file {path}: {field!r}"
    current = cfg.get_field(base, field)
    if isinstance(spec, Mapping) and "like" in spec:
        if set(spec) != {"like"} or not isinstance(spec["like"], str):
            raise SpaceError(f'{where}: a tie is {{ like = "other.field" }} alone, got {spec}')
        if spec["like"] == field:
            raise SpaceError(f"{where}: like = {field!r} ties the field to itself")
        return Parameter(field, None, like=spec["like"])
    if isinstance(spec, Mapping) and "each" in spec:
        if set(spec) != {"each"}:
            raise SpaceError(f"{where}: an 'each' table takes nothing beside it, got {spec}")
        if not isinstance(current, tuple) or not current:
            raise SpaceError(
                f"{where}: 'each' draws the components of a list field, and this field is "
                f"{current!r}"
            )
        if isinstance(spec["each"], list):
            parameter = Parameter(field, _components(where, spec["each"], current),
                                  len(current))  # fmt: skip
        else:
            parameter = Parameter(field, _domain(where, spec["each"]), len(current))
    else:
        parameter = Parameter(field, _domain(where, spec))
    for value in _ends(parameter):
        try:
            cfg.set_field(base, field, value)
        except ConfigError as e:
            raise SpaceError(f"{where}: the value {value!r} is not allowed ({e})") from None
    return parameter


def _components(where: str, entries: list, current: tuple) -> tuple[Component, ...]:
    """The components of ``{ each = [...] }``: one per entry of the field."""
    if len(entries) != len(current):
        raise SpaceError(
            f"{where}: 'each' lists {len(entries)} component(s), and the field has "
            f"{len(current)} ({list(current)})"
        )
    found: list[Component] = []
    for i, entry in enumerate(entries):
        if isinstance(entry, int | float) and not isinstance(entry, bool):
            found.append(float(entry))
        else:
            found.append(_domain(f"{where}[{i}]", entry))
    if all(isinstance(c, float) for c in found):
        raise SpaceError(f"{where}: 'each' fixes every component; draw at least one")
    return tuple(found)


def _ends(parameter: Parameter) -> list[Any]:
    """The values to check a parameter by: each end of its domain (a list field's
    components all at their first ends, then all at their last)."""
    if not parameter.count:
        return list(parameter.domain.ends())
    ends = [c.ends() if not isinstance(c, float) else (c,) for c in parameter.components]
    width = max(len(e) for e in ends)
    return [[e[min(k, len(e) - 1)] for e in ends] for k in range(width)]


def _domain(where: str, spec: Any) -> Range | Choice:
    if isinstance(spec, list):
        if not spec:
            raise SpaceError(f"{where}: a list of choices must not be empty")
        if len({json.dumps(v) for v in spec}) != len(spec):
            raise SpaceError(f"{where}: the choices {spec} repeat a value")
        if not all(isinstance(v, bool | int | float | str) for v in spec):
            raise SpaceError(f"{where}: choices must be numbers, strings or true/false: {spec}")
        return Choice(tuple(spec))
    if not isinstance(spec, Mapping):
        raise SpaceError(
            f"{where}: must be a range {{ low = A, high = B }} (optionally log, int, step), "
            f"a list of choices, or {{ each = {{ low = A, high = B }} }}; got {spec!r}"
        )
    unknown = set(spec) - RANGE_KEYS
    if unknown:
        raise SpaceError(
            f"{where}: unknown key(s) {', '.join(sorted(unknown))}; a range takes "
            f"{', '.join(sorted(RANGE_KEYS))}"
        )
    if "low" not in spec or "high" not in spec:
        raise SpaceError(f"{where}: a range needs both low and high, got {dict(spec)}")
    low, high = spec["low"], spec["high"]
    log, integer, step = spec.get("log", False), spec.get("int", False), spec.get("step")
    for name, value in (("low", low), ("high", high), ("step", step)):
        if value is None and name == "step":
            continue
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise SpaceError(f"{where}: {name} must be a finite number, got {value!r}")
    if not isinstance(log, bool) or not isinstance(integer, bool):
        raise SpaceError(f"{where}: log and int must be true or false")
    if not low < high:
        raise SpaceError(f"{where}: low must be below high, got low = {low}, high = {high}")
    if log and low <= 0:
        raise SpaceError(f"{where}: a log range needs low > 0, got {low}")
    if log and step is not None:
        raise SpaceError(f"{where}: a log range takes no step")
    if step is not None and step <= 0:
        raise SpaceError(f"{where}: step must be > 0, got {step}")
    if integer and not (float(low).is_integer() and float(high).is_integer()):
        raise SpaceError(f"{where}: an int range needs whole ends, got {low}, {high}")
    return Range(float(low), float(high), log, integer, None if step is None else float(step))
