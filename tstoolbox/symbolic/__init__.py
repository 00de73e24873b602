"""Symbolic front end (work in progress)."""
