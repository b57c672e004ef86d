"""Benchmarks of graspcore (not installed; run from the repository checkout)."""
