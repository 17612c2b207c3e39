"""Agents: SAC, MLAC and RMAC."""
