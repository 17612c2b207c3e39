"""The algorithms and approximators by name: one ``AlgorithmSpec`` or ``ApproximatorSpec`` each.

Everything that lists or dispatches on algorithms or approximators -- the configuration, the
CLI's choices, ``mlac bench``, ``mlac reproduce``, the report, sweeps and the reference
episode -- reads this registry.  A new algorithm is one folder (its settings, its reference
step, its fast agent; see ``mlac/agents/sac/``) and one ``register_algorithm`` line; a new
approximator is one folder and one ``register_approximator`` line.

The registry imports only the settings classes (plain dataclasses).  The fast agents and
approximators, which load numba, are named by ``"module:attribute"`` and imported on first
use, so ``import mlac.config`` stays light.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from mlac.errors import ConfigError

__all__ = [
    "AlgorithmSpec",
    "ApproximatorSpec",
    "algorithm",
    "algorithm_names",
    "approximator",
    "approximator_names",
    "approximator_of",
    "register_algorithm",
    "register_approximator",
]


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
        ``mlac.reference.episode.ReferenceStep``), plain numpy.
      greedy_learning: What learns in a greedy episode under ``greedy_learning = "code"``
        (the authors' code's rule): "all", "models" or "none".
      cost: Its per-step cost relative to SAC's (longest jobs are started first).
      colour: Its colour in figures.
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
    holds the rules that belong to the kind: ``build_arguments`` (its constructor's
    arguments for a role), ``carry_over`` (how a pendulum preset moves to another task) and
    ``resolve`` (the sizes a task implies).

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


def algorithm_names() -> tuple[str, ...]:
    """The registered algorithms, in registration order."""
    return tuple(_ALGORITHMS)


def approximator_names() -> tuple[str, ...]:
    """The registered approximator kinds, in registration order."""
    return tuple(_APPROXIMATORS)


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
    """The paper's algorithms and approximators."""
    from mlac.agents.mlac import MLACConfig
    from mlac.agents.rmac import RMACConfig
    from mlac.agents.sac import SACConfig
    from mlac.approximators.factory import LLRConfig, RBFConfig

    register_approximator(
        ApproximatorSpec(
            "rbf",
            "RBF",
            RBFConfig,
            "mlac.approximators.rbf:RBF",
            "mlac.reference.rbf:ReferenceRBF",
            line_style="--",
        )
    )
    register_approximator(
        ApproximatorSpec(
            "llr",
            "LLR",
            LLRConfig,
            "mlac.approximators.llr:LLR",
            "mlac.reference.llr:ReferenceLLR",
            line_style="-",
        )
    )
    register_algorithm(
        AlgorithmSpec(
            "sac",
            "SAC",
            SACConfig,
            ("critic", "actor"),
            "mlac.agents.sac:SAC",
            "mlac.reference.sac:sac_step",
            greedy_learning="all",
            cost=1.0,
            colour="tab:blue",
        )
    )
    register_algorithm(
        AlgorithmSpec(
            "mlac",
            "MLAC",
            MLACConfig,
            ("critic", "actor", "process"),
            "mlac.agents.mlac:MLAC",
            "mlac.reference.mlac:mlac_step",
            optional_roles=("reward",),
            greedy_learning="models",
            cost=1.3,
            colour="tab:red",
        )
    )
    register_algorithm(
        AlgorithmSpec(
            "rmac",
            "RMAC",
            RMACConfig,
            ("critic", "process", "reference"),
            "mlac.agents.rmac:RMAC",
            "mlac.reference.rmac:rmac_step",
            greedy_learning="none",
            cost=1.5,
            colour="tab:green",
        )
    )


_builtins()
