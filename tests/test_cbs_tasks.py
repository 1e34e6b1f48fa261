"""CBS on the seed's two-point tasks, against closed forms and an independent clothoid solver.

References are never computed by planner.cbs:
* Tasks 1, 2: circular arcs in closed form (semicircle: L = 75 pi, E = pi/75; Task 2:
  R = 75 / sin 60deg, L = R 2pi/3, E = (2pi/3)/R).
* General two-point: pyclothoids' G1 Hermite clothoid (Bertolazzi-Frego), energy of a
  clothoid in closed form int_0^L (k0 + dk s)^2 ds = k0^2 L + k0 dk L^2 + dk^2 L^3 / 3.

Angle conversion (README, Conventions): the seed measures clockwise. Task 3 "60deg at B1 and at B2"
is heading -60deg at both ends here - this interpretation gives the seed's CBS length
~294 (294.114) and energy ~0.1286 (0.127713; the seed's CBS is 0.69 % high); the
other sign (+60deg) gives L = 213.6, E = 0.0038, far from the seed. Task 4 ("-60deg at
B1, 0deg at B2", end (150, -150)) is heading +60deg, 0: L = 260.167 (seed ~260),
E = 0.077827 (seed CBS 0.0781, 0.35 % high).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyclothoids import Clothoid

from planner import cbs
from planner.curves import fairness
from planner.geometry import Pose


def clothoid_reference(x0, y0, a0, x1, y1, a1) -> tuple[float, float]:
    """(length, energy) of pyclothoids' G1 Hermite clothoid."""
    c = Clothoid.G1Hermite(x0, y0, a0, x1, y1, a1)
    L, k0, dk = c.length, c.KappaStart, c.dk
    return L, k0 * k0 * L + k0 * dk * L * L + dk * dk * L**3 / 3


def piecewise_linear_energy(s: np.ndarray, k: np.ndarray) -> float:
    """Independent of the solver: exact int k^2 ds for k linear between samples."""
    return float(np.sum(np.diff(s) * (k[:-1] ** 2 + k[:-1] * k[1:] + k[1:] ** 2)) / 3)


def test_task1_semicircle():
    r = cbs.solve([Pose(0, 0, math.pi / 2), Pose(150, 0, -math.pi / 2)])
    assert r.length == pytest.approx(75 * math.pi, rel=1e-9)
    assert r.bending_energy == pytest.approx(math.pi / 75, rel=1e-9)
    assert math.pi / 75 == pytest.approx(0.0418879, abs=1e-7)
    assert np.allclose(r.curvature, -1 / 75, rtol=1e-8)  # clockwise: negative curvature
    assert np.allclose(np.hypot(r.x - 75, r.y), 75, atol=1e-8)
    assert piecewise_linear_energy(r.s, r.curvature) == pytest.approx(math.pi / 75, rel=1e-9)
    assert r.start_condition == "clamped" and r.end_condition == "clamped"
    assert r.imaginary_points > 0 and r.max_w < 1e-3 * 150


def test_task2_arc():
    R = 75 / math.sin(math.radians(60))
    L, E = R * 2 * math.pi / 3, (2 * math.pi / 3) / R
    assert (L, E) == (pytest.approx(181.380, abs=1e-3), pytest.approx(0.024184, abs=1e-6))
    r = cbs.solve([Pose(0, 0, math.radians(60)), Pose(150, 0, math.radians(-60))])
    assert r.length == pytest.approx(L, rel=1e-9)
    assert r.bending_energy == pytest.approx(E, rel=1e-9)
    assert np.allclose(r.curvature, -1 / R, rtol=1e-8)


@pytest.mark.parametrize(
    "heading0, end, heading1, seed_length, seed_energy",
    [
        (-60, (150, 150), -60, 294, 0.1286),  # Task 3 (seed: 60deg clockwise at both ends)
        (60, (150, -150), 0, 260, 0.0781),
    ],  # Task 4 (seed: -60deg clockwise, 0deg)
)
def test_tasks_3_4_match_clothoid_and_beat_seed(heading0, end, heading1, seed_length, seed_energy):
    a0, a1 = math.radians(heading0), math.radians(heading1)
    L, E = clothoid_reference(0, 0, a0, *end, a1)
    r = cbs.solve([Pose(0, 0, a0), Pose(*end, a1)])
    assert r.length == pytest.approx(L, rel=1e-9)
    assert r.bending_energy == pytest.approx(E, rel=1e-9)
    assert r.length == pytest.approx(seed_length, rel=0.005)
    # The seed's CBS (a finite number of imaginary points, raw beam moments) is high.
    assert 0.003 < seed_energy / E - 1 < 0.008
    # Curvature is linear in arc length (Cornu spiral).
    fit = np.polyfit(r.s, r.curvature, 1)
    assert np.max(np.abs(np.polyval(fit, r.s) - r.curvature)) < 1e-10


