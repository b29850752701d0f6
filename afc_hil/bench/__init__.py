"""The bench: co-simulation master, conditions, experiment files, sessions, review."""
