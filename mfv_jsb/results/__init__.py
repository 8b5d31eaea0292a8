"""What a run leaves: metrics, files, figures."""
