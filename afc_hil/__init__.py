"""afc-hil: a test bench for adaptive fuzzy control (controller side and bench)."""

__version__ = "0.1.0"
