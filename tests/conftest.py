"""Test configuration: headless plotting."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
