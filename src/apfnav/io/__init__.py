"""File plumbing: atomic writes and output-path checks. Imports the standard library only."""
