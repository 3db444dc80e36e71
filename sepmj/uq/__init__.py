"""Dispersions, statistics, FOSM, Monte Carlo campaigns and sweeps (never draws)."""
