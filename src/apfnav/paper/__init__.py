"""The paper: its claims, checked on the runs of its two scenarios, and ``reproduce``."""
