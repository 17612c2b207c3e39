"""Affine, a toy approximator: y = W (x, 1), learned by gradient steps with traces."""
