"""The algorithms and approximators by name: one ``AlgorithmSpec`` or ``ApproximatorSpec`` each.

Everything that lists or dispatches on algorithms or approximators -- the configuration, the
CLI's choices, ``mlac bench``, ``mlac reproduce``, the report, sweeps and the reference
episode -- reads this registry.  A new algorithm is one folder (its settings, its reference
step, its fast agent; see ``mlac/agents/sac/``) and one ``register_algorithm`` line; a new
approximator is one folder and one ``register_approximator`` line.

A mixed approximator (the paper's Section VI: "RBFs for the actor and critic and LLR for the
process model") is named ``"A+B"``: approximator kind ``A`` for the critic and the actor (or
the reference model), ``B`` for the process model, each with its own settings
(``mix_names``, ``mix_parts``).

Plug-ins outside the package register themselves in every process that imports the registry
(Dask workers included): the modules named in the environment variable ``MLAC_PLUGINS``
(comma-separated) are imported, and the callables of the entry-point group ``mlac.plugins``
of installed packages are called, after the built-ins.

The registry imports only the settings classes (plain dataclasses).  The fast agents and
approximators, which load numba, are named by ``"module:attribute"`` and imported on first
use, so ``import mlac.config`` stays light.
"""

from __future__ import annotations

import contextlib
import importlib
import os
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from mlac.errors import ConfigError

__all__ = [
    "COST_UNIT",
    "DEFAULT_ALGORITHM",
    "DEFAULT_APPROXIMATOR",
    "AlgorithmSpec",
    "ApproximatorSpec",
    "algorithm",
    "algorithm_names",
    "approx_label",
    "approx_names",
    "approximator",
    "approximator_names",
    "approximator_of",
    "mix_names",
    "mix_parts",
    "register_algorithm",
    "register_approximator",
    "restored",
]


#: The separator of a mixed approximator's name: "rbf+llr".
MIX = "+"

#: The algorithm and approximator of a configuration that names none (the paper's best pair).
DEFAULT_ALGORITHM = "mlac"
DEFAULT_APPROXIMATOR = "llr"
#: The algorithm whose per-step cost ``AlgorithmSpec.cost`` is relative to.
COST_UNIT = "sac"


def load(path: str) -> Any:
    """The attribute named by ``"package.module:attribute"``, imported on first use."""
    module, _, attribute = path.partition(":")
    return getattr(importlib.import_module(module), attribute)


@dataclass(frozen=True)
class AlgorithmSpec:
    """One algorithm: what the rest of the package needs to know of it.

    Attributes:
      name: Its name in configurations and on the command line ("mlac").
      label: Its name in text and figures ("MLAC").
      settings: Its settings class, a subclass of ``mlac.agents.settings.AgentConfig``.
      roles: The approximators it has, in order (the critic first).
      optional_roles: Approximators it may have besides (MLAC's learned reward model).
      agent: ``"module:Class"`` of its fast agent (a ``mlac.agents.base.Agent``).
      reference: ``"module:Class"`` of its reference step (a
        ``mlac.reference.common.ReferenceStep``), plain numpy.
      greedy_learning: What learns in a greedy episode under ``greedy_learning = "code"``
        (the authors' code's rule): "all", "models" or "none" (the switching agent applies
        its acting algorithm's: RMAC's before the switch, this one, MLAC's, after).
      cost: Its per-step cost relative to ``COST_UNIT``'s, SAC's (a study starts its
        costliest jobs first; ``mlac bench`` prints the measured ratio beside it).
      colour: Its colour in figures.
      preset: ``"module:function"`` of its presets, ``(approx, tuning) -> ExperimentConfig``,
        for an algorithm Table I has no row for but whose presets come from its rows (the
        switching agent); empty: Table I's row, else the settings' defaults
        (``mlac.config.preset``).
    """

    name: str
    label: str
    settings: type
    roles: tuple[str, ...]
    agent: str
    reference: str
    optional_roles: tuple[str, ...] = ()
    greedy_learning: str = "all"
    cost: float = 1.0
    colour: str = "tab:gray"
    preset: str = ""

    @property
    def all_roles(self) -> tuple[str, ...]:
        """Its roles, then its optional roles."""
        return self.roles + self.optional_roles

    def agent_class(self) -> type:
        """The fast agent's class (imports it: numba and the kernels load here)."""
        return load(self.agent)

    def reference_class(self) -> type:
        """The reference step's class (plain numpy)."""
        return load(self.reference)