def test_task3_other_sign_is_not_the_seeds_curve():
    L, E = clothoid_reference(0, 0, math.radians(60), 150, 150, math.radians(60))
    assert abs(L - 294) > 50 and E < 0.01


def _random_cases(count: int, seed: int = 7):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        x1, y1 = rng.uniform(-200, 200, 2)
        a0, a1 = rng.uniform(-math.pi, math.pi, 2)
        yield float(x1), float(y1), float(a0), float(a1)


@pytest.mark.parametrize("x1, y1, a0, a1", list(_random_cases(40)))
def test_two_points_default_accuracy_against_pyclothoids(x1, y1, a0, a1):
    L, E = clothoid_reference(0, 0, a0, x1, y1, a1)
    r = cbs.solve([Pose(0, 0, a0), Pose(x1, y1, a1)])
    assert abs(r.length / L - 1) < 1e-5
    assert abs(r.bending_energy / E - 1) < 1e-4
    assert abs(piecewise_linear_energy(r.s, r.curvature) / E - 1) < 1e-4
    assert (r.x[0], r.y[0]) == (0.0, 0.0) and (r.x[-1], r.y[-1]) == (x1, y1)
    assert math.cos(r.heading[0] - a0) == pytest.approx(1, abs=1e-12)
    assert math.cos(r.heading[-1] - a1) == pytest.approx(1, abs=1e-12)


def _seed_cbs(N: int) -> cbs.CBSResult:
    """The seed's CBS (finish='cbs') with exactly N imaginary points, no insertion."""
    return cbs.solve(
        [Pose(0, 0, -math.pi / 3), Pose(150, 150, -math.pi / 3)],
        finish="cbs",
        imaginary_per_span=N,
        theta_max=math.pi / 2,
    )


def test_seed_cbs_converges_at_second_order():
    L, E = clothoid_reference(0, 0, -math.pi / 3, 150, 150, -math.pi / 3)
    errs = []
    for N in (32, 64, 128):
        r = _seed_cbs(N)
        assert r.imaginary_points == N and r.finish == "cbs"
        assert r.max_w < 1e-10 * 212.2
        errs.append((abs(r.length / L - 1), abs(r.bending_energy / E - 1)))
    errs = np.array(errs)
    order = np.log2(errs[:-1] / errs[1:])
    # Measured orders ~2 for both length and energy (docs/cbs.md).
    assert np.all(order > 1.7) and np.all(order < 2.4), order
    assert errs[-1, 0] < 2e-4 and errs[-1, 1] < 2e-4


def test_seed_cbs_at_paper_settings_is_close_but_not_exact():
    L, E = clothoid_reference(0, 0, -math.pi / 3, 150, 150, -math.pi / 3)
    r = cbs.solve([Pose(0, 0, -math.pi / 3), Pose(150, 150, -math.pi / 3)], finish="cbs")
    assert 1e-7 < abs(r.bending_energy / E - 1) < 2e-3
    assert abs(r.length / L - 1) < 1e-3
    fit = np.polyfit(r.s, r.curvature, 1)  # nearly linear curvature (Cornu spiral)
    assert np.max(np.abs(np.polyval(fit, r.s) - r.curvature)) < 2e-3 * np.max(np.abs(r.curvature))


def test_seed_cbs_curvature_refinement_converges_at_second_order():
    """Pointwise: the refined curvature kappa = M dx/ds at each vertex against the exact
    clothoid curvature at the vertex's closest point (pyclothoids), relative to max |kappa|."""
    ref = Clothoid.G1Hermite(0, 0, -math.pi / 3, 150, 150, -math.pi / 3)
    kmax = max(abs(ref.KappaStart), abs(ref.KappaEnd))
    errs = []
    for N in (32, 64, 128):
        r = _seed_cbs(N)
        s_ref = np.array([ref.ClosestPointArcLength(x, y) for x, y in zip(r.x, r.y)])
        errs.append(np.max(np.abs(r.curvature - (ref.KappaStart + ref.dk * s_ref))) / kmax)
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(order > 1.8) and np.all(order < 2.2), order
    assert errs[-1] < 3e-4


