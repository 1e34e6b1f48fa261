"""Corotational beam spline (CBS): fair curves through points by the transfer-matrix method.

Public: :func:`solve` and :class:`CBSResult` (a :class:`planner.geometry.Curve`). Private: the
transfer-matrix step (``_tmm``), the initial placement of the imaginary points
(``_initial_placement``) and the exact piecewise-clothoid limit (``_clothoid``); the method is
described in ``docs/cbs.md``.
"""

from planner.cbs._solve import MAX_POINTS, CBSResult, solve

__all__ = ["MAX_POINTS", "CBSResult", "solve"]
