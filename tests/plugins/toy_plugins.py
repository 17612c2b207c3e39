"""Registers the toy algorithm and approximator (``MLAC_PLUGINS=toy_plugins``): one line each."""

from toy_affine.settings import AffineConfig
from toy_sign_sac.settings import SignSACConfig

from mlac import registry

registry.register_algorithm(registry.AlgorithmSpec(name="sign-sac", label="Sign-SAC", settings=SignSACConfig, roles=("critic", "actor"), agent="toy_sign_sac.agent:SignSAC", reference="toy_sign_sac.reference:SignSACReference"))  # noqa: E501  # fmt: skip
registry.register_approximator(registry.ApproximatorSpec(name="affine", label="Affine", settings=AffineConfig, fast="toy_affine.fast:Affine", reference="toy_affine.fast:Affine"))  # noqa: E501  # fmt: skip
