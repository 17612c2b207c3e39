"""Offscreen rendering of learned policies and recorded trajectories."""