@pytest.mark.parametrize("theta_max", [math.pi / 15, math.pi / 30, math.pi / 60])
def test_insertion_threshold_bounds_section_angles(theta_max):
    """After convergence no section of the seed's CBS has an end angle |theta| (tangent vs
    chord, read off the result's vertices and headings) above theta_max."""
    r = cbs.solve([Pose(0, 0, -math.pi / 3), Pose(150, 150, -math.pi / 3)], finish="cbs", theta_max=theta_max)
    chord = np.arctan2(np.diff(r.y), np.diff(r.x))
    theta_out = np.angle(np.exp(1j * (r.heading[:-1] - chord)))
    theta_in = np.angle(np.exp(1j * (r.heading[1:] - chord)))
    worst = max(np.abs(theta_out).max(), np.abs(theta_in).max())
    assert worst <= theta_max * (1 + 1e-9)
    assert worst > 0.5 * theta_max  # points were not inserted needlessly
    assert r.imaginary_points == len(r.s) - 2


def test_insertion_threshold_controls_accuracy():
    L, E = clothoid_reference(0, 0, -math.pi / 3, 150, 150, -math.pi / 3)
    runs = [
        cbs.solve([Pose(0, 0, -math.pi / 3), Pose(150, 150, -math.pi / 3)], finish="cbs", theta_max=t)
        for t in (math.pi / 15, math.pi / 30, math.pi / 60)
    ]
    counts = [r.imaginary_points for r in runs]
    errs = [abs(r.bending_energy / E - 1) for r in runs]
    assert counts[0] < counts[1] < counts[2]
    assert 2.5 < errs[0] / errs[1] < 6 and 2.5 < errs[1] / errs[2] < 6  # ~ theta_max^2


def test_fairness_module_integrates_cbs_exactly():
    """fairness.bending_energy / curvature_variation on the result (linear-curvature rule)."""
    r = cbs.solve([Pose(0, 0, math.pi / 2), Pose(150, 0, -math.pi / 2)])
    assert fairness.bending_energy(r) == pytest.approx(math.pi / 75, rel=1e-10)
    ref = Clothoid.G1Hermite(0, 0, -math.pi / 3, 150, 150, -math.pi / 3)
    r = cbs.solve([Pose(0, 0, -math.pi / 3), Pose(150, 150, -math.pi / 3)])
    assert fairness.curvature_variation(r) == pytest.approx(ref.dk**2 * ref.length, rel=1e-8)
    assert fairness.bending_energy(r) == pytest.approx(r.bending_energy, rel=1e-12)


@pytest.mark.parametrize("finish", ["cbs", "clothoid"])
@pytest.mark.parametrize("a0, end, a1", [(-math.pi / 3, (150, 150), -math.pi / 3), (2.5, (100, 0), -2.5)])
def test_iteration_from_bare_chord_inserts_imaginary_points(finish, a0, end, a1):
    """The seed's own start: no imaginary points at all (``imaginary_per_span=0``); the
    iteration inserts them where |theta| > theta_max and moves them until max |W| < tol."""
    L, E = clothoid_reference(0, 0, a0, *end, a1)
    r = cbs.solve([Pose(0, 0, a0), Pose(*end, a1)], finish=finish, imaginary_per_span=0)
    assert r.imaginary_points > 20 and r.iterations > 3
    rtol = 5e-4 if finish == "cbs" else 1e-9
    assert r.length == pytest.approx(L, rel=rtol)
    assert r.bending_energy == pytest.approx(E, rel=rtol)
    if finish == "cbs":
        chord = np.arctan2(np.diff(r.y), np.diff(r.x))
        theta = np.angle(np.exp(1j * (np.concatenate([r.heading[:-1], r.heading[1:]]) - np.tile(chord, 2))))
        assert np.abs(theta).max() <= math.pi / 30 * (1 + 1e-9)
        assert r.max_w < 1e-10 * math.hypot(*end)
