"""Fairness metrics: closed forms, quadrature rules, invariances, stiffness functional, bad input."""

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from planner.curves import fairness as F
from planner.curves.bezier import Bezier, cubic_between
from planner.curves.bspline import NURBS
from planner.curves.hermite import HermiteSpline
from planner.curves.rational import circular_arc
from planner.errors import ConvergenceError
from planner.geometry import Curve, Pose

W = math.sqrt(0.5)


def nurbs_circle(r, cx=0.0, cy=0.0):
    pts = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    return NURBS(r * pts + [cx, cy], [1, W, 1, W, 1, W, 1, W, 1], order=3, knots=[0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4])


def task1_semicircle():
    """Task 1's ideal curve: from (0, 0) heading +90 deg to (150, 0) heading -90 deg, radius 75."""
    return NURBS(
        [(0, 0), (0, 75), (75, 75), (150, 75), (150, 0)], [1, W, 1, W, 1], order=3, knots=[0, 0, 0, 1, 1, 2, 2, 2]
    )


def sampled(s, kappa, **kw):
    """A plain Curve (no source) with given arc lengths and curvature; positions integrated."""
    s = np.asarray(s, float)
    kappa = np.asarray(kappa, float)
    heading = np.concatenate([[0], np.cumsum(np.diff(s) * 0.5 * (kappa[1:] + kappa[:-1]))])
    x = np.concatenate([[0], np.cumsum(np.diff(s) * np.cos(heading[:-1]))])
    y = np.concatenate([[0], np.cumsum(np.diff(s) * np.sin(heading[:-1]))])
    return Curve(s=s, x=x, y=y, heading=heading, curvature=kappa, **kw)


@pytest.mark.parametrize("r", [0.5, 3.0, 75.0])
def test_circle_energy_is_two_pi_over_r(r):
    c = nurbs_circle(r, 10.0, -4.0)
    assert F.bending_energy(c) == pytest.approx(2 * math.pi / r, rel=1e-10)
    assert F.curve_length(c) == pytest.approx(2 * math.pi * r, rel=1e-12)
    assert F.curvature_variation(c) == pytest.approx(0.0, abs=1e-12 / r**3)
    # samples of the exact circle, both rules exact for constant curvature
    s = np.sort(np.random.default_rng(1).uniform(0, 2 * math.pi * r, 40))
    s = np.concatenate([[0.0], s, [2 * math.pi * r]])
    plain = sampled(s, np.full(len(s), 1 / r))
    assert F.bending_energy(plain) == pytest.approx(2 * math.pi / r, rel=1e-12)
    assert F.bending_energy(plain, rule="linear") == pytest.approx(2 * math.pi / r, rel=1e-12)


def test_straight_segment_has_zero_energy():
    b = Bezier([(0, 0), (1, 2), (2.5, 5), (4, 8)])  # collinear, non-uniform speed
    assert F.bending_energy(b) == pytest.approx(0.0, abs=1e-15)
    assert F.bending_energy(b.to_curve(50)) == pytest.approx(0.0, abs=1e-15)
    assert F.bending_energy(sampled([0, 1, 3, 7], [0, 0, 0, 0])) == 0.0


def test_task1_semicircle_closed_form():
    c = task1_semicircle()
    curve = c.to_curve(201, label="semicircle")
    assert curve.heading[0] == pytest.approx(math.pi / 2) and curve.heading[-1] == pytest.approx(-math.pi / 2)
    e = F.bending_energy(curve)
    assert e == pytest.approx(math.pi / 75, rel=1e-10)
    assert round(e, 7) == 0.0418879
    assert F.reduced_quality(curve, math.pi / 75) == pytest.approx(1.0, rel=1e-10)


