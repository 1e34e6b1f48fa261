"""MuJoCo's 1D flex settled in space between two grippers, against planner.rod3d.

MuJoCo 4's 1D flex is a discrete elastic rod (Bergou et al. 2008): isotropic bending
EI |κb|² / (ℓ₀ + ℓ₁) per vertex and, through a twist hinge per edge, torsion G J Δθ² / (ℓ₀ + ℓ₁)
with J = π r⁴/2; an edge with both points pinned (sim.wire pins points 0, 1 and n−1, n to the
clamps) takes the clamp's frame, so the clamps prescribe the end tangents and the twist, as
rod3d's grippers do. Its torsional stiffness is G J = EI / (1 + ν) (ν = sim.wire.POISSON) unless
a shear modulus is given: the flex is compared with rod3d at that GJ (EI_y = EI_z = EI), and in
the twist-free limit GJ → 0, reached by the flex's shear modulus.

Wire: the 0.8 mm music wire of configs/wire_cell.toml (EI = 4021 N·mm²), 240 mm, gravity off.
Clamp pairs: the end gripper out of the start's plane and turned about all three axes.
Distance: the largest distance between points of equal arc length. The flex's error falls like
h² (its end edges e ∝ h², see test_sim_wire.py): on "loop" 1.57, 0.372, 0.090 mm with 20, 40,
80 edges (GJ = EI/1.3) and 0.92, 0.21, 0.051 mm (GJ = 0.01 EI), the bending energy's
1.9e-2, 4.3e-3, 1.0e-3 relative. At the default 40 edges (5 % end edges) the worst case is
0.157 % of L: the tolerance is 0.2 % of L (the planar comparison's 0.1 % holds for the
flatter pairs).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.spatial.transform import Rotation

from planner import rod3d
from planner.geometry import Pose
from planner.rod3d import Pose3
from sim import wire as sw

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]

LENGTH = 240.0
E, RADIUS, DENSITY = 200e3, 0.4, 7850.0  # MPa, mm, kg/m³: configs/wire_cell.toml
EI = E * math.pi * RADIUS**4 / 4
MASS = DENSITY * math.pi * (RADIUS * sw.MM) ** 2 * LENGTH * sw.MM
TOL = 2e-3 * LENGTH


def pose(p, zyx_degrees) -> Pose3:
    return Pose3(np.array(p, dtype=float), Rotation.from_euler("zyx", zyx_degrees, degrees=True).as_matrix())


# name: (start, end); rod3d finds stable equilibria there, with κ_max L 5.3–7.6 and twist 0.9–2 rad
CASES = {
    "loop": (pose([0, 0, 0], [0, 0, 0]), pose([120, 40, 60], [-150, 30, 40])),
    "tilted": (pose([10, -20, 5], [20, -10, 15]), pose([90, 90, -50], [100, -40, -60])),
    "overhead": (pose([0, 0, 0], [0, 0, 0]), pose([60, -30, 100], [170, -20, 90])),
    "rolled": (pose([0, 0, 0], [0, -30, 0]), pose([100, 0, 80], [180, 40, 45])),
}


def flex(GJ: float | None = None) -> sw.FlexRod:
    """The wire as a flex; ``GJ`` (N·mm²) through its shear modulus (None: MuJoCo's E/(2(1 + ν)))."""
    G = None if GJ is None else GJ / (math.pi * RADIUS**4 / 2)
    return sw.FlexRod(LENGTH, RADIUS, E, MASS, shear_modulus=G)


@functools.cache
def equilibrium(name: str, GJ: float) -> rod3d.Rod3DResult:
    """rod3d's equilibrium at ``GJ``, followed down from the flex's own GJ (EI/1.3) in steps of
    0.7 (a warm start at a much smaller GJ does not converge: the guess's twisting moment is
    then far too large), 32 segments (16 stall below GJ ≈ 1e-3 EI)."""
    start, end = CASES[name]
    result = None
    for g in [*np.geomspace(flex().torsional_stiffness, GJ, 20)]:
        result = rod3d.solve(start, end, LENGTH, EI_y=EI, EI_z=EI, GJ=g, guess=result, segments=32, stability=False)
    assert result is not None
    return result


def at(result: rod3d.Rod3DResult, s: np.ndarray) -> np.ndarray:
    """rod3d's positions at arc lengths ``s`` (its samples are 1/128 of L apart: cubic Hermite
    interpolation with the tangents, fourth order, far below the flex's error)."""
    h = result.s[1] - result.s[0]
    i = np.minimum((s / h).astype(int), len(result.s) - 2)
    t = ((s - result.s[i]) / h)[:, None]
    p0, p1 = result.positions[i], result.positions[i + 1]
    m0, m1 = result.tangents[i] * h, result.tangents[i + 1] * h
    return (
        (2 * t**3 - 3 * t**2 + 1) * p0 + (t**3 - 2 * t**2 + t) * m0 + (-2 * t**3 + 3 * t**2) * p1 + (t**3 - t**2) * m1
    )


def distance(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b, axis=1).max())


def bending_energy(result: rod3d.Rod3DResult) -> float:
    """½ ∫ EI (u_y² + u_z²) ds of a rod3d result (N·mm)."""
    return 0.5 * EI * float(trapezoid(result.curvature[:, 1] ** 2 + result.curvature[:, 2] ** 2, result.s))


