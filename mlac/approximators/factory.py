"""The factory that builds a role's approximator from its settings, fast or reference."""

from __future__ import annotations

from typing import Literal

from mlac import registry
from mlac.approximators.base import Approximator
from mlac.approximators.settings import ApproximatorConfig, Shape
from mlac.errors import ConfigError

__all__ = ["make_approximator"]


def make_approximator(
    config: ApproximatorConfig,
    shape: Shape,
    implementation: Literal["fast", "reference"] = "fast",
) -> Approximator:
    """The approximator of ``config``'s kind for one role (critic, actor, process, ...).

    Args:
      config: Its settings (the kind's settings class, e.g. ``LLRConfig``).
      shape: What the role asks of it: inputs, angles, outputs, bounds, discount.
      implementation: "fast" (the compiled class) or "reference" (plain numpy, the
        specification the fast one is tested against); both from the kind's
        ``mlac.registry.ApproximatorSpec``.

    Raises:
      ConfigError: When the configuration does not fit the role's dimensions.
    """
    spec = registry.approximator_of(config)
    cls = spec.fast_class() if implementation == "fast" else spec.reference_class()
    try:
        return config.build(cls, shape)
    except ConfigError:
        raise
    except ValueError as e:
        raise ConfigError(f"{shape.name}: {e}") from None
