"""The papers' reproduction: claims, sweeps, the report."""
