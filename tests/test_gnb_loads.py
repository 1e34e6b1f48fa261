"""GNB end conditions and loads: cantilever under its own weight (small-load beam formula,
large deflection vs the shooting reference), pinned end, extensible wire (EF), normal
pressure, and EI per element."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rod_shooting as rs

from planner import gnb
from planner.geometry import Pose


def test_cantilever_small_load_matches_beam_formula() -> None:
    w, L, EI = 1e-4, 2.0, 3.0
    r = gnb.solve(Pose(0, 0, 0), None, L, EI, end_condition="free", gravity=(0, -w))
    tip = w * L**4 / (8 * EI)
    assert -r.y[-1] == pytest.approx(tip, rel=1e-6)
    # reactions: the gripper holds the weight and the moment w L²/2
    np.testing.assert_allclose(r.force, [0.0, w * L], atol=1e-15)
    assert r.moment == pytest.approx(w * L**2 / 2, rel=1e-6)
    assert abs(r.end_moment) < 1e-14 and np.max(np.abs(r.end_force)) < 1e-14


@pytest.mark.parametrize("load", [3.0, 10.0, 30.0])
def test_cantilever_large_deflection_matches_shooting(load: float) -> None:
    L, EI = 100.0, 2.0
    w = load * EI / L**3
    start = Pose.from_degrees(0, 0, 20)
    r = gnb.solve(start, None, L, EI, end_condition="free", gravity=(0, -w))
    # shooting guess from statics: n(0) = (0, −wL) exactly, m(0) at half the rigid value
    ref = rs.solve_free(
        (0, 0, start.heading), L, EI, f=(0, -w), guess=(-0.25 * w * L**2 * math.cos(start.heading), 0.0, -w * L)
    )
    assert math.hypot(r.x[-1] - ref.x[-1], r.y[-1] - ref.y[-1]) < 1e-6 * L
    assert r.heading[-1] == pytest.approx(ref.theta[-1], abs=1e-6)
    assert r.bending_energy == pytest.approx(ref.quality, rel=1e-6)
    assert r.stable


def test_clamped_wire_with_weight_matches_shooting() -> None:
    s, e, L = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90), 300.0
    f = (0.0, -20.0 / L**3)
    r = gnb.solve(s, e, L, gravity=f)
    ref = rs.solve_clamped((0, 0, s.heading), (150, 0, e.heading), L, f=f, end_theta=r.heading[-1])
    assert r.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    x, y, _, _ = r.at(ref.s)
    assert np.max(np.hypot(x - ref.x, y - ref.y)) < 1e-6 * L
    # balance: the forces the two grippers apply to the wire carry its weight
    np.testing.assert_allclose(r.force + r.end_force, [0.0, -f[1] * L], rtol=1e-9, atol=1e-15)


def test_pinned_end_matches_shooting_and_has_no_moment() -> None:
    s, e, L = Pose.from_degrees(0, 0, 60), Pose.from_degrees(120, 30, 0), 200.0
    r = gnb.solve(s, e, L, end_condition="pinned")
    ref = rs.solve_clamped(
        (0, 0, s.heading), (120, 30, r.heading[-1]), L, pinned=True, guess=(-r.moment, -r.force[0], -r.force[1])
    )
    assert abs(r.end_moment) < 1e-12 and abs(r.curvature[-1]) < 1e-12
    assert (r.x[-1], r.y[-1]) == pytest.approx((120, 30), abs=1e-9)
    assert r.heading[-1] == pytest.approx(ref.theta[-1], abs=1e-6)
    assert r.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    assert r.stable
    # releasing the moment can only lower the energy (clamped at the pinned solution's heading = same)
    clamped = gnb.solve(s, Pose(120, 30, 0), L)
    assert r.bending_energy <= clamped.bending_energy


def test_extensible_straight_wire_stretches_by_hooke() -> None:
    EF, L, d = 50.0, 100.0, 101.0
    r = gnb.solve(Pose(0, 0, 0), Pose(d, 0, 0), L, EF=EF)
    tension = EF * (d / L - 1.0)
    np.testing.assert_allclose(r.axial_force, tension, rtol=1e-9)
    assert r.length == pytest.approx(d, rel=1e-12) and r.bending_energy < 1e-20


def test_extensible_wire_tends_to_inextensible() -> None:
    s, e = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)
    E_inf = gnb.solve(s, e, 240.0).bending_energy
    gaps = [abs(gnb.solve(s, e, 240.0, EF=EF).bending_energy - E_inf) for EF in (1e2, 1e3, 1e4)]
    assert gaps[0] > 0 and gaps[1] / gaps[0] == pytest.approx(0.1, rel=0.05)
    assert gaps[2] / gaps[1] == pytest.approx(0.1, rel=0.05)
    w = gnb.solve(s, e, 240.0, EF=1e2)
    # deformed length = ∫ (1 + N/EF) ds0 (trapezoid on 128 elements)
    assert w.length == pytest.approx(240.0 * (1 + np.mean(w.axial_force) / 1e2), rel=1e-4)


def test_pressure_keeps_the_semicircle_with_hoop_force() -> None:
    """Uniform normal pressure on a circular arc: n = N t with N κ = P (N = P R)."""
    s, e = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)
    P = 1e-3
    r = gnb.solve(s, e, 75 * math.pi, pressure=P)
    np.testing.assert_allclose(r.curvature, -1 / 75, rtol=1e-7)
    np.testing.assert_allclose(r.axial_force, -75 * P, rtol=1e-7)
    nodes_axial = r.nodes[:, 4] * np.cos(r.nodes[:, 2]) + r.nodes[:, 5] * np.sin(r.nodes[:, 2])
    np.testing.assert_allclose(nodes_axial, -75 * P, rtol=1e-9)
    np.testing.assert_allclose(r.shear_force, 0.0, atol=1e-10)


def test_pressure_large_deflection_matches_shooting() -> None:
    s, e, L = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90), 300.0
    P = 5.0 / L**3
    r = gnb.solve(s, e, L, pressure=P)
    ref = rs.solve_clamped((0, 0, s.heading), (150, 0, e.heading), L, P=P, end_theta=r.heading[-1])
    assert r.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    x, y, _, _ = r.at(ref.s)
    assert np.max(np.hypot(x - ref.x, y - ref.y)) < 1e-6 * L


def test_stiffness_per_element_small_load_unit_load_method() -> None:
    """Stepped cantilever, small uniform load: tip deflection ∫ w (L − s)³ / (2 EI(s)) ds."""
    n, L, w = 128, 1.0, 1e-5
    EI = np.where(np.arange(n) < n // 2, 4.0, 1.0)
    r = gnb.solve(Pose(0, 0, 0), None, L, EI, end_condition="free", gravity=(0, -w), elements=n)
    s0 = np.arange(n) * L / n
    s1 = s0 + L / n
    tip = np.sum(w * ((L - s0) ** 4 - (L - s1) ** 4) / (8 * EI))
    assert -r.y[-1] == pytest.approx(tip, rel=1e-6)


def test_uniform_stiffness_array_equals_scalar() -> None:
    s, e = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)
    a = gnb.solve(s, e, 240.0, EI=2.5)
    b = gnb.solve(s, e, 240.0, EI=np.full(gnb.DEFAULT_ELEMENTS, 2.5))
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)
    np.testing.assert_allclose(a.force, b.force, rtol=1e-12)
