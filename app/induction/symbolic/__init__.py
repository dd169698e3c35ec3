"""Symbolic backends of the six modules: no network, deterministic for a seed."""
