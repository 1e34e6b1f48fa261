"""CBS through many real points, closed contours, end conditions, springs, bad input.

Independent reference for n points: the converged CBS is G2 with curvature linear in arc
length between real points (seed: "the whole section between any real points is a
Cornu spiral"), i.e. a chain of G1 Hermite clothoids whose curvatures agree at the real
points. We build that chain with pyclothoids' G1 Hermite solver and find the unknown
headings with scipy's fsolve - no planner.cbs code involved.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyclothoids import Clothoid
from scipy.optimize import fsolve

from planner import cbs
from planner.errors import ConvergenceError
from planner.geometry import Pose


def g2_reference(pts, h_start=None, h_end=None, closed=False, guess=None):
    """Heading, curvature at the points and total (length, energy) of the G2 clothoid chain.

    Open ends without a heading are natural (curvature 0 there)."""
    pts = np.asarray(pts, float)
    n = len(pts)
    spans = [(i, (i + 1) % n) for i in range(n if closed else n - 1)]

    def chain(heads):
        return [Clothoid.G1Hermite(*pts[i], heads[i], *pts[j], heads[j]) for i, j in spans]

    free = [
        i for i in range(n) if closed or not ((i == 0 and h_start is not None) or (i == n - 1 and h_end is not None))
    ]

    def heads_of(u):
        h = np.array(guess, float)
        h[free] = u
        return h

    def residual(u):
        cs = chain(heads_of(u))
        res = []
        for i in free:
            if not closed and i == 0:
                res.append(cs[0].KappaStart)
            elif not closed and i == n - 1:
                res.append(cs[-1].KappaStart + cs[-1].dk * cs[-1].length)
            else:
                a, b = cs[(i - 1) % len(cs)], cs[i % len(cs)]
                res.append(a.KappaStart + a.dk * a.length - b.KappaStart)
        return res

    u, info, ier, msg = fsolve(residual, np.asarray(guess, float)[free], full_output=True, xtol=1e-13)
    assert ier == 1, msg
    cs = chain(heads_of(u))
    L = sum(c.length for c in cs)
    E = sum(c.KappaStart**2 * c.length + c.KappaStart * c.dk * c.length**2 + c.dk**2 * c.length**3 / 3 for c in cs)
    kap = [c.KappaStart for c in cs] + ([] if closed else [cs[-1].KappaStart + cs[-1].dk * cs[-1].length])
    return heads_of(u), np.array(kap), L, E


PTS = np.array([[0, 0], [40, 25], [90, 10], [130, 45], [170, 30]], float)


def _chord_headings(pts):
    d = np.diff(pts, axis=0)
    a = np.arctan2(d[:, 1], d[:, 0])
    return np.concatenate([[a[0]], (a[:-1] + a[1:]) / 2, [a[-1]]])


@pytest.mark.parametrize("h0, h1", [(0.9, -0.4), (None, None), (None, 0.3)])
def test_open_spline_matches_g2_clothoid_chain(h0, h1):
    guess = _chord_headings(PTS)
    if h0 is not None:
        guess[0] = h0
    if h1 is not None:
        guess[-1] = h1
    heads, kap, L, E = g2_reference(PTS, h0, h1, guess=guess)
    r = cbs.solve(PTS, start_heading=h0, end_heading=h1)
    ri = r.real_indices
    assert np.array_equal(r.points[ri], PTS)  # exact interpolation
    assert np.allclose(np.cos(r.heading[ri] - heads), 1, atol=1e-12)
    assert np.allclose(r.curvature[ri], kap, atol=1e-9)
    assert r.length == pytest.approx(L, rel=1e-9)
    assert r.bending_energy == pytest.approx(E, rel=1e-8)
    assert r.start_condition == ("clamped" if h0 is not None else "natural")


def test_continuity_and_piecewise_linear_curvature():
    r = cbs.solve(PTS, start_heading=0.9, end_heading=-0.4)
    ri = r.real_indices
    ds = np.diff(r.s)
    slope = np.diff(r.curvature) / ds
    for a, b in zip(ri[:-1], ri[1:]):
        seg = slope[a:b]
        assert np.ptp(seg) < 1e-9 * max(1.0, np.max(np.abs(seg)))  # linear within a span
    # heading and curvature continuous at interior real points: one-sided extrapolations agree
    for i in ri[1:-1]:
        left = r.curvature[i - 1] + slope[i - 2] * ds[i - 1]
        right = r.curvature[i + 1] - slope[i + 1] * ds[i]
        assert left == pytest.approx(right, abs=1e-9)
        hl = r.heading[i - 1] + 0.5 * (r.curvature[i - 1] + r.curvature[i]) * ds[i - 1]
        hr = r.heading[i + 1] - 0.5 * (r.curvature[i] + r.curvature[i + 1]) * ds[i]
        assert hl == pytest.approx(hr, abs=1e-12)
    # the jump of dk/ds at a real point is the support force (nonzero in general)
    assert np.max(np.abs(np.diff(slope))) > 1e-6


def test_samples_are_self_consistent():
    """Positions integrate the headings; headings integrate the curvature."""
    r = cbs.solve(PTS, start_heading=0.9, end_heading=-0.4)
    ds = np.diff(r.s)
    dh = 0.5 * (r.curvature[:-1] + r.curvature[1:]) * ds
    assert np.allclose(np.diff(r.heading), dh, atol=1e-12)
    mid = 0.5 * (r.heading[:-1] + r.heading[1:])
    assert np.allclose(np.diff(r.x), np.cos(mid) * ds, atol=1e-3 * ds.max())
    assert np.allclose(np.diff(r.y), np.sin(mid) * ds, atol=1e-3 * ds.max())


def test_collinear_points_give_the_straight_line():
    pts = np.column_stack([np.linspace(0, 10, 6), np.linspace(0, 5, 6)])
    r = cbs.solve(pts)
    assert r.length == pytest.approx(math.hypot(10, 5), rel=1e-12)
    assert r.bending_energy == 0.0
    assert np.allclose(r.curvature, 0.0) and np.allclose(r.heading, math.atan2(5, 10))
    r = cbs.solve(pts, start_heading=math.atan2(5, 10), end_heading=math.atan2(5, 10), finish="cbs")
    assert r.bending_energy == pytest.approx(0.0, abs=1e-20)


@pytest.mark.parametrize("finish, rtol, krtol", [("clothoid", 1e-10, 1e-10), ("cbs", 1e-5, 3e-4)])
def test_points_on_circle_closed_give_the_circle(finish, rtol, krtol):
    """Exact with the clothoid finish; the seed's CBS (8 real points, ~40 imaginary ones at
    theta_max = pi/30) has pointwise curvature within 3e-4 and length/energy within 1e-5."""
    R, c = 50.0, np.array([3.0, -2.0])
    t = np.linspace(0, 2 * np.pi, 9)[:-1] + 0.3
    pts = c + R * np.column_stack([np.cos(t), np.sin(t)])
    r = cbs.solve(pts, closed=True, finish=finish)
    assert r.closed and r.start_condition == "periodic"
    assert np.allclose(r.curvature, 1 / R, rtol=krtol)
    assert np.allclose(np.hypot(r.x - c[0], r.y - c[1]), R, rtol=rtol)
    assert r.length == pytest.approx(2 * np.pi * R, rel=rtol)
    assert r.bending_energy == pytest.approx(2 * np.pi / R, rel=2 * rtol)
    assert r.total_turning == pytest.approx(2 * np.pi, abs=1e-9)
    assert (r.x[-1], r.y[-1]) == (r.x[0], r.y[0])


def test_closed_contour_matches_periodic_g2_chain():
    pts = np.array([[0, 0], [60, -10], [90, 30], [50, 70], [5, 45]], float)
    guess = np.array([-0.6, 0.5, 1.8, 3.0, 4.4])
    heads, kap, L, E = g2_reference(pts, closed=True, guess=guess)
    r = cbs.solve(pts, closed=True)
    assert np.allclose(r.curvature[r.real_indices], kap, atol=1e-9)
    assert r.length == pytest.approx(L, rel=1e-9)
    assert r.bending_energy == pytest.approx(E, rel=1e-8)


def test_closed_figure_eight_has_turning_number_zero():
    t = np.linspace(0, 2 * np.pi, 13)[:-1] + 0.1
    pts = np.column_stack([60 * np.sin(t), 30 * np.sin(2 * t)])
    heads, kap, L, E = g2_reference(pts, closed=True, guess=np.arctan2(np.cos(2 * t), np.cos(t)))
    r = cbs.solve(pts, closed=True)
    assert r.total_turning == pytest.approx(0.0, abs=1e-9)
    assert r.length == pytest.approx(L, rel=1e-9)
    assert r.bending_energy == pytest.approx(E, rel=1e-8)


def test_spiral_turning_more_than_360_degrees():
    t = np.linspace(0, 6 * np.pi, 40)
    pts = np.column_stack([(5 + 3 * t) * np.cos(t), (5 + 3 * t) * np.sin(t)])
    r = cbs.solve(pts)
    assert r.total_turning > 2 * np.pi * 2.8
    assert np.array_equal(r.points[r.real_indices], pts)
    guess = np.arctan2(np.gradient(pts[:, 1]), np.gradient(pts[:, 0]))
    guess = np.unwrap(guess)
    heads, kap, L, E = g2_reference(pts, guess=guess)
    assert r.length == pytest.approx(L, rel=1e-9)
    assert r.bending_energy == pytest.approx(E, rel=1e-7)


@pytest.mark.parametrize("back", [0.5, 0.05])
def test_hairpin_misalignment_near_180_degrees(back):
    pts = np.array([[0, 0], [10, 0], [0, back]])
    r = cbs.solve(pts)
    assert np.array_equal(r.points[r.real_indices], pts)
    assert r.total_turning > np.pi
    guess = np.array([-0.5, 1.5, 3.5])
    heads, kap, L, E = g2_reference(pts, guess=guess)
    assert r.length == pytest.approx(L, rel=1e-8)
    assert r.bending_energy == pytest.approx(E, rel=1e-7)


def test_zero_shear_end_condition():
    pts = PTS[:3]
    r = cbs.solve(pts, start_heading=0.2, end_condition="zero_shear")
    ri = r.real_indices
    assert r.end_condition == "zero_shear"
    slope = np.diff(r.curvature[ri[-2] :]) / np.diff(r.s[ri[-2] :])
    assert np.allclose(slope, 0.0, atol=1e-12)  # constant curvature last span
    assert abs(r.curvature[-1]) > 1e-4


def test_springs_recover_interpolation_and_smooth_noise():
    rng = np.random.default_rng(3)
    R = 50.0
    t = np.linspace(0, 2 * np.pi, 31)[:-1]
    noisy = R * np.column_stack([np.cos(t), np.sin(t)]) + rng.normal(0, 0.5, (30, 2))
    exact = cbs.solve(noisy, closed=True)
    # k -> inf gives interpolation back, with the offsets and the energy change ~ 1/k
    errs = []
    for k in (1e2, 1e4, 1e6):
        stiff = cbs.solve(noisy, closed=True, stiffness=k)
        errs.append((np.abs(stiff.fitted_points - noisy).max(), abs(stiff.bending_energy / exact.bending_energy - 1)))
    errs = np.array(errs)
    assert np.all(errs[0] > 1e-5) and np.all(errs[-1] < 1e-7)
    assert np.allclose(errs[:-1] / errs[1:], 100, rtol=0.05)
    soft = cbs.solve(noisy, closed=True, stiffness=1e-5)
    # fairing: the noisy interpolant has ~1.9x the circle's energy 2 pi / R; the soft
    # spring fit is back at the circle's, and its points moved toward the circle
    assert exact.bending_energy > 1.5 * 2 * np.pi / R
    assert soft.bending_energy == pytest.approx(2 * np.pi / R, rel=0.05)
    err_noisy = np.abs(np.hypot(*noisy.T) - R).max()
    err_fit = np.abs(np.hypot(*soft.fitted_points.T) - R).max()
    assert err_fit < 0.5 * err_noisy
    per_point = cbs.solve(noisy, closed=True, stiffness=np.full(30, 1e-5))
    assert per_point.bending_energy == pytest.approx(soft.bending_energy, rel=1e-9)


def spring_reference(measured, k, closed, guess, h0=None):
    """Limit of the CBS on elastic supports, built from pyclothoids: G1 Hermite clothoids
    through p_i = measured_i + u_i n(heading_i) (n the CCW normal), curvature continuous,
    and d kappa/ds jumping by the support force -k_i u_i at each point (seed eq. 11,
    P = -k W; zero outside an open end). Unknowns (heading_i, u_i) by scipy's fsolve.
    Open ends: natural, or clamped at the start when h0 is given."""
    measured = np.asarray(measured, float)
    n = len(measured)
    spans = [(i, (i + 1) % n) for i in range(n if closed else n - 1)]

    def geometry(z):
        h, u = z[:n].copy(), z[n:]
        if h0 is not None:
            h[0] = h0
        p = measured + u[:, None] * np.column_stack([-np.sin(h), np.cos(h)])
        return p, [Clothoid.G1Hermite(*p[i], h[i], *p[j], h[j]) for i, j in spans]

    def residual(z):
        _, cs = geometry(z)
        u = z[n:]
        res = []
        for i in range(n):
            left = cs[(i - 1) % len(cs)] if closed or i > 0 else None
            right = cs[i % len(cs)] if closed or i < n - 1 else None
            if left is not None and right is not None:
                res.append(left.KappaStart + left.dk * left.length - right.KappaStart)
            elif left is None:
                res.append(z[0] - h0 if h0 is not None else right.KappaStart)
            else:
                res.append(left.KappaStart + left.dk * left.length)
            jump = (right.dk if right else 0.0) - (left.dk if left else 0.0)
            res.append(1e4 * (jump + u[i] * k[i]) if np.isfinite(k[i]) else u[i])  # rows ~ O(1)
        return res

    z, _, ier, msg = fsolve(residual, np.concatenate([guess, np.zeros(n)]), full_output=True, xtol=1e-13)
    assert ier == 1 and np.max(np.abs(residual(z))) < 1e-10, msg
    p, cs = geometry(z)
    L = sum(c.length for c in cs)
    E = sum(c.KappaStart**2 * c.length + c.KappaStart * c.dk * c.length**2 + c.dk**2 * c.length**3 / 3 for c in cs)
    return p, L, E


@pytest.mark.parametrize("closed, h0", [(True, None), (False, None), (False, 0.2)])
def test_springs_match_independent_limit(closed, h0):
    rng = np.random.default_rng(8)
    if closed:
        t = np.linspace(0, 2 * np.pi, 13)[:-1]
        measured = 50 * np.column_stack([np.cos(t), np.sin(t)]) + rng.normal(0, 0.5, (12, 2))
        guess = t + np.pi / 2
    else:
        x = np.linspace(0, 100, 9)
        measured = np.column_stack([x, 0.002 * (x - 50) ** 2 + rng.normal(0, 0.5, 9)])
        guess = np.arctan(0.004 * (x - 50))
    k = np.full(len(measured), 0.001 if closed else 0.005)
    k[3] = np.inf  # one point held exactly
    p, L, E = spring_reference(measured, k, closed, guess, h0)
    r = cbs.solve(measured, closed=closed, stiffness=k, start_heading=h0)
    assert np.allclose(r.fitted_points, p, atol=1e-9)
    # held: its offset is the rounding of the banded LAPACK solve (~1e-23 mm here), not 0
    np.testing.assert_allclose(r.fitted_points[3], measured[3], rtol=0, atol=1e-12 * np.abs(measured).max())
    assert np.max(np.abs(p - measured)) > 0.1  # the springs did give way
    assert np.allclose(r.points[r.real_indices], p, atol=1e-9)
    assert r.length == pytest.approx(L, rel=1e-10)
    assert r.bending_energy == pytest.approx(E, rel=1e-8)


def test_report_fields():
    r = cbs.solve(PTS, start_heading=0.9, end_heading=-0.4)
    assert isinstance(r, cbs.CBSResult)
    assert r.info["iterations"] == r.iterations and r.info["bending_energy"] == r.bending_energy
    assert r.max_w < 1e-3 * 50.1 and r.imaginary_points >= 0
    assert len(r.real_indices) == len(PTS) and r.real_indices[0] == 0 and r.real_indices[-1] == len(r.s) - 1
    assert r.label == "CBS" and r.finish == "clothoid"


def test_pose_input_and_heading_override():
    a = cbs.solve([Pose(0, 0, 0.3), Pose(50, 20, -0.2), Pose(100, 0, 0.1)])
    b = cbs.solve([[0, 0], [50, 20], [100, 0]], start_heading=0.3, end_heading=0.1)
    assert a.length == pytest.approx(b.length, rel=1e-13)
    c = cbs.solve([Pose(0, 0, 0.3), Pose(100, 0, 0.1)], start_heading=0.0, end_heading=0.0)
    assert c.bending_energy == pytest.approx(0.0, abs=1e-20)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(points=[[0, 0]]), "at least 2"),
        (dict(points=[[0, 0], [0, 0], [1, 1]]), "coincide"),
        (dict(points=[[0, 0], [np.nan, 1]]), "finite"),
        (dict(points=[[0, 0], [1, 0], [0, 1]], closed=True, start_heading=0.0), "closed"),
        (dict(points=[Pose(0, 0), Pose(1, 0), Pose(0, 1)], closed=True), "closed"),
        (dict(points=[[0, 0], [1, 0]], start_condition="clamped"), "heading"),
        (dict(points=[[0, 0], [1, 0]], start_condition="free"), "start_condition"),
        (dict(points=[[0, 0], [1, 0]], start_condition="zero_shear", end_condition="zero_shear"), "zero_shear"),
        (dict(points=[[0, 0], [1, 0]], stiffness=-1.0), "stiffness"),
        (dict(points=[[0, 0], [1, 0]], stiffness=[1.0, 2.0, 3.0]), "stiffness"),
        (dict(points=[[0, 0], [1, 0]], start_heading=math.inf), "finite"),
        (dict(points=[[0, 0], [1, 0]], finish="bezier"), "finish"),
        (dict(points=[Pose(0, 0, 0.0), (1.0, 2.0)]), "mixture"),
        (dict(points=[[0, 0], [1, 0]], max_iter=-1), "max_iter"),
        (dict(points=[[0, 0], [1, 0]], max_turn=2.0), "max_turn"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        cbs.solve(**kwargs)


def test_non_convergence_raises_with_iterations_and_residual():
    with pytest.raises(ConvergenceError) as err:
        cbs.solve([Pose(0, 0, 1.5), Pose(100, 0, -1.2)], finish="cbs", max_iter=1)
    assert err.value.iterations == 1 and err.value.residual > 1e-10 * 100
    with pytest.raises(ConvergenceError, match="max_points"):
        cbs.solve([Pose(0, 0, 1.5), Pose(100, 0, -1.2)], max_points=5)


def test_hard_zigzags_solve_correctly_or_raise():
    """Random points in a square (hairpins at most points; the seed's fixed-point iteration
    runs away on some). Every returned curve must interpolate and be G2 - checked on the
    samples - and every failure must be a ConvergenceError with iterations and residual."""
    rng = np.random.default_rng(11)
    solved = failed = 0
    for _ in range(40):
        pts = rng.uniform(-100, 100, (int(rng.integers(6, 12)), 2))
        try:
            r = cbs.solve(pts, start_heading=rng.uniform(-3, 3), end_heading=rng.uniform(-3, 3))
        except ConvergenceError as err:
            assert err.iterations >= 0 and err.residual > 0
            failed += 1
            continue
        solved += 1
        ri = r.real_indices
        assert np.allclose(r.points[ri], pts, atol=1e-9)
        ds = np.diff(r.s)
        slope = np.diff(r.curvature) / ds
        for i in ri[1:-1]:  # curvature continuous: one-sided linear extrapolations agree
            left = r.curvature[i - 1] + slope[i - 2] * ds[i - 1]
            right = r.curvature[i + 1] - slope[i + 1] * ds[i]
            assert left == pytest.approx(right, abs=1e-8 * max(1.0, np.abs(r.curvature).max()))
        mid = 0.5 * (r.heading[:-1] + r.heading[1:])  # positions follow the headings
        assert np.allclose(np.diff(r.x), np.cos(mid) * ds, atol=1e-3 * ds.max())
    assert solved > 25 and failed >= 1
