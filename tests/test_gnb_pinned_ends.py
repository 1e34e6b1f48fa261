"""Pinned starts (``gnb.solve(start_condition="pinned")``): position held, moment free, like a
pinned end. Checked against closed forms — Euler's pinned–pinned elastica (elliptic
integrals) and the second variation of straight wires under tension — against the shooting
reference, and against the reversed problem (a pinned start is a pinned end read backwards).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import rod_shooting as rs
import second_variation as sv
from scipy.optimize import brentq
from scipy.special import ellipe, ellipj, ellipk

from planner import gnb
from planner.errors import InputError
from planner.geometry import Pose


def _euler_elastica(d: float, L: float) -> dict[str, float]:
    """Pinned–pinned first-mode elastica of length L with its ends d apart (EI = 1):
    k = sin(α/2) from d/L = 2E(k)/K(k) − 1, end angle α to the chord, axial thrust
    P = (2K/L)², deflection k L / K, ∫κ² ds = 16 K (E − (1 − k²) K) / L."""

    def chord(k: float) -> float:
        return 2.0 * ellipe(k * k) / ellipk(k * k) - 1.0 - d / L

    k = brentq(chord, 1e-9, 0.9)
    K, E = ellipk(k * k), ellipe(k * k)
    return {
        "k": k,
        "alpha": 2.0 * math.asin(k),
        "thrust": (2.0 * K / L) ** 2,
        "deflection": k * L / K,
        "energy": 16.0 * K * (E - (1.0 - k * k) * K) / L,
    }


def _move(p: Pose, phi: float, tx: float, ty: float) -> Pose:
    c, s = math.cos(phi), math.sin(phi)
    return Pose(tx + c * p.x - s * p.y, ty + s * p.x + c * p.y, p.heading + phi)


@pytest.mark.parametrize("ratio", [1.1, 1.5, 3.0])
@pytest.mark.parametrize("side", [1, -1])
def test_pinned_pinned_wire_is_eulers_elastica(ratio: float, side: int) -> None:
    d, phi, tx, ty = 100.0, 0.6, 20.0, -7.0
    L = ratio * d
    ref = _euler_elastica(d, L)
    # the poses' headings only shape the cold start: a guess that bends to the chosen side
    start, end = _move(Pose(0, 0, side * 0.5), phi, tx, ty), _move(Pose(d, 0, -side * 0.5), phi, tx, ty)
    w = gnb.solve(start, end, L, start_condition="pinned", end_condition="pinned")
    assert w.start_condition == "pinned" and w.end_condition == "pinned"
    assert w.bending_energy == pytest.approx(ref["energy"], rel=1e-7)
    assert w.heading[0] - phi == pytest.approx(side * ref["alpha"], abs=1e-7)
    assert w.heading[-1] - phi == pytest.approx(-side * ref["alpha"], abs=1e-7)
    assert w.moment == pytest.approx(0.0, abs=1e-12) and w.end_moment == pytest.approx(0.0, abs=1e-12)
    # both grippers push along the chord with Euler's thrust
    chord = np.array([math.cos(phi), math.sin(phi)])
    np.testing.assert_allclose(w.force, ref["thrust"] * chord, rtol=1e-6, atol=1e-9 * ref["thrust"])
    np.testing.assert_allclose(w.end_force, -ref["thrust"] * chord, rtol=1e-6, atol=1e-9 * ref["thrust"])
    lateral = -(w.x - start.x) * chord[1] + (w.y - start.y) * chord[0]
    assert np.ptp(lateral) == pytest.approx(ref["deflection"], abs=1e-6 * L)
    assert side * lateral[len(lateral) // 2] > 0.0  # bent to the side asked for
    assert w.stable


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [1.1, 3.0])
def test_pinned_pinned_margin_is_the_second_variation_of_the_closed_form_elastica(ratio: float) -> None:
    """The reference margin from the exact elastica: sin(θ/2) = k sn(K − λs), λ = 2K/L,
    axial force −P cos θ (tests/second_variation.py on 4096 intervals)."""
    d = 100.0
    L = ratio * d
    ref = _euler_elastica(d, L)
    k, lam = ref["k"], math.sqrt(ref["thrust"])
    s = np.linspace(0.0, L, 4097)
    sn = ellipj(ellipk(k * k) - lam * s, k * k)[0]
    theta = 2.0 * np.arcsin(k * sn)
    reference, reference_error = sv.margin(
        s, theta, np.full_like(s, -ref["thrust"]), np.zeros_like(s), 1.0, clamped_start=False, end="pinned"
    )
    w = gnb.solve(Pose(0, 0, 0.5), Pose(d, 0, -0.5), L, start_condition="pinned", end_condition="pinned")
    assert reference_error < 0.1 * w.stability_error
    assert abs(w.stability_margin - reference) <= w.stability_error
    assert w.stable


@pytest.mark.parametrize(
    "start_condition, end_condition, k",
    [
        ("pinned", "pinned", math.pi),
        ("clamped", "clamped", 2 * math.pi),
        ("pinned", "clamped", 4.493409457909064),
        ("clamped", "pinned", 4.493409457909064),
    ],
)
def test_straight_wire_in_tension_has_the_closed_form_margin(
    start_condition: str, end_condition: str, k: float
) -> None:
    """An extensible wire pulled straight: δ²Π = ∫ (EI η'² + N η²) with η free at a pinned end,
    zero at a clamped one, ∫ η = 0 — smallest eigenvalue (k/ℓ)² EI + N: k = π pinned–pinned,
    2π clamped–clamped, the root of tan k = k (4.4934) clamped at one end only."""
    L, d, EF = 100.0, 100.5, 1e3
    w = gnb.solve(Pose(0, 0, 0), Pose(d, 0, 0), L, EF=EF, start_condition=start_condition, end_condition=end_condition)
    ell = w.s[-1] - w.s[0]
    N = float(np.mean(w.axial_force))
    assert N == pytest.approx(EF * (d / L - 1.0), rel=1e-9) and ell == pytest.approx(d, rel=1e-12)
    closed_form = k**2 + N * ell**2
    assert abs(w.stability_margin - closed_form) <= w.stability_error
    assert w.stability_error < 1e-7 * closed_form
    # the finite-element reference of the other tests agrees with the closed form too
    reference, reference_error = sv.margin(
        w.s, w.heading, w.axial_force, np.zeros_like(w.s), 1.0, start_condition == "clamped", end_condition
    )
    assert abs(reference - closed_form) <= reference_error < 1e-7 * closed_form


@pytest.mark.slow
@pytest.mark.parametrize(
    "a, b, L, end_condition",
    [
        ((0, 0, 20), (80, 30, 0), 130.0, "pinned"),
        ((5, -5, -40), (60, 50, 70), 140.0, "clamped"),
        ((0, 0, 90), (150, 0, -90), 240.0, "clamped"),
    ],
)
def test_pinned_start_matches_the_shooting_reference(a, b, L, end_condition) -> None:
    s, e = Pose.from_degrees(*a), Pose.from_degrees(*b)
    w = gnb.solve(s, e, L, start_condition="pinned", end_condition=end_condition)
    ref = rs.solve_clamped(
        (s.x, s.y, s.heading),
        (e.x, e.y, e.heading),
        L,
        end_theta=float(w.heading[-1]),
        guess=(w.heading[0], -w.force[0], -w.force[1]),
        pinned=end_condition == "pinned",
        pinned_start=True,
    )
    assert ref.m[0] == 0.0
    assert w.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    x, y, _, _ = w.at(ref.s)
    assert np.max(np.hypot(x - ref.x, y - ref.y)) < 1e-6 * L
    np.testing.assert_allclose(w.force, [-ref.nx[0], -ref.ny[0]], atol=1e-7 / L)
    assert w.heading[0] == pytest.approx(ref.theta[0], abs=1e-7)
    if end_condition == "clamped":
        assert w.end_moment == pytest.approx(ref.m[-1], abs=1e-7)


@pytest.mark.parametrize(
    "end_condition, load",
    [("clamped", {"gravity": (1e-4, -3e-4)}), ("pinned", {"gravity": (1e-4, -3e-4)}), ("clamped", {"pressure": 2e-5})],
)
def test_a_pinned_start_is_the_reversed_pinned_end(end_condition: str, load: dict[str, object]) -> None:
    """solve(A, B, start pinned, end X) equals solve(B', A', start X, end pinned) read
    backwards (B', A': the poses turned by π; EI reversed; the same weight, the pressure
    reversed with the direction of travel): the same wire, reactions, energy and stability
    margin."""
    A, B, L = Pose(10, 5, 0.4), Pose(90, 40, -0.3), 130.0
    EI = np.linspace(1.0, 2.5, 128) ** 2
    reversed_load = {k: (-v if k == "pressure" else v) for k, v in load.items()}
    w = gnb.solve(A, B, L, EI, start_condition="pinned", end_condition=end_condition, **load)
    turn = lambda p: Pose(p.x, p.y, p.heading + math.pi)  # noqa: E731
    r = gnb.solve(turn(B), turn(A), L, EI[::-1], start_condition=end_condition, end_condition="pinned", **reversed_load)
    np.testing.assert_allclose(r.points[::-1], w.points, atol=1e-9 * L)
    np.testing.assert_allclose(np.cos(r.heading[::-1] - math.pi - w.heading), 1.0, atol=1e-12)
    assert r.bending_energy == pytest.approx(w.bending_energy, rel=1e-9)
    scale = float(np.max(np.abs(w.force)))
    np.testing.assert_allclose(r.force, w.end_force, atol=1e-8 * scale)
    np.testing.assert_allclose(r.end_force, w.force, atol=1e-8 * scale)
    assert r.moment == pytest.approx(w.end_moment, abs=1e-8 * scale * L)
    assert r.end_moment == pytest.approx(w.moment, abs=1e-8 * scale * L)
    # (the discrete pressure term integrates from the start: symmetric to its discretisation error)
    tolerance = w.stability_error if "pressure" in load else 1e-8 * abs(w.stability_margin)
    assert r.stability_margin == pytest.approx(w.stability_margin, abs=tolerance)
    assert r.stability_error == pytest.approx(w.stability_error, rel=1e-3)


def test_pinned_warm_starts_follow_the_branch_and_its_motion() -> None:
    """A sweep of a pinned–pinned wire stays on Euler's elastica; a warm start for the whole
    configuration turned and moved turns its chord, not its (free) start heading."""
    d = 100.0
    results = gnb.sweep(
        Pose(0, 0, 0.5), Pose(d, 0, -0.5), [110.0, 125.0, 140.0], start_condition="pinned", end_condition="pinned"
    )
    for w in results:
        ref = _euler_elastica(d, w.length)
        assert w.bending_energy == pytest.approx(ref["energy"], rel=1e-7)
        assert w.heading[0] == pytest.approx(ref["alpha"], abs=1e-7)
    w = results[-1]
    phi, tx, ty = 2.5, 40.0, -30.0
    moved = gnb.solve(
        _move(Pose(0, 0, -1.0), phi, tx, ty),
        _move(Pose(d, 0, 1.0), phi, tx, ty),
        w.length,
        start_condition="pinned",
        end_condition="pinned",
        guess=w,
    )
    c, s = math.cos(phi), math.sin(phi)
    np.testing.assert_allclose(moved.x, tx + c * w.x - s * w.y, atol=1e-8 * d)
    np.testing.assert_allclose(moved.y, ty + s * w.x + c * w.y, atol=1e-8 * d)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"start_condition": "glued"}, "start_condition must be one of 'clamped', 'pinned', got 'glued'"),
        ({"start_condition": "pinned", "end_condition": "free"}, "a pinned start needs a held end"),
    ],
)
def test_bad_start_conditions_are_refused(kwargs, message) -> None:
    with pytest.raises(InputError, match=message):
        gnb.solve(Pose(0, 0, 0), Pose(100, 0, 0), 120.0, **kwargs)
