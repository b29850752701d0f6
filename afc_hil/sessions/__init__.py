"""MCAP sessions: the recorded data, its encoding, writing and reading."""
