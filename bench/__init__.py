"""Benchmarks: each module runs as ``python -m bench.NAME`` and prints figures with ratios to targets."""
