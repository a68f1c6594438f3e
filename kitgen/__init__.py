"""Deterministic generators of reconstructed and synthetic teardown kits."""
