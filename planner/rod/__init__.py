"""The planar Kirchhoff rod in base-costate coordinates (Bretl & McCarthy): every equilibrium of a
wire held at its base is one costate ``a = (a1, a2, a3)``; integrating from the base gives the
shape and the end pose. The wire job plans in this chart between stable equilibria.

Public: :func:`integrate` (shapes for costates), :func:`costates_from_shape` (the chart of a
known shape) and :class:`RodShapes`.
"""

from planner.rod._costate_chart import DEFAULT_STEPS, RodShapes, costates_from_shape, integrate

__all__ = ["DEFAULT_STEPS", "RodShapes", "costates_from_shape", "integrate"]
