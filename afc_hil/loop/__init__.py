"""The tick: the master, scenario events, references, seeds."""
