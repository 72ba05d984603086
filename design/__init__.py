"""Evaluators, criteria and optimisers for suspension design."""

__version__ = "0.1.0"
"""The project's version, the one source of the package metadata's (``pyproject.toml``
reads it)."""
