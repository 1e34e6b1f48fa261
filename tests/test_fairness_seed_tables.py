"""Seed 000 Bézier rows (Tables 1-3) and ideal-curve energies.

The paper measures tangent angles clockwise; our headings are counter-clockwise, so its
"-60 deg at B1, +60 deg at B2" is heading +60 deg at the start and -60 deg at the end.

Independent check: every energy below is also computed by scipy.integrate.quad of the
hand-written Bernstein form of kappa^2 |x'| (not by planner code).
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from planner.curves import fairness as F
from planner.curves.bezier import cubic_between
from planner.curves.rational import circular_arc
from planner.geometry import Pose

deg = math.radians


def quad_energy(p0, h0, p1, h1, d):
    """int kappa^2 ds of the BZ curve by scipy quad on the closed-form cubic Bernstein derivatives."""
    p = np.array(
        [
            p0,
            np.add(p0, d * np.array([math.cos(h0), math.sin(h0)])),
            np.subtract(p1, d * np.array([math.cos(h1), math.sin(h1)])),
            p1,
        ],
        float,
    )

    def f(t):
        d1 = 3 * ((1 - t) ** 2 * (p[1] - p[0]) + 2 * t * (1 - t) * (p[2] - p[1]) + t**2 * (p[3] - p[2]))
        d2 = 6 * ((1 - t) * (p[2] - 2 * p[1] + p[0]) + t * (p[3] - 2 * p[2] + p[1]))
        sp = math.hypot(*d1)
        return (d1[0] * d2[1] - d1[1] * d2[0]) ** 2 / sp**5

    return quad(f, 0, 1, epsabs=0, epsrel=1e-12, limit=200)[0]


def bz_energy(p0, h0, p1, h1, d):
    return F.bending_energy(cubic_between(Pose(*p0, h0), Pose(*p1, h1), d, d))


@pytest.mark.parametrize("d, printed", [(67, 0.0241), (80, 0.0246), (120, 0.0408)])
def test_table2_bezier_row(d, printed):
    # Task 2: B1 (0, 0) at -60 deg, B2 (150, 0) at +60 deg (clockwise) -> headings +60, -60
    e = bz_energy((0, 0), deg(60), (150, 0), deg(-60), d)
    assert e == pytest.approx(quad_energy((0, 0), deg(60), (150, 0), deg(-60), d), rel=1e-10)
    assert round(e, 4) == printed


@pytest.mark.parametrize("d, printed", [(120, 0.2080), (150, 0.2092), (180, 0.2173)])
def test_table3_bezier_row(d, printed):
    # Task 3: B1 (0, 0), B2 (150, 150), both 60 deg clockwise -> headings -60, -60
    e = bz_energy((0, 0), deg(-60), (150, 150), deg(-60), d)
    assert e == pytest.approx(quad_energy((0, 0), deg(-60), (150, 150), deg(-60), d), rel=1e-10)
    assert round(e, 4) == printed


# Table 1 (Task 1: B1 (0, 0) heading +90 deg, B2 (150, 0) heading -90 deg) prints
# BZ 110, 115.5, 120 -> 0.04305, 0.04190, 0.04113 (reduced 1.02774, 1.0003, 0.9818).
# With the stated distances the energies are 0.040197, 0.039570, 0.039189 (this module and
# scipy quad agree to 1e-10; a polyline or trapezoid evaluation gives values *below* these,
# never 7 % above). The printed numbers are the BZ curves with distances D * sqrt(3)/2 =
# D * sin 60 deg (95.26, 100.03, 103.92): 0.043047, 0.041903, 0.041137, i.e. the printed
# digits within one unit of the last place (the paper's own quadrature noise is ~1e-4
# relative, cf. its reduced values). Most likely the Task 2 tangent factor sin 60 deg
# leaked into Task 1. See docs/table1_bezier.md. We therefore test the true values and,
# separately, what the printed row corresponds to -- never that the stated row matches.
TABLE1 = [(110, 0.040197, 0.04305), (115.5, 0.039570, 0.04190), (120, 0.039189, 0.04113)]


@pytest.mark.parametrize("d, ours, printed", TABLE1)
def test_table1_bezier_row_with_stated_distances(d, ours, printed):
    e = bz_energy((0, 0), deg(90), (150, 0), deg(-90), d)
    assert e == pytest.approx(quad_energy((0, 0), deg(90), (150, 0), deg(-90), d), rel=1e-10)
    assert e == pytest.approx(ours, abs=6e-7)
    assert abs(e - printed) > 1e-3  # the printed row is not these curves


@pytest.mark.parametrize("d, ours, printed", TABLE1)
def test_table1_printed_row_is_distances_times_sin60(d, ours, printed):
    e = bz_energy((0, 0), deg(90), (150, 0), deg(-90), d * math.sqrt(3) / 2)
    assert e == pytest.approx(printed, abs=1.0e-5)
    assert e / (math.pi / 75) == pytest.approx(printed / 0.041888, rel=3e-4)


def test_ideal_curves_of_tasks_1_and_2():
    # Task 1: semicircle of diameter 150, E0 = pi/75 = 0.041888 (paper: 0.041888)
    semi = [circular_arc((75, 0), 75.0, math.pi, -math.pi / 2), circular_arc((75, 0), 75.0, math.pi / 2, -math.pi / 2)]
    assert sum(F.bending_energy(a) for a in semi) == pytest.approx(math.pi / 75, rel=1e-10)
    # Task 2: arc turning -120 deg over the chord 150: R = 150/sqrt(3), L = 181.38, E = 0.02418
    r = 150 / math.sqrt(3)
    arc = [circular_arc((75, -r / 2), r, deg(150), deg(-60)), circular_arc((75, -r / 2), r, deg(90), deg(-60))]
    assert arc[0].evaluate(0.0)[0] == pytest.approx([0, 0], abs=1e-12)
    assert arc[1].evaluate(1.0)[0] == pytest.approx([150, 0], abs=1e-12)
    assert sum(F.curve_length(a) for a in arc) == pytest.approx(181.38, abs=0.005)
    assert round(sum(F.bending_energy(a) for a in arc), 5) == 0.02418
