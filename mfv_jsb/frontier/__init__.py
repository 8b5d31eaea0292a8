"""Feasibility frontier: the tightest envelope a controller holds, and the oracle beside it (docs/frontier.md)."""
