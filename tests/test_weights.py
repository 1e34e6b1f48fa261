"""Rational Bézier weight design (seed 003, Hagen & Bonneau 1991).

Independent references: planner.curves.fairness (adaptive Gauss-Kronrod on the exact
derivatives, written separately) for the integrals, central finite differences of it
for stationarity, closed-form end derivatives for the trapezoid rules, and the seed's
tabulated Examples 3 and 4 (the control polygons are not printed in the seed; they were
identified as the integer polygons reproducing all four tabulated TS values; Examples 1
and 2 have no such polygon and are not tested, see docs/weights.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.curves import fairness
from planner.curves import weight_design as W
from planner.curves.rational import RationalBezier
from planner.errors import ConvergenceError

ARCH = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 1.0], [3.0, 0.0]])  # seed Example 3
HOOK = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 2.0], [2.0, 1.0]])  # seed Example 4


def reference(ctrl, w, criterion, alpha=1.0, beta=0.0):
    c = RationalBezier(ctrl, [1.0, w[0], w[1], 1.0])
    if criterion == "energy":
        return fairness.bending_energy(c)
    return fairness.stiffness_functional(c, alpha, beta)


def fd_gradient_hessian(f, w, h):
    e = np.eye(2) * h
    g = np.array([(f(w + e[i]) - f(w - e[i])) / (2 * h) for i in range(2)])
    hess = np.array(
        [
            [
                (f(w + e[i] + e[j]) - f(w + e[i] - e[j]) - f(w - e[i] + e[j]) + f(w - e[i] - e[j])) / (4 * h * h)
                for j in range(2)
            ]
            for i in range(2)
        ]
    )
    return g, hess


@pytest.mark.parametrize("w", [(1.0, 1.0), (0.5, 2.0), (0.05, 0.2), (20.0, 3.0)])
def test_quadrature_matches_adaptive_reference(w):
    assert W.bending_energy(HOOK, *w) == pytest.approx(reference(HOOK, w, "energy"), rel=1e-10)
    assert W.stiffness(HOOK, *w, 0.7, 0.3) == pytest.approx(reference(HOOK, w, "stiffness", 0.7, 0.3), rel=1e-10)


def test_polynomial_case_closed_forms():
    # x'' = 6 (0, -1) is constant for the arch, x''' = 0: TS = 36 (seed Example 3 "polynomial case")
    assert W.stiffness(ARCH, 1, 1) == pytest.approx(36.0, rel=1e-12)
    assert W.trapezoid_stiffness(ARCH, 1, 1) == pytest.approx(36.0, rel=1e-12)
    # seed Example 4: second differences (1, 0) and (0, -2): 18 (1 + 5) = 108
    assert W.trapezoid_stiffness(HOOK, 1, 1) == pytest.approx(108.0, rel=1e-12)


def test_trapezoid_rules_from_closed_form_end_derivatives():
    # x'(0) = 3 w1 A, κ(0) = (2/3) (w2 / w1²) |A x (b2 - b1)| / |A|³, A = b1 - b0
    w1, w2 = 0.7, 1.3
    b = HOOK
    a0, a1 = b[1] - b[0], b[2] - b[3]

    def cross(u, v):
        return abs(u[0] * v[1] - u[1] * v[0])

    cross0 = cross(a0, b[2] - b[1])
    cross1 = cross(a1, b[1] - b[2])
    k0 = 2 / 3 * w2 / w1**2 * cross0 / np.linalg.norm(a0) ** 3
    k1 = 2 / 3 * w1 / w2**2 * cross1 / np.linalg.norm(a1) ** 3
    te = 0.5 * (k0**2 * 3 * w1 * np.linalg.norm(a0) + k1**2 * 3 * w2 * np.linalg.norm(a1))
    assert W.trapezoid_energy(HOOK, w1, w2) == pytest.approx(te, rel=1e-12)


@pytest.mark.parametrize(
    "ctrl,weights,value",
    [
        (ARCH, (0.5, 0.6), 23.32),
        (ARCH, (0.797, 0.797), 11.98),
        (ARCH, (1.2, 1.0), 117.88),
        (HOOK, (0.5, 0.3), 7.32),
        (HOOK, (0.655, 0.474), 6.69),
        (HOOK, (0.8, 0.9), 60.92),
    ],
)
def test_seed_tabulated_trapezoid_values(ctrl, weights, value):
    assert W.trapezoid_stiffness(ctrl, *weights) == pytest.approx(value, abs=0.006)


@pytest.mark.parametrize("ctrl,optimum,value", [(ARCH, (0.797, 0.797), 11.98), (HOOK, (0.655, 0.474), 6.69)])
def test_seed_optimal_weights_of_the_trapezoid_stiffness(ctrl, optimum, value):
    d = W.optimise_weights(ctrl, "trapezoid_stiffness", 1.0, 0.0)
    np.testing.assert_allclose(d.weights[1:3], optimum, atol=6e-4)
    assert d.value == pytest.approx(value, abs=0.006)


@pytest.mark.parametrize(
    "criterion,alpha,beta", [("energy", 1, 0), ("stiffness", 1, 0), ("stiffness", 0.96, 0.04), ("stiffness", 0.5, 0.5)]
)
@pytest.mark.parametrize("ctrl", [ARCH, HOOK, np.array([[0, 0], [2, 3], [5, 3.5], [6, 0.5]])])
def test_optimum_is_stationary_with_positive_definite_hessian(ctrl, criterion, alpha, beta):
    d = W.optimise_weights(ctrl, criterion, alpha, beta)
    w = d.weights[1:3]
    assert np.all(w > 0)

    def f(v):
        return reference(ctrl, v, criterion, alpha, beta)

    h = 1e-3 * float(np.min(w))
    g, hess = fd_gradient_hessian(f, w, h)
    curvature_scale = float(np.max(np.abs(np.linalg.eigvalsh(hess))))
    # |grad| small against the change the curvature produces over one unit of weight
    assert np.max(np.abs(g)) <= 1e-5 * curvature_scale * float(np.max(w))
    assert np.all(np.linalg.eigvalsh(hess) > 0)
    # never above the polynomial case
    assert f(w) <= f(np.ones(2)) * (1 + 1e-12)
    assert d.value == pytest.approx(f(w), rel=1e-9)


def test_energy_design_beats_the_stiffness_design_on_energy():
    e = W.optimise_weights(HOOK, "energy")
    s = W.optimise_weights(HOOK, "stiffness", 1.0, 0.0)
    assert W.bending_energy(HOOK, *e.weights[1:3]) <= W.bending_energy(HOOK, *s.weights[1:3])


def test_trapezoid_energy_has_only_the_trivial_minimiser():
    # TE is homogeneous of degree -1 in (w1, w2): TE(λw) = TE(w)/λ, hence w·∇TE = -TE < 0
    for w in [(0.3, 0.8), (1.0, 1.0), (4.0, 0.7)]:
        te = W.trapezoid_energy(HOOK, *w)
        assert W.trapezoid_energy(HOOK, 3 * w[0], 3 * w[1]) == pytest.approx(te / 3, rel=1e-12)
        g, _ = fd_gradient_hessian(lambda v: W.trapezoid_energy(HOOK, *v), np.array(w), 1e-5)
        assert np.dot(w, g) == pytest.approx(-te, rel=1e-6)
    # With TE = (2/3)(P w2²/w1³ + Q w1²/w2³), the cleared stationarity system
    #   -3 P w2⁵ + 2 Q w1⁵ = 0,  2 P w2⁵ - 3 Q w1⁵ = 0
    # has determinant 5 != 0: only w1 = w2 = 0 (the straight line b0 b3), as the seed says.
    assert np.linalg.det(np.array([[-3.0, 2.0], [2.0, -3.0]])) == pytest.approx(5.0)
    with pytest.raises(ConvergenceError, match="no interior minimum"):
        W.optimise_weights(HOOK, "trapezoid_energy")


def test_straight_polygon_is_refused():
    line = np.column_stack([np.arange(4.0), np.zeros(4)])
    with pytest.raises(ConvergenceError):
        W.optimise_weights(line, "energy")


def test_bad_arguments():
    with pytest.raises(ValueError, match="criterion"):
        W.optimise_weights(ARCH, "smoothness")
    with pytest.raises(ValueError, match="alpha"):
        W.stiffness(ARCH, 1, 1, -1.0, 0.5)
    with pytest.raises(ValueError, match=r"\(4, 2\)"):
        W.bending_energy(ARCH[:3], 1, 1)
    with pytest.raises(ValueError, match="positive"):
        W.bending_energy(ARCH, -1, 1)


@settings(max_examples=12, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-50, 50), st.floats(-50, 50), st.booleans())
def test_invariant_under_rigid_motions(angle, tx, ty, mirror):
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    if mirror:
        rot = rot @ np.diag([1.0, -1.0])
    moved = HOOK @ rot.T + np.array([tx, ty])
    for criterion, alpha, beta in (("energy", 1.0, 0.0), ("stiffness", 0.8, 0.2)):
        a = W.optimise_weights(HOOK, criterion, alpha, beta)
        b = W.optimise_weights(moved, criterion, alpha, beta)
        np.testing.assert_allclose(b.weights, a.weights, rtol=1e-6)
        assert b.value == pytest.approx(a.value, rel=1e-9)


# pose-to-pose control polygons (the CAM case): start heading a, end heading b (arches and
# S-curves), inner points at distances d1, d2 of a chord of length L
pose_polygon = st.tuples(
    st.floats(0.15, 1.45), st.floats(-1.45, 1.45), st.floats(0.15, 1.2), st.floats(0.15, 1.2), st.floats(0.1, 300.0)
)


@settings(max_examples=10, deadline=None)
@given(pose_polygon, st.sampled_from([("energy", 1.0, 0.0), ("stiffness", 0.9, 0.1)]))
def test_optimum_never_above_the_polynomial_case(poly, crit):
    a, b, d1, d2, length = poly
    criterion, alpha, beta = crit
    ctrl = length * np.array(
        [[0, 0], [d1 * math.cos(a), d1 * math.sin(a)], [1 - d2 * math.cos(b), d2 * math.sin(b)], [1, 0]]
    )
    d = W.optimise_weights(ctrl, criterion, alpha, beta)
    w = d.weights[1:3]
    assert np.all(w > 0)

    def f(v):
        return reference(ctrl, v, criterion, alpha, beta)

    assert f(w) <= f(np.ones(2)) * (1 + 1e-12)
    assert d.polynomial_value == pytest.approx(f(np.ones(2)), rel=1e-9)
    g, hess = fd_gradient_hessian(f, w, 1e-3 * float(np.min(w)))
    assert np.all(np.linalg.eigvalsh(hess) > 0)
    assert np.max(np.abs(g)) <= 1e-5 * float(np.max(np.abs(np.linalg.eigvalsh(hess)))) * float(np.max(w))


# --- fitting a fair path (CBS) by a rational cubic NURBS ----------------------------------


def test_fit_cbs_path_by_nurbs_and_optimise_weights():
    from planner import cbs

    path = cbs.solve(
        np.array([[0.0, 0.0], [60.0, 40.0], [150.0, 0.0]]), start_heading=math.pi / 4, end_heading=-math.pi / 4
    )
    fit = W.fit_rational(path)
    assert len(fit.spans) == 2
    assert fit.nurbs.degree == 3 and len(fit.nurbs.control_points) == 7
    # interpolates the real points, weights positive, w = 1 at the span joints
    real = path.points[np.asarray(path.real_indices)]
    np.testing.assert_allclose(fit.nurbs.evaluate(fit.nurbs.breakpoints), real, atol=1e-9)
    assert np.all(fit.nurbs.weights > 0) and fit.nurbs.weights[3] == 1.0
    # each span's optimised energy is no larger than its polynomial energy, so the sum neither
    assert fit.energy_after <= fit.energy_before * (1 + 1e-10)
    assert fit.energy_before == pytest.approx(fairness.bending_energy(fit.polynomial), rel=1e-12)
    assert sum(d.value for d in fit.spans) == pytest.approx(fit.energy_after, rel=1e-8)
    # the polynomial fit follows the path closely (well under 1 % of the 150 mm span)
    assert fit.deviation_before < 0.5
    summary = fit.summary()
    assert set(summary) >= {"energy_before", "energy_after", "deviation_before", "deviation_after"}


def test_fit_rejects_bad_breaks():
    from planner.geometry import curve_from_parametric

    path = curve_from_parametric(RationalBezier(HOOK, np.ones(4)), 50)
    with pytest.raises(ValueError, match="breaks"):
        W.fit_rational(path, breaks=[0, 10])


def test_fit_with_tolerance_splits_spans_until_the_path_is_followed():
    from scipy.spatial.distance import cdist

    from planner import cbs
    from planner.geometry import Pose

    # seed 000 Task 3: an S-curve that one cubic span cannot follow
    path = cbs.solve([Pose(0, 0, math.radians(-60)), Pose(150, 150, math.radians(-60))])
    coarse = W.fit_rational(path)
    assert len(coarse.spans) == 1 and coarse.deviation_before > 5.0
    fit = W.fit_rational(path, tolerance=0.1)
    assert len(fit.spans) > 1 and fit.breaks[0] == 0 and fit.breaks[-1] == len(path.s) - 1
    lo, hi = fit.polynomial.domain
    dense = fit.polynomial.evaluate(np.linspace(lo, hi, 30001))
    assert np.max(np.min(cdist(path.points, dense), axis=1)) <= 0.1
    np.testing.assert_allclose(fit.nurbs.evaluate(fit.nurbs.breakpoints), path.points[list(fit.breaks)], atol=1e-9)
    assert fit.energy_after <= fit.energy_before * (1 + 1e-10)
    assert fit.energy_before == pytest.approx(fit.energy_path, rel=1e-3)  # the fit has the path's energy


def test_fit_tolerance_errors():
    from planner.curves.rational import circular_arc

    # no polynomial cubic is a circular arc: 1e-9 cannot be met with 9 samples
    path = circular_arc((0.0, 0.0), 10.0, 0.0, 2.5).to_curve(9)
    with pytest.raises(ConvergenceError, match="sample the path more densely"):
        W.fit_rational(path, tolerance=1e-9)
    with pytest.raises(ValueError, match="tolerance"):
        W.fit_rational(path, tolerance=0.0)
