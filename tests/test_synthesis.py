"""Curvature sensitivities and Newton synthesis (seed 001, Angeles 1981).

References used here, none computed by the code under test:
* central finite differences of the curvature (derivatives);
* scipy.interpolate.CubicSpline(bc_type="periodic") on the chord-length parameter
  (an independent implementation of the same spline);
* closed forms: for the regular n-gon inscribed in the unit circle the spline's node
  curvature is κ_n = μ / (sin θ (1/h + h μ / 6))², θ = 2π/n, h = 2 sin(θ/2),
  μ = 3 / (2 + cos θ) (discrete Fourier mode of eq. 11 and 28); for the four points
  (±a, 0), (0, ±b) it is κ₁ = 4a / (3b²) at (a, 0) (same derivation, equal chords);
* the exact matrices printed in the seed's Example 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from planner.curves import synthesis as S
from planner.errors import ConvergenceError


def regular_polygon_curvature(n: int) -> float:
    theta = 2.0 * math.pi / n
    h = 2.0 * math.sin(theta / 2.0)
    mu = 3.0 / (2.0 + math.cos(theta))
    return mu / (math.sin(theta) * (1.0 / h + h * mu / 6.0)) ** 2


def fd_curvature_jacobian(x, y, rel=1e-6):
    """Central differences of the node curvature of scipy's periodic spline."""
    h = rel * max(1.0, float(np.max(np.abs(np.concatenate([x, y])))))
    n = len(x)
    dx = np.empty((n, n))
    dy = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        dx[:, j] = (scipy_node_curvature(x + e, y)[0] - scipy_node_curvature(x - e, y)[0]) / (2 * h)
        dy[:, j] = (scipy_node_curvature(x, y + e)[0] - scipy_node_curvature(x, y - e)[0]) / (2 * h)
    return dx, dy


def scipy_node_curvature(x, y):
    pts = np.column_stack([x, y])
    closed = np.vstack([pts, pts[:1]])
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    cs = CubicSpline(t, closed, bc_type="periodic")
    d1, d2 = cs(t[:-1], 1), cs(t[:-1], 2)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3, cs, t


star = st.integers(3, 12).flatmap(
    lambda n: st.tuples(
        st.lists(st.floats(0.5, 2.0), min_size=n, max_size=n), st.lists(st.floats(-0.3, 0.3), min_size=n, max_size=n)
    )
)


@settings(max_examples=25, deadline=None)
@given(star, st.floats(-5, 5), st.floats(-5, 5))
def test_derivatives_match_central_differences(data, cx, cy):
    radii, jitter = map(np.array, data)
    n = len(radii)
    phi = 2 * np.pi * (np.arange(n) + jitter) / n
    x, y = cx + radii * np.cos(phi), cy + radii * np.sin(phi)
    kappa, dk_dx, dk_dy = S.curvature_sensitivity(x, y)
    fx, fy = fd_curvature_jacobian(x, y)
    scale = max(np.max(np.abs(fx)), np.max(np.abs(fy)))
    assert np.max(np.abs(dk_dx - fx)) <= 1e-6 * scale
    assert np.max(np.abs(dk_dy - fy)) <= 1e-6 * scale
    np.testing.assert_allclose(kappa, scipy_node_curvature(x, y)[0], rtol=1e-9, atol=1e-9)


def test_all_node_derivative_blocks_match_differences():
    rng = np.random.default_rng(7)
    x, y = rng.normal(size=7), rng.normal(size=7)
    sens = S.spline_sensitivities(x, y)
    h = 1e-6
    for name in ("xd", "yd", "xdd", "ydd"):
        for var in ("x", "y"):
            fd = np.empty((7, 7))
            for j in range(7):
                e = np.zeros(7)
                e[j] = h
                plus = S.spline_sensitivities(x + e, y) if var == "x" else S.spline_sensitivities(x, y + e)
                minus = S.spline_sensitivities(x - e, y) if var == "x" else S.spline_sensitivities(x, y - e)
                fd[:, j] = (getattr(plus, name) - getattr(minus, name)) / (2 * h)
            exact = getattr(sens, f"d{name}_d{var}")
            assert np.max(np.abs(exact - fd)) <= 1e-6 * np.max(np.abs(fd)), (name, var)


