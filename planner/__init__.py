"""wireplan planner: the computation (curves, solvers, motion, the jobs) and, at its top, the
run orchestration (:mod:`planner.run`) and the command line (:mod:`planner.cli`).

The sub-packages choose their public names: :mod:`planner.gnb`, :mod:`planner.cbs`,
:mod:`planner.curves`, :mod:`planner.rod`, :mod:`planner.motion`, :mod:`planner.jobs`. The
layers and the direction of imports are in ``docs/architecture.md``.
"""

from __future__ import annotations

from types import ModuleType

from planner.version import __version__ as __version__


def __getattr__(name: str) -> ModuleType:
    """``from planner import fairness``: the fairness metrics live in :mod:`planner.curves.fairness`
    (imported on first use, so that ``import planner`` stays light)."""
    if name == "fairness":
        from planner.curves import fairness

        return fairness
    raise AttributeError(f"module 'planner' has no attribute {name!r}")
