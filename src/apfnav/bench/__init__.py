"""Benchmark suites and literature baselines (success, safety and speed of the methods)."""