def test_parameter_sensitivity_is_chain_rule_of_eq_46():
    rng = np.random.default_rng(3)
    n, m = 6, 3
    v, w = rng.normal(size=(n, m)), rng.normal(size=(n, m))
    a = 3 * np.cos(2 * np.pi * np.arange(n) / n)
    b = 3 * np.sin(2 * np.pi * np.arange(n) / n)
    z = rng.normal(scale=0.2, size=m)
    _, dk_dz = S.parameter_sensitivity(z, v, w, a, b)
    h = 1e-6
    fd = np.column_stack(
        [
            (S.parameter_sensitivity(z + h * e, v, w, a, b)[0] - S.parameter_sensitivity(z - h * e, v, w, a, b)[0])
            / (2 * h)
            for e in np.eye(m)
        ]
    )
    np.testing.assert_allclose(dk_dz, fd, atol=1e-6 * np.max(np.abs(fd)))


# --- Seed Example 1: the unit circle through 4 distinct points -----------------------------

X1 = np.array([1.0, 0.0, -1.0, 0.0])
Y1 = np.array([0.0, 1.0, 0.0, -1.0])


def test_example1_intermediate_matrices_equal_the_seed():
    sens = S.spline_sensitivities(X1, Y1)
    np.testing.assert_allclose(sens.xdd, 1.5 * np.array([-1, 0, 1, 0]), atol=1e-14)
    np.testing.assert_allclose(sens.ydd, 1.5 * np.array([0, -1, 0, 1]), atol=1e-14)
    np.testing.assert_allclose(sens.xd, 3 * math.sqrt(2) / 4 * np.array([0, -1, 0, 1]), atol=1e-14)
    np.testing.assert_allclose(sens.yd, 3 * math.sqrt(2) / 4 * np.array([1, 0, -1, 0]), atol=1e-14)
    q = 3 / 16
    np.testing.assert_allclose(
        sens.dxdd_dx, q * np.array([[-2, 2, -2, 2], [4, -7, 4, -1], [-2, 2, -2, 2], [4, -1, 4, -7]]), atol=1e-14
    )
    np.testing.assert_allclose(
        sens.dxdd_dy, q * np.array([[0, 4, 0, -4], [1, 0, -1, 0], [0, -4, 0, 4], [-1, 0, 1, 0]]), atol=1e-14
    )
    np.testing.assert_allclose(
        sens.dydd_dx, q * np.array([[0, 1, 0, -1], [4, 0, -4, 0], [0, -1, 0, 1], [-4, 0, 4, 0]]), atol=1e-14
    )
    np.testing.assert_allclose(
        sens.dydd_dy, q * np.array([[-7, 4, -1, 4], [2, -2, 2, -2], [-1, 4, -7, 4], [2, -2, 2, -2]]), atol=1e-14
    )
    r = math.sqrt(2) / 32
    np.testing.assert_allclose(
        sens.dxd_dx, r * np.array([[0, 3, 0, -3], [-6, 0, 6, 0], [0, -3, 0, 3], [6, 0, -6, 0]]), atol=1e-14
    )
    np.testing.assert_allclose(
        sens.dxd_dy, r * np.array([[-17, 8, 1, 8], [-2, 8, -2, -4], [1, 8, -17, 8], [-2, -4, -2, 8]]), atol=1e-14
    )
    np.testing.assert_allclose(
        sens.dyd_dx, r * np.array([[-8, 2, 4, 2], [-8, 17, -8, -1], [4, 2, -8, 2], [-8, -1, -8, 17]]), atol=1e-14
    )
    np.testing.assert_allclose(
        sens.dyd_dy, r * np.array([[0, 6, 0, -6], [-3, 0, 3, 0], [0, -6, 0, 6], [3, 0, -3, 0]]), atol=1e-14
    )


