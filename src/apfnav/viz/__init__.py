"""Pictures: figures of runs. matplotlib is imported inside the functions that draw."""
