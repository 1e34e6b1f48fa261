"""Stability under a normal pressure (a follower load, conservative with both end positions
held): the load-stiffness term of planner.gnb._stability against Timoshenko's closed form for
the buckling of a clamped circular arch, the shooting reference's conjugate-point test, and
a fine direct evaluation of the second variation of the pressure's potential."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rod_shooting as rs
from scipy.integrate import cumulative_trapezoid
from scipy.optimize import brentq

from planner import gnb
from planner.geometry import Pose
from planner.gnb._stability import _follower_pressure

R = 100.0


def _arch(half_angle: float) -> tuple[Pose, Pose, float]:
    """A clamped circular arch of radius R over the top of the circle (turning clockwise)."""
    a = half_angle
    start = Pose(R * math.cos(math.pi / 2 + a), R * math.sin(math.pi / 2 + a), a)
    end = Pose(R * math.cos(math.pi / 2 - a), R * math.sin(math.pi / 2 - a), -a)
    return start, end, 2 * a * R


def _timoshenko(half_angle: float) -> float:
    """Critical uniform pressure p R³/EI = k² − 1 of a clamped arch (antisymmetric mode),
    k the smallest root > 1 of k tan α cot kα = 1 (Timoshenko & Gere, Theory of Elastic
    Stability, §7.5); for α = 90° the root is kα = 3π/2."""
    a = half_angle
    if math.isclose(a, math.pi / 2):
        return 8.0
    f = lambda k: k * math.tan(a) / math.tan(k * a) - 1.0  # noqa: E731
    k = np.linspace(1.0001, 2 * math.pi / a, 8001)
    v = np.array([f(x) for x in k])
    i = next(i for i in range(len(k) - 1) if v[i] * v[i + 1] < 0 and abs(v[i]) < 50 and abs(v[i + 1]) < 50)
    return brentq(f, k[i], k[i + 1]) ** 2 - 1.0


@pytest.mark.parametrize("degrees", [30, 60, 90, 120])
def test_critical_pressure_of_a_clamped_arch_is_timoshenkos(degrees: int) -> None:
    s, e, L = _arch(math.radians(degrees))
    closed_form = _timoshenko(math.radians(degrees))
    margin = lambda p: gnb.solve(s, e, L, pressure=p / R**3).stability_margin  # noqa: E731
    critical = brentq(margin, 0.8 * closed_form, 1.2 * closed_form, xtol=1e-9)
    assert critical == pytest.approx(closed_form, rel=1e-4)
    # the same forces held fixed in direction would give another answer (19.59 at 60°)
    assert gnb.solve(s, e, L, pressure=1.02 * closed_form / R**3).stable is False


@pytest.mark.parametrize("p", [18.0, 18.3])
def test_verdict_near_the_critical_pressure_agrees_with_the_conjugate_point_test(p: float) -> None:
    s, e, L = _arch(math.radians(60))  # critical 18.138
    w = gnb.solve(s, e, L, pressure=p / R**3)
    ref = rs.solve_clamped(
        (s.x, s.y, s.heading),
        (e.x, e.y, e.heading),
        L,
        P=p / R**3,
        end_theta=float(w.heading[-1]),
        guess=(-w.moment, -w.force[0], -w.force[1]),
    )
    assert ref.quality == pytest.approx(w.bending_energy, rel=1e-9)
    assert w.stable is ref.stable is (p < 18.138)


def test_pressure_term_converges_to_the_fine_second_variation() -> None:
    """ηᵀ D η on refining grids against −P δ²A − 2P ∫ν·r₂ − ½P ∫η² r_L × t evaluated on a
    fine mesh (δ²A by central differences of the area ½∫ r × t) for a smooth η."""
    s0, e0, L = _arch(math.radians(60))
    w = gnb.solve(s0, e0, L, pressure=17.0 / R**3)
    n = w.elements
    sn = np.linspace(0.0, 1.0, n + 1)
    th, xn, yn = w.nodes[:, 2], (w.nodes[:, 0] - s0.x) / L, (w.nodes[:, 1] - s0.y) / L
    P = 17.0 / R**3 * L**3
    eta = lambda u: np.sin(2 * np.pi * u) + 0.3 * np.sin(np.pi * u)  # noqa: E731
    values = []
    for step in (4, 2, 1):
        m = n // step - 1
        D = _follower_pressure(sn[::step], th[::step], xn[::step], yn[::step], 1, m, P)
        sg = sn[::step]
        W = np.zeros(len(sg))
        W[:-1] += 0.5 * np.diff(sg)
        W[1:] += 0.5 * np.diff(sg)
        v = np.sqrt(W[1 : m + 1]) * eta(sg[1 : m + 1])
        values.append(v @ D @ v)
    sf = np.linspace(0.0, 1.0, 40001)
    thf, ef = np.interp(sf, sn, th), eta(sf)

    def area(eps: float) -> float:
        t = thf + eps * ef
        x, y = cumulative_trapezoid(np.cos(t), sf, initial=0), cumulative_trapezoid(np.sin(t), sf, initial=0)
        return 0.5 * np.trapezoid(x * np.sin(t) - y * np.cos(t), sf)

    d2A = (area(1e-4) - 2 * area(0.0) + area(-1e-4)) / 1e-8
    t = np.array([np.cos(thf), np.sin(thf)])
    r2 = -0.5 * np.array(
        [cumulative_trapezoid(ef**2 * t[0], sf, initial=0), cumulative_trapezoid(ef**2 * t[1], sf, initial=0)]
    )
    dead = np.trapezoid(-np.sin(thf) * r2[0] + np.cos(thf) * r2[1], sf)
    x0, y0 = cumulative_trapezoid(t[0], sf, initial=0), cumulative_trapezoid(t[1], sf, initial=0)
    end_term = np.trapezoid(ef**2 * (x0[-1] * t[1] - y0[-1] * t[0]), sf)
    fine = -P * d2A - 2 * P * dead - 0.5 * P * end_term
    errors = np.abs(np.array(values) - fine)
    assert errors[-1] < 1e-3 * abs(fine)
    assert errors[0] / errors[1] > 3.0 and errors[1] / errors[2] > 3.0  # second order