def test_example1_curvature_and_its_33_percent_error():
    kappa, dk_dx, dk_dy = S.curvature_sensitivity(X1, Y1)
    np.testing.assert_allclose(kappa, 4 / 3, rtol=1e-14)
    np.testing.assert_allclose(
        9 * dk_dx, [[11, -5, -1, -5], [-12, 0, 12, 0], [1, 5, -11, 5], [-12, 0, 12, 0]], atol=1e-13
    )
    np.testing.assert_allclose(
        9 * dk_dy, [[0, -12, 0, 12], [-5, 11, -5, -1], [0, -12, 0, 12], [5, 1, 5, -11]], atol=1e-13
    )
    # z1 = abscissa of P1 (and -P3), z2 = ordinate of P2 (and -P4), seed eq. 43
    v = np.array([[1, 0], [0, 0], [-1, 0], [0, 0.0]])
    w = np.array([[0, 0], [0, 1], [0, 0], [0, -1.0]])
    _, dk_dz = S.parameter_sensitivity([1.0, 1.0], v, w)
    np.testing.assert_allclose(dk_dz[:2], 4 / 3 * np.array([[1, -2], [-2, 1]]), atol=1e-14)
    # closed form for the four points (±a, 0), (0, ±b): κ1 = 4a / (3 b²)
    np.testing.assert_allclose(dk_dz[0], [4 / 3, -8 / 3], atol=1e-14)
    # the true ellipse: κ1 = a / b², so ∂κ1/∂a = 1, ∂κ1/∂b = -2, curvature 1 and dκ/dr = -1
    true_curv, true_dz, true_dr = 1.0, np.array([1.0, -2.0]), -1.0
    assert kappa[0] / true_curv - 1 == pytest.approx(1 / 3)
    np.testing.assert_allclose(dk_dz[0] / true_dz - 1, 1 / 3)
    assert dk_dz[0].sum() / true_dr - 1 == pytest.approx(1 / 3)


@pytest.mark.parametrize("a,b", [(2.0, 3.0), (1.0, 0.5), (0.7, 1.9)])
def test_rhombus_closed_form(a, b):
    p = S.polar_parametrisation(np.radians([0, 90]), "xy")
    kappa, _ = p.sensitivity([a, b])
    np.testing.assert_allclose(kappa, [4 * a / (3 * b**2), 4 * b / (3 * a**2)] * 2, rtol=1e-13)


# --- Seed Table 1: curvature error on the unit circle -----------------------------------

SEED_TABLE1 = {2: 33.0, 3: 3.6, 5: 1.4, 7: 0.58, 10: 0.25}