def test_exact_integration_matches_independent_quad_of_bernstein_form():
    p = np.array([(0, 0), (0, 110), (150, 110), (150, 0)], float)

    def integrand(t):
        d1 = 3 * ((1 - t) ** 2 * (p[1] - p[0]) + 2 * t * (1 - t) * (p[2] - p[1]) + t**2 * (p[3] - p[2]))
        d2 = 6 * ((1 - t) * (p[2] - 2 * p[1] + p[0]) + t * (p[3] - 2 * p[2] + p[1]))
        sp = math.hypot(*d1)
        return ((d1[0] * d2[1] - d1[1] * d2[0]) / sp**3) ** 2 * sp

    ref = quad(integrand, 0, 1, epsabs=0, epsrel=1e-13, limit=200)[0]
    assert F.bending_energy(Bezier(p)) == pytest.approx(ref, rel=1e-11)


def test_curvature_variation_matches_finite_difference_reference():
    p = np.array([(0, 0), (30, 80), (120, 60), (150, -20)], float)

    def kappa_speed(t):  # hand-written Bernstein derivatives (valid slightly outside [0, 1] too)
        d1 = 3 * ((1 - t) ** 2 * (p[1] - p[0]) + 2 * t * (1 - t) * (p[2] - p[1]) + t**2 * (p[3] - p[2]))
        d2 = 6 * ((1 - t) * (p[2] - 2 * p[1] + p[0]) + t * (p[3] - 2 * p[2] + p[1]))
        sp = math.hypot(*d1)
        return (d1[0] * d2[1] - d1[1] * d2[0]) / sp**3, sp

    def integrand(t):
        h = 1e-5
        dk = (kappa_speed(t + h)[0] - kappa_speed(t - h)[0]) / (2 * h)
        return dk**2 / kappa_speed(t)[1]

    ref = quad(integrand, 0, 1, epsrel=1e-10, limit=200)[0]
    assert F.curvature_variation(Bezier(p)) == pytest.approx(ref, rel=1e-6)


def test_sampled_rules_exact_cases():
    s = np.array([0.0, 0.3, 1.1, 1.5, 2.6, 3.0])
    # linear curvature k = 0.2 + 0.5 s: int k^2 = ((0.2 + 0.5 L)^3 - 0.2^3) / (3 * 0.5), int k'^2 = 0.25 L
    L = 3.0
    lin = sampled(s, 0.2 + 0.5 * s)
    e_lin = ((0.2 + 0.5 * L) ** 3 - 0.2**3) / 1.5
    for rule in ("linear", "cubic"):
        assert F.bending_energy(lin, rule=rule) == pytest.approx(e_lin, rel=1e-13)
        assert F.curvature_variation(lin, rule=rule) == pytest.approx(0.25 * L, rel=1e-13)
    # cubic curvature k = s^3 - s: the cubic rule is exact, the linear one is not
    cub = sampled(s, s**3 - s)
    e_cub = L**7 / 7 - 2 * L**5 / 5 + L**3 / 3
    cv_cub = 9 * L**5 / 5 - 2 * L**3 + L
    assert F.bending_energy(cub) == pytest.approx(e_cub, rel=1e-12)
    assert F.curvature_variation(cub) == pytest.approx(cv_cub, rel=1e-12)
    assert F.bending_energy(cub, rule="linear") != pytest.approx(e_cub, rel=1e-3)


def test_curve_subclass_declares_linear_curvature():
    class PiecewiseLinear(Curve):
        curvature_interpolation = "linear"

    s = np.array([0.0, 1.0, 2.0, 4.0])
    k = np.array([0.0, 1.0, 0.0, 1.0])
    c = PiecewiseLinear(s=s, x=s, y=0 * s, heading=0 * s, curvature=k)
    # hand value: sum h (k0^2 + k0 k1 + k1^2)/3 = 1/3 + 1/3 + 2/3
    assert F.bending_energy(c) == pytest.approx(4 / 3, rel=1e-14)
    assert F.curvature_variation(c) == pytest.approx(1 + 1 + 0.5, rel=1e-14)


