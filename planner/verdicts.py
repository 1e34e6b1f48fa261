"""The stability verdict on a margin and its error estimate: one rule for every solver that
reports one (:mod:`planner.gnb`, :mod:`planner.rod3d`).

A margin (the smallest Rayleigh quotient of the second variation, dimensionless, > 0 for a
stable equilibrium) is *verified stable* when it exceeds its discretisation error estimate by
:data:`STABILITY_THRESHOLD`, *unstable* when it is below minus its error by as much, and *not
verified stable* in between: a margin within its error of zero decides nothing.
"""

from __future__ import annotations

#: Margin − error must exceed this for "stable"; margin + error be below its negative for "unstable".
STABILITY_THRESHOLD = 1e-6


def is_stable(margin: float, error: float) -> bool:
    """Verified stable: the margin above its error estimate by more than the threshold."""
    return bool(margin - error > STABILITY_THRESHOLD)


def verdict(stable: bool | None, margin: float, error: float) -> str:
    """``"stable"``, ``"unstable"``, ``"not verified stable"``, or ``"not checked"`` when
    ``stable`` is None (no margin was computed)."""
    if stable is None:
        return "not checked"
    if stable:
        return "stable"
    if margin + error < -STABILITY_THRESHOLD:
        return "unstable"
    return "not verified stable"


def report(stable: bool | None, margin: float, error: float) -> str:
    """The verdict with the margin and its error, e.g. ``"not verified stable: margin 0.0123 ± 2.3"``."""
    if stable is None:
        return "stability not checked"
    return f"{verdict(stable, margin, error)}: margin {margin:.4g} ± {error:.2g}"
