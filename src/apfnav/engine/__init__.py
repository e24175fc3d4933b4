"""The engine: :func:`simulate` for one scenario, packing and :func:`simulate_batch` for many."""
