"""rod3d against closed forms (derivations in docs/rod3d.md, §6).

* The uniform helix under an axial wrench: a helix of radius ρ and pitch 2πb held with its
  Frenet frame as the material frame has u = (τ, 0, κ), κ = ρ/c², τ = b/c², c² = ρ² + b²; it is
  in equilibrium under the force F e_z with F = τ (GJ − EI_z)/c along its axis and the moment
  m = GJ τ d1 + EI_z κ d3, whose axial part is M = (GJ τ b + EI_z κ ρ)/c; energy ½ L (GJ τ² + EI_z κ²).
* Greenhill: the straight rod under a twisting moment M and a tension T (isotropic EI),
  clamped at both ends, loses stability where the boundary-value problem
  EI ζ'' − i M ζ' − T ζ = c, ζ(0) = ζ(L) = 0, ∫ζ = 0 has a solution (ζ = η_y + i η_z, the
  perturbation's rotation across the rod; the Euler–Lagrange equation of δ²Π); at
  T = 0 that is M L/EI = 2x with tan x = x, M L/EI = 8.9868. The margin of the second
  variation changes sign there, and the costate chart's first conjugate point sits at
  s* = 8.9868 EI/M.
* A planar circular arc under pure bending (turning α, n = 0) flips out of its plane when
  the out-of-plane and twist problem GJ(a' − κb)² + EI_z(b'² − κ²b²) + (EI_y − EI_z)(b' + κa)²
  (a the twist and b the out-of-plane rotation, both zero at the clamps, ∫b = 0) loses
  positivity: for a round wire at α = 2π whatever GJ (the loop closes on itself: the
  grippers meet); for EI_y ≠ EI_z at the first root of a 3 × 3 determinant of the exact
  (matrix-exponential) solution — the lateral–torsional buckling of a strip bent about its
  strong axis comes earlier, bending about its weak axis later.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

from planner import gnb, rod3d
from planner.geometry import Pose
from planner.rod3d import Pose3
from planner.rod3d import _stability as stab

#: tan x = x, first positive root.
X1 = 4.493409457909064


def _frenet(rho: float, b: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """Position and Frenet frame (t, N, B) of the helix (ρ cos φ, ρ sin φ, b φ)."""
    c = math.hypot(rho, b)
    t = np.array([-rho * math.sin(phi), rho * math.cos(phi), b]) / c
    N = np.array([-math.cos(phi), -math.sin(phi), 0.0])
    return np.array([rho * math.cos(phi), rho * math.sin(phi), b * phi]), np.column_stack([t, N, np.cross(t, N)])


@pytest.mark.parametrize(
    "rho, b, turns, EI_y, EI_z, GJ",
    [
        (20.0, 10.0, 0.4, 1.0e3, 1.0e3, 0.77e3),
        (15.0, -6.0, 0.7, 2.5e3, 1.0e3, 1.9e3),
        (30.0, 25.0, 1.6, 0.8e3, 2e3, 0.5e3),
    ],
)
def test_uniform_helix_under_an_axial_wrench(rho: float, b: float, turns: float, EI_y: float, EI_z: float, GJ: float):
    c = math.hypot(rho, b)
    kappa, tau = rho / c**2, b / c**2
    L = 2.0 * math.pi * turns * c
    p0, R0 = _frenet(rho, b, 0.0)
    p1, R1 = _frenet(rho, b, L / c)
    F = tau * (GJ - EI_z) / c
    M = (GJ * tau * b + EI_z * kappa * rho) / c
    start, end = Pose3(p0, R0), Pose3(p1, R1)
    stiff = dict(EI_y=EI_y, EI_z=EI_z, GJ=GJ, accuracy=1e-10)
    if turns < 1.0:
        r = rod3d.solve(start, end, L, **stiff)
    else:  # a long helix has many equilibria between its ends: start near this one (costates 5 % off)
        a = np.concatenate([[GJ * tau, 0.0, EI_z * kappa], F * np.array([b / c, 0.0, rho / c]) * L]) * L / EI_z
        near = rod3d.from_costates(start, a * 1.05, L, EI_y=EI_y, EI_z=EI_z, GJ=GJ)
        r = rod3d.solve(start, end, L, guess=near, **stiff)
    ez = np.array([0.0, 0.0, 1.0])
    scale_f, scale_m = max(abs(F), EI_z / L**2), EI_z / L
    assert np.abs(r.internal_force - F * ez).max() <= 1e-8 * scale_f
    assert np.abs(r.start_force + F * ez).max() <= 1e-8 * scale_f
    assert np.abs(r.end_force - F * ez).max() <= 1e-8 * scale_f
    assert r.start_moment @ -ez == pytest.approx(M, rel=1e-8)
    assert r.end_moment @ ez == pytest.approx(M, rel=1e-8)
    m_expected = GJ * tau * r.rotations[:, :, 0] + EI_z * kappa * r.rotations[:, :, 2]
    assert np.abs(r.internal_moment - m_expected).max() <= 1e-8 * scale_m * max(1.0, kappa * L)
    assert np.abs(r.curvature - [tau, 0.0, kappa]).max() <= 1e-8 / L
    assert r.elastic_energy == pytest.approx(0.5 * L * (GJ * tau**2 + EI_z * kappa**2), rel=1e-9)
    radial = np.hypot(r.x, r.y)
    assert np.abs(radial - rho).max() <= 1e-9 * L


def _greenhill_det(M: float, T: float) -> float:
    """The determinant of the Greenhill boundary-value problem's conditions (nondimensional:
    L = EI = 1) from its exact solution: the complex state (ζ, ζ', ∫ζ, c) of
    ζ'' = i M ζ' + T ζ + c, unknowns ζ'(0) and c, conditions ζ(1) = ∫ζ = 0; turned real by
    the factor e^{−iM/2} (the problem's symmetry s → 1 − s makes the rest real)."""
    A = np.zeros((4, 4), dtype=complex)
    A[0, 1] = A[2, 0] = A[1, 3] = 1.0
    A[1, 0], A[1, 1] = T, 1j * M
    E = expm(A)[:, [1, 3]]
    return float((np.linalg.det(E[[0, 2]]) * np.exp(-0.5j * M)).real)


def _greenhill_critical(T: float) -> float:
    ms = np.linspace(0.5, 30.0, 300)
    d = [_greenhill_det(m, T) for m in ms]
    i = next(k for k in range(len(ms) - 1) if np.sign(d[k]) != np.sign(d[k + 1]))
    return brentq(_greenhill_det, ms[i], ms[i + 1], args=(T,), xtol=1e-13)


def _straight_margin(M: float, T: float, GJ: float = 0.7, points: int = 513) -> tuple[float, float]:
    """The margin of the straight rod along x under the twisting moment M and tension T
    (nondimensional), clamped at both ends, from the states at ``points`` equal steps."""
    s = np.linspace(0.0, 1.0, points)
    phi = M / GJ * s  # the material frame's twist: m = GJ φ' d1
    R = np.zeros((points, 3, 3))
    R[:, 0, 0] = 1.0
    R[:, 1, 1], R[:, 1, 2], R[:, 2, 1], R[:, 2, 2] = np.cos(phi), -np.sin(phi), np.sin(phi), np.cos(phi)
    m = np.tile([M, 0.0, 0.0], (points, 1))
    n = np.tile([T, 0.0, 0.0], (points, 1))
    return stab.margin(R, m, n, np.array([GJ, 1.0, 1.0]))


def test_greenhill_at_zero_tension_is_the_root_of_tan_x_equals_x():
    assert _greenhill_critical(0.0) == pytest.approx(2.0 * X1, rel=1e-10)


@pytest.mark.parametrize("T", [0.0, 12.0, -15.0])
def test_greenhill_the_margin_changes_sign_at_the_critical_twisting_moment(T: float):
    Mc = _greenhill_critical(T)
    for f, sign in ((0.999, 1.0), (1.001, -1.0)):
        mu, err = _straight_margin(f * Mc, T)
        assert sign * mu > 3.0 * err
    lo, hi = 0.99 * Mc, 1.01 * Mc
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _straight_margin(mid, T)[0] > 0.0 else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(Mc, rel=1e-6)


def test_greenhill_the_chart_has_its_conjugate_point_at_the_critical_length():
    """Bretl & McCarthy's test on an independent route (the variational equations): the
    straight rod twisted by M L/EI = 12 has its first conjugate point at s* = 8.9868 EI/M.
    A straight rod's end cannot move along it, nor does the axial force move anything, so
    J's axial row and column vanish: the test is on the rest (5 × 5). A round rod's two
    transverse directions become conjugate together (a double root: det J touches zero
    without changing sign); an anisotropic one's split (two sign changes)."""
    L, EI = 100.0, 1.0e3
    start = Pose3(np.zeros(3), np.eye(3))

    def transverse_det(M: float, EI_y: float) -> tuple[np.ndarray, np.ndarray]:
        chart = rod3d.from_costates(start, [M, 0.0, 0.0, 0.0, 0.0, 0.0], L, EI_y=EI_y, EI_z=EI, GJ=0.7 * EI, steps=1024)
        assert np.abs(chart.jacobian[:, 0, :]).max() == 0.0 and np.abs(chart.jacobian[:, :, 3]).max() == 0.0
        return chart.s, np.linalg.det(chart.jacobian[:, 1:, :][:, :, [0, 1, 2, 4, 5]])

    s, d = transverse_det(12.0, EI)
    inner = np.flatnonzero(s >= 0.05 * L)
    assert np.all(d[inner] >= 0.0) or np.all(d[inner] <= 0.0)
    a = np.abs(d)
    k = next(i for i in inner[1:-1] if a[i] < a[i - 1] and a[i] < a[i + 1])  # the first dip to zero
    y0, y1, y2 = a[k - 1 : k + 2]
    touch = s[k] + 0.5 * (s[1] - s[0]) * (y0 - y2) / (y0 - 2 * y1 + y2)
    assert touch == pytest.approx(2.0 * X1 / 12.0 * L, rel=1e-4)
    s, d = transverse_det(12.0, 1.2 * EI)
    assert np.count_nonzero(np.sign(d[inner][1:]) != np.sign(d[inner][:-1])) == 2


def _arc_critical(ratio: float, gj: float) -> float:
    """First κL where the arc's out-of-plane problem has a solution (L = EI_z = 1; ratio =
    EI_y/EI_z, gj = GJ/EI_z): state (a, a', b, b', ∫b, c) of the Euler–Lagrange equations
    GJ(a'' − κb') = D κ (b' + κa), (1 + D) b'' + D κ a' = −GJ κ (a' − κ b) − κ² b + c,
    D = ratio − 1; unknowns a'(0), b'(0), c; conditions a(1) = b(1) = ∫b = 0."""
    D = ratio - 1.0

    def det(k: float) -> float:
        A = np.zeros((6, 6))
        A[0, 1] = A[2, 3] = A[4, 2] = 1.0
        A[1, 3], A[1, 0] = k + D * k / gj, D * k * k / gj
        A[3, 1], A[3, 2], A[3, 5] = -(gj + D) * k / (1 + D), (gj - 1.0) * k * k / (1 + D), 1.0 / (1 + D)
        E = expm(A)[:, [1, 3, 5]]
        return float(np.linalg.det(E[[0, 2, 4]]))

    ks = np.linspace(1.0, 14.0, 400)
    d = [det(k) for k in ks]
    i = next(j for j in range(len(ks) - 1) if np.sign(d[j]) != np.sign(d[j + 1]))
    return brentq(det, ks[i], ks[i + 1], xtol=1e-13)


def _arc(alpha: float, EI_y: float, GJ: float, L: float = 100.0) -> rod3d.Rod3DResult:
    """The planar arc of turning α (pure bending) between clamps at its ends, EI_z = 1."""
    rho = L / alpha
    a, b = Pose(0.0, 0.0, 0.0), Pose(rho * math.sin(alpha), rho * (1 - math.cos(alpha)), alpha)
    winding = round((alpha - gnb.chord_turning(a, b)) / (2 * math.pi))
    planar = gnb.solve(a, b, L, winding=winding)
    return rod3d.solve(Pose3.from_planar(a), Pose3.from_planar(b), L, EI_y=EI_y, EI_z=1.0, GJ=GJ, guess=planar)


def test_a_round_wire_loop_flips_out_of_its_plane_where_it_closes():
    assert _arc_critical(1.0, 0.7) == pytest.approx(2 * math.pi, rel=1e-10)
    assert _arc_critical(1.0, 3.0) == pytest.approx(2 * math.pi, rel=1e-10)
    for GJ in (0.3, 0.77):
        below, above = _arc(1.98 * math.pi, 1.0, GJ), _arc(2.02 * math.pi, 1.0, GJ)
        assert below.stability_verdict == "stable" and above.stability_verdict == "unstable"
        assert np.abs(below.internal_force).max() <= 1e-9 and np.abs(below.z).max() == 0.0


@pytest.mark.parametrize("ratio", [0.5, 2.0])
def test_an_anisotropic_arc_buckles_sideways_at_the_closed_form_turning(ratio: float):
    """The margin's sign change along the arc family, found by bisection, is the determinant's root."""
    GJ = 0.7
    alpha = _arc_critical(ratio, GJ)
    assert (alpha < 2 * math.pi) == (ratio < 1.0)
    lo, hi = 0.98 * alpha, 1.02 * alpha
    assert _arc(lo, ratio, GJ).stable and _arc(hi, ratio, GJ).stability_verdict == "unstable"
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _arc(mid, ratio, GJ).stability_margin > 0.0 else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(alpha, rel=2e-6)
