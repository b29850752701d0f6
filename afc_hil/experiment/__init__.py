"""Experiment files: loading, schema, conditions, user models, and running one."""