@dataclass(frozen=True)
class ApproximatorSpec:
    """One kind of function approximator.

    The settings class (a subclass of ``mlac.approximators.settings.ApproximatorConfig``)
    holds the rules that belong to the kind: ``build`` (an instance for a role),
    ``carry_over`` (how a pendulum preset moves to another task), ``resolve`` (the sizes a
    task implies) and ``as_reward_model``.

    Attributes:
      name: Its ``kind`` in configurations and on the command line ("llr").
      label: Its name in text and figures ("LLR").
      settings: Its settings class.
      fast: ``"module:Class"`` of the fast implementation (a
        ``mlac.approximators.base.Approximator``).
      reference: ``"module:Class"`` of the plain-numpy reference implementation.
      line_style: Its line style in figures.
    """

    name: str
    label: str
    settings: type
    fast: str
    reference: str
    line_style: str = "-"

    def fast_class(self) -> type:
        """The fast implementation's class (imports it)."""
        return load(self.fast)

    def reference_class(self) -> type:
        """The reference implementation's class."""
        return load(self.reference)


_ALGORITHMS: dict[str, AlgorithmSpec] = {}
_APPROXIMATORS: dict[str, ApproximatorSpec] = {}


def register_algorithm(spec: AlgorithmSpec) -> AlgorithmSpec:
    """Adds (or replaces) an algorithm; returns its spec."""
    _ALGORITHMS[spec.name] = spec
    return spec


def register_approximator(spec: ApproximatorSpec) -> ApproximatorSpec:
    """Adds (or replaces) an approximator kind; returns its spec."""
    _APPROXIMATORS[spec.name] = spec
    return spec


@contextlib.contextmanager
def restored() -> Iterator[None]:
    """Restores the registry as it is now when the block ends: for tests and scripts that
    register (or replace) algorithms and approximators for a while."""
    algorithms, approximators = dict(_ALGORITHMS), dict(_APPROXIMATORS)
    try:
        yield
    finally:
        _ALGORITHMS.clear()
        _ALGORITHMS.update(algorithms)
        _APPROXIMATORS.clear()
        _APPROXIMATORS.update(approximators)


def algorithm_names() -> tuple[str, ...]:
    """The registered algorithms, in registration order."""
    return tuple(_ALGORITHMS)


def approximator_names() -> tuple[str, ...]:
    """The registered approximator kinds, in registration order."""
    return tuple(_APPROXIMATORS)


def mix_names() -> tuple[str, ...]:
    """The mixed approximators: ``"A+B"`` for every ordered pair of distinct registered
    kinds (``rbf+llr``, ``llr+rbf``)."""
    names = approximator_names()
    return tuple(f"{a}{MIX}{b}" for a in names for b in names if a != b)


def approx_names() -> tuple[str, ...]:
    """What ``--approx`` takes: the registered kinds, then the mixed approximators."""
    return approximator_names() + mix_names()


def mix_parts(approx: str) -> tuple[str, str]:
    """(kind of the critic and the actor or reference model, kind of the process model) of
    an approximator name: ``("rbf", "llr")`` for ``"rbf+llr"``, ``("llr", "llr")`` for
    ``"llr"``.

    Raises:
      ConfigError: For a name that is neither a registered kind nor a mix of two.
    """
    if approx in _APPROXIMATORS:
        return approx, approx
    if approx in mix_names():
        first, second = approx.split(MIX)
        return first, second
    raise ConfigError(f"unknown approximator {approx!r}; allowed: {', '.join(approx_names())}")


def approx_label(approx: str) -> str:
    """E.g. "LLR", or "RBF+LLR" for a mix: the registry's labels."""
    first, second = mix_parts(approx)
    if first == second:
        return approximator(first).label
    return f"{approximator(first).label}{MIX}{approximator(second).label}"


