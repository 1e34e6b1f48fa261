"""Every classic family implements the ParametricCurve protocol and converts to a Curve."""

import math

import numpy as np
import pytest

from planner.curves import fairness, spline
from planner.curves.bezier import Bezier
from planner.curves.bspline import NURBS, BSpline
from planner.curves.hermite import HermiteSpline
from planner.curves.rational import RationalBezier, circular_arc
from planner.geometry import Curve, ParametricCurve

PTS = [(0, 0), (1, 2), (3, 2.5), (4, 0.5), (6, 1)]
FAMILIES = {
    "bezier": lambda: Bezier(PTS),
    "rational": lambda: RationalBezier(PTS, [1, 2, 0.5, 1.5, 1]),
    "bspline": lambda: BSpline(PTS, order=3),
    "nurbs": lambda: NURBS(PTS, [1, 2, 0.5, 1.5, 1], order=4),
    "hermite": lambda: HermiteSpline(PTS, np.ones((5, 2))),
    "spline": lambda: spline.cubic_spline(PTS),
    "closed spline": lambda: spline.cubic_spline(PTS, closed=True),
    "arc": lambda: circular_arc((0, 0), 2.0, 0.0, 1.0),
}


@pytest.mark.parametrize("name", FAMILIES)
def test_family_is_parametric_and_samples_to_a_curve(name):
    pc = FAMILIES[name]()
    assert isinstance(pc, ParametricCurve)
    lo, hi = pc.domain
    bps = pc.breakpoints
    assert bps[0] == lo and bps[-1] == hi and np.all(np.diff(bps) > 0)
    t = np.linspace(lo, hi, 7)
    assert pc.evaluate(t).shape == (7, 2) and pc.derivative(t, 3).shape == (7, 2)
    assert pc.evaluate(lo).shape == (1, 2)
    c = pc.to_curve(samples=64, label=name)
    assert isinstance(c, Curve) and c.label == name and c.source is pc
    assert c.closed == (name == "closed spline")
    np.testing.assert_allclose(c.points[[0, -1]], pc.evaluate([lo, hi]), atol=1e-12)
    # the exact energy does not depend on the sampling
    assert fairness.bending_energy(c) == pytest.approx(fairness.bending_energy(pc), rel=1e-12)
    assert math.isfinite(fairness.curvature_variation(pc))