def quadrant_error_percent(points_in_quadrant: int) -> float:
    """Max |κ - 1| (percent) over the first quadrant, densely sampled, for the spline through
    ``points_in_quadrant`` equally spaced points from 0° to 90° (both ends included) and their
    mirror images: 4 (N - 1) supporting points in all."""
    n = 4 * (points_in_quadrant - 1)
    phi = 2 * np.pi * np.arange(n) / n
    spline = S.ClosedChordSpline(np.cos(phi), np.sin(phi))
    t = np.linspace(0.0, spline.breakpoints[n // 4], 4001)
    d1, d2 = spline.derivative(t, 1), spline.derivative(t, 2)
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    return 100 * float(np.max(np.abs(kappa - 1)))


@pytest.mark.parametrize("count", sorted(SEED_TABLE1))
def test_table1_accuracy_study(count):
    err = quadrant_error_percent(count)
    # the largest error sits at the supporting points; there the closed form holds
    assert err == pytest.approx(100 * (regular_polygon_curvature(4 * (count - 1)) - 1), rel=1e-9)
    if count in (2, 7, 10):
        assert err == pytest.approx(SEED_TABLE1[count], rel=0.03)
    else:
        # Deviation from the seed (documented in docs/synthesis.md): 3 SP give 5.72 % (seed 3.6 %),
        # 5 SP give 1.32 % (seed 1.4 %); the closed form and scipy's periodic spline agree with us.
        assert err == pytest.approx({3: 5.719, 5: 1.319}[count], abs=1e-3)


def test_closed_spline_matches_scipy_periodic_spline():
    rng = np.random.default_rng(11)
    phi = np.sort(rng.uniform(0, 2 * np.pi, 9))
    r = rng.uniform(0.8, 1.5, 9)
    x, y = r * np.cos(phi), r * np.sin(phi)
    _, cs, t = scipy_node_curvature(x, y)
    spline = S.ClosedChordSpline(x, y)
    tt = np.linspace(0, t[-1], 777)
    for order in range(3):
        np.testing.assert_allclose(spline.derivative(tt, order), cs(tt, order), atol=1e-10)
    inner = tt[1:-1]  # the third derivative jumps at breakpoints; compare off the ends
    np.testing.assert_allclose(spline.derivative(inner, 3), cs(inner, 3), atol=1e-10)


# --- Seed Example 2: ellipse a = 2, b = 1 to the circle of curvature 1 ----------------------

ANGLES2 = np.radians([0.0, 22.5, 45.0, 67.5, 90.0])


def test_example2_synthesis_of_a_circle():
    p = S.polar_parametrisation(ANGLES2, "xy")
    assert p.v.shape == (16, 5)
    z0 = S.ellipse_radii(ANGLES2, 2.0, 1.0)
    np.testing.assert_allclose(z0[[0, 4]], [2.0, 1.0])
    res = S.synthesize(p, 1.0, z0, tol=1e-4)
    assert res.history[-1].step_norm < 1e-4
    # the 16-point spline through a circle of radius r has node curvature κ_16 / r
    np.testing.assert_allclose(res.z, regular_polygon_curvature(16), rtol=1e-9)
    np.testing.assert_allclose(res.kappa_support, 1.0, atol=1e-9)
    # The seed needed 7 iterations; plain Newton here takes 8 (the 7th correction is 1.1e-3,
    # above the 1e-4 threshold; the 8th is 1e-6). Reported in docs/synthesis.md.
    assert res.iterations == 8
    assert res.closed and res.support.shape == (16, 2)
    assert res.length == pytest.approx(2 * np.pi * regular_polygon_curvature(16), rel=1e-3)
    # quadratic convergence at the end
    steps = [it.step_norm for it in res.history]
    assert steps[-1] < 10 * steps[-2] ** 2


def test_damped_newton_reaches_a_far_target():
    p = S.polar_parametrisation(ANGLES2, "xy")
    with pytest.raises(ConvergenceError):
        S.synthesize(p, 1000.0, np.ones(5))
    res = S.synthesize(p, 1000.0, np.ones(5), damped=True, tol=1e-12)
    np.testing.assert_allclose(res.z, regular_polygon_curvature(16) / 1000.0, rtol=1e-9)


def test_asymmetric_target_is_met():
    p = S.polar_parametrisation(np.radians([0, 60, 120, 180, 240, 300]))
    target = np.array([1.2, 0.8, 1.0, 1.1, 0.9, 1.0])
    res = S.synthesize(p, target, np.ones(6))
    kappa = S.curvature_sensitivity(*res.support.T)[0]
    np.testing.assert_allclose(kappa[list(p.rows)], target, atol=1e-8)


# --- bad input ------------------------------------------------------------------------


def test_fewer_than_three_points():
    with pytest.raises(ValueError, match="at least 3"):
        S.curvature_sensitivity([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="at least 3"):
        S.polar_parametrisation([0.0], "xy")


def test_coincident_points():
    with pytest.raises(ValueError, match="coincide"):
        S.curvature_sensitivity([0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="repeats the first"):
        S.curvature_sensitivity([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0])


def test_unreachable_target_raises_with_last_residual():
    # four points (±a, 0), (0, ±b): κ = 4a/(3b²), 4b/(3a²) > 0 for every finite a, b;
    # zero curvature is only approached as a, b -> infinity.
    p = S.polar_parametrisation(np.radians([0, 90]), "xy")
    with pytest.raises(ConvergenceError) as info:
        S.synthesize(p, [0.0, 0.0], [1.0, 1.0])
    assert info.value.iterations > 0
    assert np.isfinite(info.value.residual)
    assert "residual" in str(info.value)


def test_too_few_iterations_raise_with_residual():
    p = S.polar_parametrisation(ANGLES2, "xy")
    with pytest.raises(ConvergenceError) as info:
        S.synthesize(p, 1.0, S.ellipse_radii(ANGLES2, 2.0, 1.0), max_iterations=3)
    assert info.value.iterations == 3 and info.value.residual > 1e-3


def test_singular_jacobian():
    # the free parameter translates the whole curve: curvature does not depend on it
    n = 6
    phi = 2 * np.pi * np.arange(n) / n
    p = S.Parametrisation(v=np.ones((n, 1)), w=np.zeros((n, 1)), a=np.cos(phi), b=np.sin(phi), rows=(0,))
    with pytest.raises(S.SingularJacobianError, match="singular"):
        S.synthesize(p, 1.0, [0.0])


def test_bad_target_and_guess_sizes():
    p = S.polar_parametrisation(ANGLES2, "xy")
    with pytest.raises(ValueError, match="5 free parameters"):
        S.synthesize(p, [1.0, 1.0], np.ones(5))
    with pytest.raises(ValueError, match="z0"):
        S.synthesize(p, 1.0, np.ones(4))


def test_symmetry_domain_checked():
    with pytest.raises(ValueError, match="fundamental domain"):
        S.polar_parametrisation(np.radians([0, 100]), "xy")
    with pytest.raises(ValueError, match="symmetry"):
        S.polar_parametrisation(np.radians([0, 10]), "z")


def test_closed_spline_matches_the_curves_package_periodic_spline():
    # planner.curves.spline solves the periodic C2 conditions for the tangents instead of the
    # second derivatives: an independent formulation of the same chord-length spline.
    from planner.curves import spline as family

    rng = np.random.default_rng(5)
    phi = np.sort(rng.uniform(0, 2 * np.pi, 7))
    r = rng.uniform(0.8, 1.5, 7)
    x, y = r * np.cos(phi), r * np.sin(phi)
    other = family.cubic_spline(np.column_stack([x, y]), closed=True)
    mine = S.ClosedChordSpline(x, y)
    np.testing.assert_allclose(other.breakpoints, mine.breakpoints, rtol=1e-12)
    t = np.linspace(0, mine.domain[1], 301)[1:-1]
    for order in range(3):
        np.testing.assert_allclose(mine.derivative(t, order), other.derivative(t, order), atol=1e-10)


@pytest.mark.parametrize(
    "symmetry, angles_deg, mirror",
    [
        ("x", [0, 45, 90, 135, 180], np.array([1.0, -1.0])),  # mirror about the horizontal axis
        ("y", [-90, -45, 0, 45, 90], np.array([-1.0, 1.0])),  # mirror about the vertical axis
    ],
)
def test_single_mirror_symmetries_about_an_offset_centre(symmetry, angles_deg, mirror):
    center = np.array([2.0, -1.0])
    p = S.polar_parametrisation(np.radians(angles_deg), symmetry, center=tuple(center))
    assert p.v.shape == (8, 5)
    target = np.array([1.2, 1.05, 0.9, 1.0, 1.1])  # no symmetry beyond the declared one
    res = S.synthesize(p, target, np.ones(5), tol=1e-10)
    rel = res.support - center
    # the supporting points are their own mirror image set, ordered counter-clockwise
    images = rel * mirror
    assert max(np.min(np.hypot(*(rel - q).T)) for q in images) < 1e-12
    assert np.all(np.diff(np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))) > 0)
    # scipy's periodic spline on the result: every point has the curvature of its free point
    kappa = scipy_node_curvature(*res.support.T)[0]
    owner = np.argmax(np.abs(p.v) + np.abs(p.w), axis=1)
    np.testing.assert_allclose(kappa, target[owner], atol=1e-9)