def test_cubic_rule_converges_fourth_order_on_a_bezier():
    b = cubic_between(Pose(0, 0, 1.2), Pose(150, 30, -0.4), 90, 70)
    exact = F.bending_energy(b)
    errs = []
    for n in (41, 81, 161):
        c = b.to_curve(n)
        plain = Curve(s=c.s, x=c.x, y=c.y, heading=c.heading, curvature=c.curvature)
        errs.append(abs(F.bending_energy(plain) - exact) / exact)
    assert errs[-1] < 1e-8
    assert errs[0] / errs[1] > 10 and errs[1] / errs[2] > 10  # ~2^4


def test_repeated_arc_lengths_split_the_samples():
    c = sampled([0, 1, 1, 2], [1, 1, 2, 2])
    assert F.bending_energy(c) == pytest.approx(1 + 4, rel=1e-14)


bezier_pts = st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=4, max_size=4)


def well_behaved(pts):
    try:
        b = Bezier(pts)
    except ValueError:
        return None
    sp = b.speed(np.linspace(0, 1, 201))
    chord = max(np.ptp(np.array(pts), axis=0).max(), 1e-9)
    return b if sp.min() > 0.2 * chord else None


@settings(max_examples=30, deadline=None)
@given(bezier_pts, st.floats(-math.pi, math.pi), st.floats(-100, 100), st.floats(-100, 100), st.floats(0.05, 20.0))
def test_energy_is_rigid_invariant_and_scales_inversely(pts, angle, tx, ty, lam):
    b = well_behaved(pts)
    assume(b is not None)
    e = F.bending_energy(b)
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    moved = Bezier(np.array(pts) @ rot.T + [tx, ty])
    scaled = Bezier(lam * np.array(pts))
    tol = 1e-9 * e + 1e-13
    assert F.bending_energy(moved) == pytest.approx(e, rel=1e-9, abs=tol)
    assert F.bending_energy(scaled) == pytest.approx(e / lam, rel=1e-9, abs=tol / lam)
    assert F.curvature_variation(scaled) == pytest.approx(F.curvature_variation(b) / lam**3, rel=1e-8, abs=1e-14)


def test_stiffness_functional_closed_form():
    # x'' = 6[(1-t)A + tB], x''' = 6(B - A): int |x''|^2 = 12(|A|^2 + A.B + |B|^2), int |x'''|^2 = 36|B - A|^2
    p = np.array([(0, 0), (1, 3), (4, 3), (5, 0)], float)
    a, bb = p[2] - 2 * p[1] + p[0], p[3] - 2 * p[2] + p[1]
    e2 = 12 * (a @ a + a @ bb + bb @ bb)
    e3 = 36 * (bb - a) @ (bb - a)
    b = Bezier(p)
    assert F.stiffness_functional(b, 1.0, 0.0) == pytest.approx(e2, rel=1e-12)
    assert F.stiffness_functional(b, 0.0, 1.0) == pytest.approx(e3, rel=1e-12)
    assert F.stiffness_functional(b.to_curve(20), 0.96, 0.04) == pytest.approx(0.96 * e2 + 0.04 * e3, rel=1e-12)


def test_compare_rows_and_json():
    semi = task1_semicircle().to_curve(101, label="semicircle")
    bz = cubic_between(Pose(0, 0, math.pi / 2), Pose(150, 0, -math.pi / 2), 110, 110).to_curve(101, label="BZ 110")
    rows = F.compare([semi, bz], reference=math.pi / 75)
    assert [r.label for r in rows] == ["semicircle", "BZ 110"]
    assert rows[0].reduced == pytest.approx(1.0, rel=1e-10)
    assert rows[0].length == pytest.approx(75 * math.pi, rel=1e-12)
    assert rows[0].max_abs_curvature == pytest.approx(1 / 75, rel=1e-12)
    assert rows[1].reduced == pytest.approx(rows[1].energy / (math.pi / 75))
    data = json.loads(json.dumps([r.as_dict() for r in rows]))
    assert set(data[0]) == {"label", "length", "energy", "reduced", "curvature_variation", "max_abs_curvature"}
    assert F.compare([bz])[0].reduced is None
    assert F.compare([bz], reference=semi)[0].reduced == pytest.approx(rows[1].reduced, rel=1e-9)


