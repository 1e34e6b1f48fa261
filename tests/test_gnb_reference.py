"""GNB against the independent shooting reference (tests/rod_shooting.py) on 20 clamped–clamped
configurations: lengths 1.02× to 3× the gripper distance, total turning up to 360°.

Each reference is the shooting root found from its own initial guess (discrete SLSQP
elastica) on the end-heading branch the test names (chord-relative turning + winding·2π,
computed here, not by planner.gnb). Where the configuration is symmetric, the reference's
twins (half turn about the chord's midpoint, mirrors in the chord and its bisector, each
re-shot: tests/twin_reference.py) have the same energy, and GNB must return the one its
stated twin rule names — not whichever twin the reference's own start happened to find.
Checks: energy to 1e-7 relative, shape to 1e-6·L, gripper reactions, and the stability
verdict against the conjugate-point test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import rod_shooting as rs
import twin_reference

from planner import gnb
from planner.geometry import Pose

# (start x, y, deg), (end x, y, deg), length / distance, winding
CASES = [
    ((0, 0, 90), (150, 0, -90), 1.6, 0),
    ((0, 0, 90), (150, 0, -90), 3.0, 0),
    ((0, 0, 60), (150, 0, -60), 1.1, 0),
    ((0, 0, 0), (100, 0, 0), 1.02, 0),
    ((0, 0, 0), (100, 0, 0), 3.0, 0),
    ((0, 0, 30), (100, 20, -10), 1.3, 0),
    ((0, 0, 60), (150, 150, 60), 1.4, 0),
    ((0, 0, 0), (100, 0, 180), 1.5, 0),
    ((0, 0, 0), (100, 0, 90), 2.0, 0),
    ((0, 0, 0), (80, 0, 270), 2.5, 0),
    ((0, 0, 0), (0, 50, 300), 3.0, 0),
    ((10, -5, 45), (60, 40, -135), 1.8, 0),
    ((0, 0, -120), (50, 0, 120), 2.2, 0),
    ((0, 0, 0), (100, 0, 0), 2.0, 1),
    ((0, 0, 10), (100, 0, -10), 1.02, 0),
    ((0, 0, -100), (60, 30, 100), 1.7, 0),
    ((0, 0, 90), (0, 100, -80), 1.8, 0),
    ((0, 0, 0), (30, 0, 0), 3.0, 1),
    ((5, 5, 20), (70, -30, 200), 1.9, 0),
    ((0, 0, 0), (40, 40, 0), 1.05, 0),
]


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _end_heading(s: Pose, e: Pose, winding: int) -> float:
    """Unwrapped end heading: each heading measured from the chord in (−π, π], plus turns."""
    chord = math.atan2(e.y - s.y, e.x - s.x)
    return s.heading + _wrap(e.heading - chord) - _wrap(s.heading - chord) + 2 * math.pi * winding


def test_cases_cover_the_required_range() -> None:
    ratios = [c[2] for c in CASES]
    assert len(CASES) >= 20 and min(ratios) <= 1.02 and max(ratios) >= 3.0
    turning = [
        abs(_end_heading(Pose.from_degrees(*a), Pose.from_degrees(*b), w) - math.radians(a[2])) for a, b, _, w in CASES
    ]
    assert max(turning) > math.radians(270)


@pytest.mark.slow
@pytest.mark.parametrize("a,b,ratio,winding", CASES)
def test_gnb_matches_shooting(a, b, ratio, winding) -> None:
    s, e = Pose.from_degrees(*a), Pose.from_degrees(*b)
    L = ratio * s.distance_to(e)
    th_end = _end_heading(s, e, winding)
    ends = (s.x, s.y, s.heading), (e.x, e.y, e.heading)
    found = rs.solve_clamped(*ends, L, end_theta=th_end)
    ref = twin_reference.by_rule(twin_reference.twins(found, *ends, L, th_end), L)
    w = gnb.solve(s, e, L, winding=winding)
    assert w.heading[-1] == pytest.approx(th_end, abs=1e-9)
    assert w.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    x, y, _, _ = w.at(ref.s)
    assert np.max(np.hypot(x - ref.x, y - ref.y)) < 1e-6 * L
    # reactions: the start gripper applies −n(0), −m(0); the end gripper n(L), m(L)
    f_scale = 1.0 / L**2
    np.testing.assert_allclose(w.force, [-ref.nx[0], -ref.ny[0]], atol=1e-5 * f_scale * 100)
    np.testing.assert_allclose(w.end_force, [ref.nx[-1], ref.ny[-1]], atol=1e-5 * f_scale * 100)
    assert w.moment == pytest.approx(-ref.m[0], abs=1e-5 / L * 10)
    assert w.end_moment == pytest.approx(ref.m[-1], abs=1e-5 / L * 10)
    assert w.stable == ref.stable


# Cold starts on long wires with several stable equilibria, found by random sweeps (3,000
# and 8,000 solves; 150 against the shooting reference): with the first stable Ritz
# stationary point as the start, Newton stalled on the first five and landed on a branch
# 23–96 % above the shooting reference's energy on the other seven. The default start is
# now the stable Ritz stationary point of least potential. (start, end, length, load:
# None / "pinned" / weight per length.)
BRANCHES = [
    (
        (0.0, 0.0, -0.8148972764085172),
        (76.03449077856607, -64.95195310415347, -0.955176211351525),
        164.6542007661366,
        None,
    ),
    (
        (0.0, 0.0, 1.786244293189399),
        (3.535250090733224, 99.93749049678989, 2.1303297508027264),
        195.02997375373837,
        None,
    ),
    (
        (0.0, 0.0, -2.3628459930924315),
        (-28.937219445663104, -95.7216659422178, -2.4169705383919733),
        180.2805555092077,
        None,
    ),
    (
        (0.0, 0.0, -2.6750597957882842),
        (-82.66771150072911, -56.26765923007834, -2.0039550487083444),
        132.88911868578012,
        "pinned",
    ),
    (
        (0.0, 0.0, 1.3111516622617287),
        (39.89822997483756, 91.69586274677269, 1.3659633439590255),
        143.616262679185,
        6.094596701364084e-06,
    ),
    (
        (0.0, 0.0, -2.700318210804254),
        (-54.77784700597039, -83.66234205059348, -1.998962437517886),
        268.49749399731763,
        None,
    ),
    (
        (0.0, 0.0, -3.0502585103868385),
        (-91.32655742760285, 40.736469022520325, -2.6023333040559584),
        269.7607262873539,
        None,
    ),
    (
        (0.0, 0.0, -2.7506794761844877),
        (-95.82623611217703, -28.58902713583131, -2.4937965062372744),
        238.00276423148122,
        None,
    ),
    (
        (0.0, 0.0, 1.4094797995112787),
        (-35.74654348635816, 93.39263690879439, 2.3388668535882084),
        200.876071542424,
        "pinned",
    ),
    (
        (0.0, 0.0, 0.14136386716224525),
        (72.65061316673328, 68.71599818453983, 2.4936622774320947),
        288.0814601506575,
        "pinned",
    ),
    (
        (0.0, 0.0, 1.6559992647375505),
        (45.75444256971305, 88.9186762448409, -0.24420152908262827),
        196.058644489285,
        "pinned",
    ),
    (
        (0.0, 0.0, 2.4338710167978572),
        (-90.8320409698472, 41.827506897399466, -1.1095620620894056),
        218.92620679592562,
        "pinned",
    ),
]


@pytest.mark.slow
@pytest.mark.parametrize("a,b,L,load", BRANCHES)
def test_cold_start_reaches_the_shooting_equilibrium_among_several(a, b, L, load) -> None:
    s, e = Pose(*a), Pose(*b)
    th_end = _end_heading(s, e, 0)
    pinned = load == "pinned"
    weight = (0.0, -load) if isinstance(load, float) else (0.0, 0.0)
    ref = rs.solve_clamped((s.x, s.y, s.heading), (e.x, e.y, e.heading), L, f=weight, end_theta=th_end, pinned=pinned)
    w = gnb.solve(s, e, L, **({"end_condition": "pinned"} if pinned else {"gravity": weight}))
    if not pinned:
        assert w.heading[-1] == pytest.approx(th_end, abs=1e-9)
        assert ref.stable  # (its conjugate-point test is for clamped ends)
    assert w.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    x, y, _, _ = w.at(ref.s)
    assert np.max(np.hypot(x - ref.x, y - ref.y)) < 1e-6 * L
    assert w.stable