def algorithm(name: str) -> AlgorithmSpec:
    """The spec of the algorithm ``name``.

    Raises:
      ConfigError: For an unknown name, naming the known ones.
    """
    return _lookup(_ALGORITHMS, "algo", name)


def approximator(name: str) -> ApproximatorSpec:
    """The spec of the approximator kind ``name``.

    Raises:
      ConfigError: For an unknown kind, naming the known ones.
    """
    return _lookup(_APPROXIMATORS, "approximator kind", name)


def approximator_of(settings: object) -> ApproximatorSpec:
    """The spec whose settings class ``settings`` is an instance of."""
    for spec in _APPROXIMATORS.values():
        if type(settings) is spec.settings:
            return spec
    raise ConfigError(f"{type(settings).__name__} is not a registered approximator's settings")


def _lookup(table: dict, what: str, name: str):
    try:
        return table[name]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown {what} {name!r}; allowed: {', '.join(table)}") from None


def _builtins() -> None:
    """The paper's algorithms and approximators: one registration each."""
    from mlac.agents.mlac.settings import MLACConfig
    from mlac.agents.rmac.settings import RMACConfig
    from mlac.agents.sac.settings import SACConfig
    from mlac.agents.switch.settings import SwitchConfig
    from mlac.approximators.llr.settings import LLRConfig
    from mlac.approximators.rbf.settings import RBFConfig

    register_approximator(ApproximatorSpec(
        name="rbf", label="RBF", settings=RBFConfig, line_style="--",
        fast="mlac.approximators.rbf.fast:RBF",
        reference="mlac.approximators.rbf.reference:ReferenceRBF",
    ))  # fmt: skip
    register_approximator(ApproximatorSpec(
        name="llr", label="LLR", settings=LLRConfig, line_style="-",
        fast="mlac.approximators.llr.fast:LLR",
        reference="mlac.approximators.llr.reference:ReferenceLLR",
    ))  # fmt: skip
    register_algorithm(AlgorithmSpec(
        name="sac", label="SAC", settings=SACConfig, roles=("critic", "actor"),
        agent="mlac.agents.sac.agent:SAC", reference="mlac.agents.sac.reference:SACReference",
        greedy_learning="all", cost=1.0, colour="tab:blue",
    ))  # fmt: skip
    register_algorithm(AlgorithmSpec(
        name="mlac", label="MLAC", settings=MLACConfig, roles=("critic", "actor", "process"),
        optional_roles=("reward",), agent="mlac.agents.mlac.agent:MLAC",
        reference="mlac.agents.mlac.reference:MLACReference",
        greedy_learning="models", cost=1.3, colour="tab:red",
    ))  # fmt: skip
    register_algorithm(AlgorithmSpec(
        name="rmac", label="RMAC", settings=RMACConfig, roles=("critic", "process", "reference"),
        agent="mlac.agents.rmac.agent:RMAC", reference="mlac.agents.rmac.reference:RMACReference",
        greedy_learning="none", cost=1.5, colour="tab:green",
    ))  # fmt: skip
    register_algorithm(AlgorithmSpec(
        name="switch", label="RMAC→MLAC", settings=SwitchConfig,
        roles=("critic", "actor", "process", "reference"), optional_roles=("reward",),
        agent="mlac.agents.switch.agent:Switch",
        reference="mlac.agents.switch.reference:SwitchReference",
        greedy_learning="models", cost=1.5, colour="tab:purple",
        preset="mlac.agents.switch.presets:preset",
    ))  # fmt: skip


#: The entry-point group of installed plug-ins: each names a callable that registers.
PLUGIN_GROUP = "mlac.plugins"
#: The environment variable naming plug-in modules to import (comma-separated).
PLUGIN_VARIABLE = "MLAC_PLUGINS"


def _plugins() -> None:
    """Imports the modules of ``MLAC_PLUGINS`` and calls the ``mlac.plugins`` entry points."""
    from importlib import metadata

    for module in filter(None, (m.strip() for m in os.environ.get(PLUGIN_VARIABLE, "").split(","))):
        importlib.import_module(module)
    for entry in metadata.entry_points(group=PLUGIN_GROUP):
        entry.load()()


_builtins()
_plugins()