def test_singular_curves_raise():
    with pytest.raises(ValueError, match="singular point"):
        F.bending_energy(Bezier([(0, 0), (1, 0), (0, 0)]))  # reverses at t = 1/2
    # x = t^2, y = t^3: a cusp at t = 0 where the energy diverges logarithmically
    cusp = HermiteSpline([(1, -1), (1.69, 2.197)], [(-2, 3), (2.6, 5.07)], knots=[-1, 1.3])
    with pytest.raises(ConvergenceError, match="cusp"):
        F.bending_energy(cusp)


def test_bad_arguments():
    b = Bezier([(0, 0), (1, 1), (2, 0)])
    with pytest.raises(ValueError, match="rule must be one of"):
        F.bending_energy(sampled([0, 1, 2], [0, 1, 0]), rule="simpson")
    with pytest.raises(TypeError, match="Curve or ParametricCurve"):
        F.bending_energy([(0, 0), (1, 1)])
    with pytest.raises(ValueError, match="alpha must be a finite number >= 0"):
        F.stiffness_functional(b, -0.1, 1.0)
    with pytest.raises(ValueError, match="exact derivatives"):
        F.stiffness_functional(sampled([0, 1, 2], [0, 1, 0]), 1.0, 0.0)
    with pytest.raises(ValueError, match="reference energy"):
        F.reduced_quality(b, 0.0)
    with pytest.raises(ValueError, match="reference energy"):
        F.compare([b.to_curve(10)], reference=Bezier([(0, 0), (1, 1), (2, 2)]))
    with pytest.raises(TypeError, match="Curve objects"):
        F.compare([b])
    for rule in ("cubic", "linear"):
        with pytest.raises(ValueError, match=r"non-finite curvature at sample 1: nan"):
            F.bending_energy(sampled([0, 1, 2], [0, np.nan, 0], label="bad"), rule=rule)
        with pytest.raises(ValueError, match=r"'bad' has a non-finite s at sample 2: inf"):
            F.curvature_variation(sampled([0, 1, np.inf], [0, 1, 0], label="bad"), rule=rule)


def test_arc_reference_of_the_seed_tasks():
    d = math.radians
    assert F.arc_reference(Pose(0, 0, d(90)), Pose(150, 0, d(-90))) == pytest.approx(math.pi / 75, rel=1e-14)
    assert round(F.arc_reference(Pose(0, 0, d(60)), Pose(150, 0, d(-60))), 5) == 0.02418  # seed 000, Task 2
    # poses taken from a known circle (centre (2, -1), r = 3, from polar angle 0.4 through -2.5 rad)
    c, r, a0, phi = np.array([2.0, -1.0]), 3.0, 0.4, -2.5
    p0 = c + r * np.array([math.cos(a0), math.sin(a0)])
    p1 = c + r * np.array([math.cos(a0 + phi), math.sin(a0 + phi)])
    start, end = Pose(*p0, a0 - math.pi / 2), Pose(*p1, a0 + phi - math.pi / 2)
    exact = F.bending_energy(circular_arc(c, r, a0, phi))
    assert exact == pytest.approx(abs(phi) / r, rel=1e-10)
    assert F.arc_reference(start, end) == pytest.approx(exact, rel=1e-10)
    assert F.arc_reference(Pose(0, 0, d(-60)), Pose(150, 150, d(-60))) is None  # Task 3: no arc
    assert F.arc_reference(Pose(0, 0, 0), Pose(5, 0, 0)) is None  # straight
    assert F.arc_reference(Pose(0, 0, 0), Pose(0, 0, 1)) is None
