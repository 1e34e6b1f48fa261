"""The wireplan version (``planner.__version__``), importable from any layer: a batch's content
hashes and its workers' check read it."""

from __future__ import annotations

__version__ = "0.1.0"