@pytest.mark.parametrize("name", list(CASES))
def test_flex_with_its_twist_matches_rod3d(name):
    """The flex's own torsion (GJ = EI/1.3): shape within 0.2 % of L, bending energy within 1 %."""
    start, end = CASES[name]
    wire = sw.settle_between(start, end, flex())
    ref = equilibrium(name, flex().torsional_stiffness)
    dev = distance(wire.positions, at(ref, wire.s))
    assert dev < TOL, f"{name}: {dev:.4f} mm = {100 * dev / LENGTH:.4f} % of L"
    assert wire.bending_energy == pytest.approx(bending_energy(ref), rel=1e-2)
    # the clamps hold the ends and the end tangents (the pinned end edges)
    assert distance(wire.positions[[0, -1]], np.array([start.position, end.position])) < 1e-9
    first, last = wire.positions[1] - wire.positions[0], wire.positions[-1] - wire.positions[-2]
    for edge, gripper in ((first, start), (last, end)):
        assert np.linalg.norm(edge / np.linalg.norm(edge) - gripper.tangent) < 1e-9


def test_flex_converges_to_rod3d_at_second_order():
    """End edges e = h/n (e ∝ h²): the distance and the bending energy's error quarter with twice the edges."""
    start, end = CASES["loop"]
    ref = equilibrium("loop", flex().torsional_stiffness)
    dev, energy = [], []
    for n in (20, 40):
        wire = sw.settle_between(start, end, flex(), edges=n, end_fraction=1.0 / n)
        dev.append(distance(wire.positions, at(ref, wire.s)))
        energy.append(wire.bending_energy / bending_energy(ref) - 1.0)
    assert 3.5 < dev[0] / dev[1] < 5.0, dev
    assert 3.5 < energy[0] / energy[1] < 5.0, energy


@pytest.mark.parametrize("name", ["loop", "overhead"])
def test_flex_matches_rod3d_as_GJ_goes_to_zero(name):
    """Both shapes are linear in GJ near 0 (an isotropic rod's twisting moment m·d1 is constant
    along it and is GJ × the twist rate): each side's GJ → 0 limit is extrapolated from GJ = 0.01
    and 0.005 EI (error O(GJ²)); the limits agree within 0.2 % of L. rod3d's own solve at
    GJ = 0.001 EI confirms the extrapolation, and the twist matters: the flex's own GJ moves
    the shape by more than ten times the tolerance."""
    start, end = CASES[name]
    soft, softer = 1e-2 * EI, 5e-3 * EI
    flex_soft = sw.settle_between(start, end, flex(soft))
    flex_softer = sw.settle_between(start, end, flex(softer))
    s = flex_soft.s
    flex_limit = 2.0 * flex_softer.positions - flex_soft.positions
    rod_soft, rod_softer = at(equilibrium(name, soft), s), at(equilibrium(name, softer), s)
    rod_limit = 2.0 * rod_softer - rod_soft
    dev = distance(flex_limit, rod_limit)
    assert dev < TOL, f"{name}: limits {dev:.4f} mm = {100 * dev / LENGTH:.4f} % of L apart"
    assert distance(flex_soft.positions, rod_soft) < TOL
    # rod3d at GJ = 0.001 EI sits a tenth of the way from its extrapolated limit to GJ = 0.01 EI
    rod_stiffer_limit = distance(rod_soft, rod_limit)
    assert distance(at(equilibrium(name, 1e-3 * EI), s), rod_limit) < 0.15 * rod_stiffer_limit
    assert distance(at(equilibrium(name, flex().torsional_stiffness), s), rod_limit) > 10 * TOL


def test_flex_under_gravity_matches_rod3d_with_the_same_dead_load():
    """MuJoCo's gravity on the vertex masses μh against rod3d's dead load μg per length: a wire
    30 times as heavy as the music wire (q L³/EI = 4; the real one sags by 0.1 mm, below the
    flex's error) sags by 3 mm, and the two agree as without load."""
    name = "tilted"
    start, end = CASES[name]
    heavy = sw.FlexRod(LENGTH, RADIUS, E, 30.0 * MASS)
    load = np.array([0.0, 0.0, -heavy.mass * 9.81 / LENGTH])  # N/mm
    assert load[2] * LENGTH**3 / EI == pytest.approx(-4.0, rel=0.01)
    wire = sw.settle_between(start, end, heavy, gravity=True)
    unloaded = equilibrium(name, heavy.torsional_stiffness)
    ref = rod3d.solve(
        start, end, LENGTH, EI_y=EI, EI_z=EI, GJ=heavy.torsional_stiffness, gravity=load, guess=unloaded, segments=32
    )
    assert distance(at(ref, wire.s), at(unloaded, wire.s)) > 5 * TOL
    dev = distance(wire.positions, at(ref, wire.s))
    assert dev < TOL, f"{dev:.4f} mm = {100 * dev / LENGTH:.4f} % of L"


def test_flex_rod_torsion_and_bad_input():
    assert flex().torsional_stiffness == pytest.approx(EI / (1.0 + sw.POISSON), rel=1e-12)
    assert flex(0.01 * EI).torsional_stiffness == pytest.approx(0.01 * EI, rel=1e-12)
    with pytest.raises(ValueError, match="shear_modulus"):
        sw.FlexRod(LENGTH, RADIUS, E, MASS, shear_modulus=-1.0)
    start, end = CASES["loop"]
    with pytest.raises(TypeError, match="both be Pose or both Pose3"):
        sw.build_clamped_wire(flex(), start, Pose(0.0, 0.0, 0.0))
