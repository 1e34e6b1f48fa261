"""Shared pytest setup: headless plotting and a modest hypothesis profile for a 2-core machine."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

from hypothesis import settings  # noqa: E402

settings.register_profile("wireplan", max_examples=40, deadline=None)
settings.load_profile("wireplan")
