"""Review of a session: metrics, figures, the outputs a run leaves."""
