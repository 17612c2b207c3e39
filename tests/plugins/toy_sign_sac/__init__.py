"""Sign-SAC, a toy algorithm: SAC whose actor moves along sign(delta) Delta u."""
