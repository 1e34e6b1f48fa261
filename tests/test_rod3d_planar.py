"""rod3d on planar configurations equals planar GNB (planner.gnb): the plane is a special case
of space (Pose3.from_planar; planar bending is bending about z).

Both solvers are refined to an estimated 1e-11 (``accuracy=``), so their own discretisation
errors are far below the 1e-9 compared; rod3d starts from GNB's equilibrium (``guess=``), so
both are on one branch (a cold 3D start may find another: in space a planar wire has more
equilibria, and one that is unstable out of the plane is not kept). Compared: energy to 1e-9
relative, shape to 1e-9·L, the gripper reactions, and the stability verdicts: the 3D margin adds the out-of-plane and
twist modes, so it is at most the planar margin, and a planar-unstable wire is unstable.
The same configurations turned rigidly out of the xy-plane give the same answers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner import gnb, rod3d
from planner.geometry import Curve, Pose
from planner.rod3d import Pose3

# (start x, y, deg), (end x, y, deg), length / distance, EI_z, gravity (in plane), GNB's branch:
# a winding, or "S" for the S-shaped second buckling mode (planar-unstable)
CASES = [
    ((0, 0, 90), (150, 0, -90), 1.6, 2.0, (0.0, 0.0), 0),
    ((0, 0, 60), (150, 0, -60), 1.1, 1.0, (0.0, 0.0), 0),
    ((0, 0, 60), (150, 150, 60), 1.4, 3.0, (0.0, 0.0), 0),
    ((0, 0, 30), (100, 20, -10), 1.3, 1.0, (0.0, -2e-4), 0),
    ((0, 0, 0), (100, 0, 90), 2.0, 1.0, (0.0, 0.0), 0),
    ((10, -5, 45), (60, 40, -135), 1.8, 1.0, (1e-4, 0.0), 0),
    ((0, 0, -100), (60, 30, 100), 1.7, 1.0, (0.0, 0.0), 0),
    ((0, 0, 10), (100, 0, -10), 1.05, 1.0, (0.0, 0.0), 0),
    ((0, 0, 0), (100, 0, 0), 2.0, 1.0, (0.0, 0.0), 1),  # a loop: planar-stable, flips out of the plane
    ((0, 0, 0), (100, 0, 0), 1.5, 1.0, (0.0, 0.0), "S"),
]
ACCURACY = 1e-11
#: The wire's other stiffnesses: out-of-plane bending and torsion (they do not change a planar equilibrium).
EI_Y, GJ = 1.7, 0.9


def _pair(case: tuple) -> tuple[Pose, Pose, float]:
    (x0, y0, h0), (x1, y1, h1), ratio, *_ = case
    a, b = Pose.from_degrees(x0, y0, h0), Pose.from_degrees(x1, y1, h1)
    return a, b, ratio * max(a.distance_to(b), 1.0)


def _s_shape(L: float) -> Curve:
    """Headings cos 2πσ − cos 4πσ (zero at both ends, zero mean): an S between aligned grippers."""
    sigma = np.linspace(0.0, 1.0, 401)
    heading = 0.8 * (np.cos(2 * np.pi * sigma) - np.cos(4 * np.pi * sigma))
    x = np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(heading[1:]) + np.cos(heading[:-1])))]) * L / 400
    y = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(heading[1:]) + np.sin(heading[:-1])))]) * L / 400
    return Curve(s=sigma * L, x=x, y=y, heading=heading, curvature=np.gradient(heading, sigma * L))


def _planar(case: tuple) -> gnb.GNBResult:
    a, b, L = _pair(case)
    EI, g, branch = case[3], case[4], case[5]
    if branch == "S":
        return gnb.solve(a, b, L, EI=EI, gravity=g, guess=_s_shape(L), accuracy=ACCURACY)
    return gnb.solve(a, b, L, EI=EI, gravity=g, winding=branch, accuracy=ACCURACY)


@pytest.fixture(scope="module")
def solved() -> list[tuple[gnb.GNBResult, rod3d.Rod3DResult]]:
    out = []
    for case in CASES:
        a, b, L = _pair(case)
        EI, g = case[3], case[4]
        planar = _planar(case)
        spatial = rod3d.solve(
            Pose3.from_planar(a),
            Pose3.from_planar(b),
            L,
            EI_y=EI_Y * EI,
            EI_z=EI,
            GJ=GJ * EI,
            gravity=(*g, 0.0),
            accuracy=ACCURACY,
            guess=planar,
        )
        out.append((planar, spatial))
    return out


@pytest.mark.parametrize("index", range(len(CASES)))
def test_planar_configurations_equal_gnb(solved: list, index: int) -> None:
    planar, spatial = solved[index]
    L = planar.length
    assert spatial.elastic_energy == pytest.approx(planar.elastic_energy, rel=1e-9)
    x, y, heading, _ = planar.at(spatial.s)
    assert np.abs(spatial.positions - np.column_stack([x, y, np.zeros_like(x)])).max() <= 1e-9 * L
    assert np.abs(spatial.tangents[:, :2] - np.column_stack([np.cos(heading), np.sin(heading)])).max() <= 1e-8
    scale_f = max(np.abs(planar.force).max(), planar.elastic_energy / L)
    scale_m = max(abs(planar.moment), planar.elastic_energy)
    assert np.abs(spatial.start_force - [*planar.force, 0.0]).max() <= 1e-8 * scale_f
    assert np.abs(spatial.end_force - [*planar.end_force, 0.0]).max() <= 1e-8 * scale_f
    assert np.abs(spatial.start_moment - [0.0, 0.0, planar.moment]).max() <= 1e-8 * scale_m
    assert np.abs(spatial.end_moment - [0.0, 0.0, planar.end_moment]).max() <= 1e-8 * scale_m


@pytest.mark.parametrize("index", range(len(CASES)))
def test_the_spatial_margin_contains_the_planar_verdict(solved: list, index: int) -> None:
    """The 3D margin is the least over in-plane, out-of-plane and twist modes: never above
    the planar margin (within both errors), and unstable where the planar wire is."""
    planar, spatial = solved[index]
    assert spatial.stability_margin <= planar.stability_margin + planar.stability_error + spatial.stability_error
    if planar.stability_verdict == "unstable":
        assert spatial.stability_verdict == "unstable"


def test_the_cases_include_planar_unstable_and_spatially_unstable_wires(solved: list) -> None:
    """Planar-stable wires, one planar-unstable (the S), and planar-stable ones that the
    out-of-plane and twist modes make unstable (the loop, among others)."""
    planar = [p.stability_verdict for p, _ in solved]
    spatial = [s.stability_verdict for _, s in solved]
    assert planar[-1] == "unstable" and spatial[-1] == "unstable"
    assert planar[-2] == "stable" and spatial[-2] == "unstable"
    assert ("stable", "stable") in set(zip(planar, spatial))


@pytest.mark.parametrize("index", [0, 3, 5])
def test_a_planar_configuration_turned_into_space_moves_rigidly(solved: list, index: int) -> None:
    """Turn and shift both grippers (and the load) out of the xy-plane: the same equilibrium, moved."""
    planar, spatial = solved[index]
    a, b, L = _pair(CASES[index])
    Q = Rotation.from_rotvec([0.4, -1.1, 0.7]).as_matrix()
    t = np.array([5.0, -20.0, 33.0])
    EI, g = CASES[index][3], CASES[index][4]
    moved = rod3d.solve(
        Pose3.from_planar(a).moved(Q, t),
        Pose3.from_planar(b).moved(Q, t),
        L,
        EI_y=EI_Y * EI,
        EI_z=EI,
        GJ=GJ * EI,
        gravity=Q @ [*g, 0.0],
        accuracy=ACCURACY,
        guess=spatial,
    )
    assert moved.elastic_energy == pytest.approx(planar.elastic_energy, rel=1e-9)
    assert np.abs(moved.positions - (spatial.positions @ Q.T + t)).max() <= 1e-9 * L
    assert moved.stability_margin == pytest.approx(spatial.stability_margin, abs=3 * spatial.stability_error + 1e-9)
    assert math.isclose(np.linalg.norm(moved.start_force), np.linalg.norm(spatial.start_force), rel_tol=1e-8)
