"""Monte Carlo campaigns: the campaign file, the runner, the summary."""
