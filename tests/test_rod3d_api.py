"""rod3d's public API: Pose3, input checks, the costate chart, strain and contact, sweep."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner import gnb, rod, rod3d
from planner.errors import InfeasibleError, InputError, InputTypeError
from planner.geometry import Pose
from planner.rod3d import Pose3

STIFF = dict(EI_y=1.3e3, EI_z=1.0e3, GJ=0.8e3)


# --- Pose3 -----------------------------------------------------------------------------------


def test_pose3_from_a_quaternion_and_from_a_matrix_agree() -> None:
    q = np.array([0.3, -0.5, 0.1, 0.8])
    q /= np.linalg.norm(q)
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    a, b = Pose3.from_quaternion([1, 2, 3], q), Pose3.from_matrix([1, 2, 3], R)
    assert np.abs(a.rotation - R).max() <= 1e-15 and np.abs(b.rotation - R).max() <= 1e-15
    assert np.abs(a.quaternion - q).max() <= 1e-15  # w ≥ 0 already
    assert np.abs(Pose3.from_quaternion([0, 0, 0], -q).quaternion - q).max() <= 1e-15
    assert np.array_equal(a.tangent, R[:, 0])


def test_pose3_from_planar_is_the_pose_at_z_zero_turned_about_z() -> None:
    p = Pose3.from_planar(Pose(3.0, -4.0, 2.0))
    assert np.array_equal(p.position, [3.0, -4.0, 0.0])
    assert np.abs(p.rotation - Rotation.from_rotvec([0, 0, 2.0]).as_matrix()).max() <= 1e-15


def test_pose3_is_read_only_and_exactly_orthonormal() -> None:
    R = Rotation.from_rotvec([0.3, 0.2, -1.0]).as_matrix() + 1e-7
    p = Pose3(np.zeros(3), R)
    assert np.abs(p.rotation.T @ p.rotation - np.eye(3)).max() <= 4e-16 * 3
    with pytest.raises(ValueError):
        p.position[0] = 1.0


@pytest.mark.parametrize(
    "make, error, words",
    [
        (lambda: Pose3([0, 0], np.eye(3)), InputError, "shape (3,)"),
        (lambda: Pose3([0, 0, math.nan], np.eye(3)), InputError, "finite"),
        (lambda: Pose3([0, 0, 0], 2 * np.eye(3)), InputError, "orthonormal"),
        (lambda: Pose3([0, 0, 0], np.diag([1.0, 1.0, -1.0])), InputError, "reflection"),
        (lambda: Pose3.from_quaternion([0, 0, 0], [1, 1, 0, 0]), InputError, "unit quaternion"),
        (lambda: Pose3.from_quaternion([0, 0, 0], "abcd"), InputTypeError, "numbers"),
        (lambda: Pose3.from_planar((1.0, 2.0, 0.0)), InputTypeError, "Pose"),
    ],
)
def test_pose3_refuses_bad_input(make, error, words: str) -> None:
    with pytest.raises(error, match=re.escape(words)):
        make()


# --- solve's checks --------------------------------------------------------------------------

A = Pose3(np.zeros(3), np.eye(3))
B = Pose3(np.array([60.0, 20.0, 10.0]), Rotation.from_rotvec([0.2, 0.4, 1.0]).as_matrix())


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(EI_y=-1.0), InputError, "EI_y"),
        (dict(EI_y=1e30), InputError, "differ by a factor"),
        (dict(GJ="1"), InputTypeError, "GJ"),
        (dict(gravity=(0, 1)), InputError, "gravity"),
        (dict(natural_curvature=(0, 0, math.inf)), InputError, "natural_curvature"),
        (dict(yield_strain=0.01), InputError, "needs radius"),
        (dict(segments=1), InputError, "segments"),
        (dict(steps=0), InputError, "steps"),
        (dict(accuracy=1e-20), InputError, "accuracy"),
        (dict(guess="shape"), InputTypeError, "guess"),
        (dict(stability=1), InputTypeError, "stability"),
    ],
)
def test_solve_refuses_bad_input(kwargs: dict, error, words: str) -> None:
    with pytest.raises(error, match=words):
        rod3d.solve(A, B, 100.0, **{**STIFF, **kwargs})


def test_a_strip_at_the_largest_stiffness_ratio_keeps_its_margin() -> None:
    """A strip bent into a U (the planar wire of the semicircle task), its stiff axis 1e4 times
    its weak one and then MAX_STIFFNESS_RATIO times its softest stiffness, GJ: the margin (the
    twist mode's) stays within 0.1 %. Beyond the ratio the check loses its digits: refused."""
    start, end = Pose(0.0, 0.0, math.pi / 2), Pose(150.0, 0.0, -math.pi / 2)
    planar = gnb.solve(start, end, 240.0)
    margins = [
        rod3d.solve(
            Pose3.from_planar(start), Pose3.from_planar(end), 240.0, EI_y=ratio, EI_z=1.0, GJ=0.77, guess=planar
        ).stability_margin
        for ratio in (1e4, 0.77 * rod3d.MAX_STIFFNESS_RATIO)
    ]
    assert margins[0] > 0.0
    assert margins[1] == pytest.approx(margins[0], rel=1e-3)


def test_solve_refuses_poses_that_are_not_pose3() -> None:
    with pytest.raises(InputTypeError, match="Pose3"):
        rod3d.solve(Pose(0, 0, 0), B, 100.0, **STIFF)


def test_grippers_the_length_apart_are_infeasible() -> None:
    with pytest.raises(InfeasibleError):
        rod3d.solve(A, B, float(np.linalg.norm(B.position)) * 0.999, **STIFF)


# --- the chart -------------------------------------------------------------------------------


def test_the_chart_lifts_the_planar_chart() -> None:
    """Costates (0, 0, m, n_x, n_y, 0) at a planar base: planner.rod's shape at z = 0, and its
    in-plane Jacobian block (x, y, θ_z over m, n_x, n_y) is planner.rod's."""
    base = Pose(1.0, 2.0, 0.4)
    a = np.array([1.5, -3.0, 4.0])
    planar = rod.integrate(base, a, 100.0, steps=1024)
    chart = rod3d.from_costates(Pose3.from_planar(base), [0, 0, *a, 0], 100.0, steps=1024, **STIFF)
    assert np.abs(chart.positions[:, 0] - planar.x[0]).max() <= 1e-9
    assert np.abs(chart.positions[:, 1] - planar.y[0]).max() <= 1e-9
    assert np.abs(chart.positions[:, 2]).max() == 0.0
    block = chart.jacobian[:, [0, 1, 5]][:, :, [2, 3, 4]]
    assert np.abs(block - planar.jac[0]).max() <= 1e-8 * np.abs(planar.jac[0]).max()  # both in the base frame


def test_the_chart_jacobian_is_the_derivative_of_its_end_pose() -> None:
    start = Pose3(np.array([1.0, 2.0, 3.0]), Rotation.from_rotvec([0.5, -0.2, 0.1]).as_matrix())
    a = np.array([0.5, -1.0, 2.0, 1.0, -2.0, 0.5])
    kw = dict(gravity=(0, 0, -0.02), natural_curvature=(0.01, 0.0, -0.02), **STIFF)
    chart = rod3d.from_costates(start, a, 50.0, **kw)
    J = np.empty((6, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1e-6
        plus, minus = rod3d.from_costates(start, a + e, 50.0, **kw), rod3d.from_costates(start, a - e, 50.0, **kw)
        J[:3, k] = start.rotation.T @ (plus.positions[-1] - minus.positions[-1]) / 2e-6 / 50.0
        turn = Rotation.from_matrix(plus.rotations[-1] @ minus.rotations[-1].T).as_rotvec()
        J[3:, k] = start.rotation.T @ turn / 2e-6
    assert np.abs(J - chart.jacobian[-1]).max() <= 1e-7 * np.abs(J).max()


def test_a_chart_shape_is_an_equilibrium_solve_returns() -> None:
    a = np.array([1.0, -2.0, 3.0, 4.0, -1.0, 2.0])
    chart = rod3d.from_costates(A, a, 120.0, steps=512, **STIFF)
    r = rod3d.solve(A, chart.end, 120.0, guess=chart, **STIFF)
    assert np.abs(r.positions - chart.positions[::8]).max() <= 1e-7 * 120.0
    assert r.elastic_energy == pytest.approx(chart.elastic_energy, rel=1e-8)
    assert np.abs(r.start_moment + chart.internal_moment[0]).max() <= 1e-7 * np.abs(chart.internal_moment).max()
    assert r.stable == chart.stable


# --- strain, contact -------------------------------------------------------------------------


def test_strain_is_curvature_times_radius_and_elastic_against_the_yield() -> None:
    r = rod3d.solve(A, B, 100.0, radius=0.1, yield_strain=0.01, **STIFF)
    bend = np.hypot(r.curvature[:, 1], r.curvature[:, 2])
    assert r.max_bending_strain == pytest.approx(0.1 * bend.max(), rel=1e-12)
    assert r.max_torsional_strain == pytest.approx(0.1 * np.abs(r.curvature[:, 0]).max(), rel=1e-12)
    g_over_e = STIFF["GJ"] / (STIFF["EI_y"] + STIFF["EI_z"])
    eq = 0.1 * np.sqrt(bend**2 + 3 * (g_over_e * r.curvature[:, 0]) ** 2).max()
    assert r.max_strain == pytest.approx(eq, rel=1e-12)
    assert 0.0 < eq < 0.01 and r.elastic is True
    tight = rod3d.solve(A, B, 100.0, radius=0.1, yield_strain=0.9 * eq, guess=r, **STIFF)
    assert tight.elastic is False
    plain = rod3d.solve(A, B, 100.0, guess=r, **STIFF)
    assert plain.max_strain is None and plain.elastic is None


def test_a_wire_whose_ends_meet_touches_itself() -> None:
    """Both grippers at one point, tangents opposite-ish: the loop's ends are in contact;
    an open wire is not, and a radius larger than half the least gap makes it so."""
    loop = rod3d.solve(A, Pose3(np.zeros(3), Rotation.from_rotvec([0, 0, 2.0]).as_matrix()), 100.0, **STIFF)
    assert loop.self_contact and loop.contact_distance <= 1e-9 * 100.0
    assert loop.contact_at is not None
    open_ = rod3d.solve(A, B, 100.0, **STIFF)
    assert not open_.self_contact and open_.contact_at is None
    thick = rod3d.solve(A, B, 100.0, radius=0.51 * open_.contact_distance, guess=open_, **STIFF)
    assert math.isinf(open_.contact_distance) or thick.self_contact


def test_contact_distance_is_the_least_gap_between_far_apart_parts() -> None:
    """A helix of radius 10 and pitch 8: its turns (more than π/κ apart along the wire) are
    2πb·ρ/c apart at their closest (b = pitch/2π, c² = ρ² + b²: the pitch times the cosine of
    the tangent's tilt)."""
    rho, b = 10.0, 8.0 / (2 * math.pi)
    c = math.hypot(rho, b)
    kappa, tau = rho / c**2, b / c**2
    L = 2.6 * 2 * math.pi * c
    GJ, EI = 0.8e3, 1.0e3
    F = tau * (GJ - EI) / c
    a = np.concatenate([[GJ * tau, 0.0, EI * kappa], F * np.array([b / c, 0.0, rho / c]) * L]) * L / EI
    t0 = np.array([0.0, rho, b]) / c
    frame = np.column_stack([t0, [-1.0, 0.0, 0.0], np.cross(t0, [-1.0, 0.0, 0.0])])
    chart = rod3d.from_costates(Pose3(np.array([rho, 0.0, 0.0]), frame), a, L, EI_y=EI, EI_z=EI, GJ=GJ, steps=1024)
    r = rod3d.solve(chart.start, chart.end, L, EI_y=EI, EI_z=EI, GJ=GJ, guess=chart, steps=16)
    assert r.contact_distance == pytest.approx(2 * math.pi * b * rho / c, rel=1e-4)
    assert not r.self_contact
    assert rod3d.solve(chart.start, chart.end, L, EI_y=EI, EI_z=EI, GJ=GJ, guess=r, radius=4.1).self_contact


# --- sweep -----------------------------------------------------------------------------------


def test_sweep_follows_one_branch_and_reports_progress() -> None:
    """The end gripper turned about the chord in steps: each step a warm start from the last,
    all of one branch (the shape moves continuously), progress after each pose."""
    ends = [
        Pose3(B.position, Rotation.from_rotvec(B.position / 64.0 * k * 0.3).as_matrix() @ B.rotation) for k in range(8)
    ]
    seen: list[tuple[str, float]] = []
    results = rod3d.sweep(A, ends, 100.0, progress=lambda stage, f: seen.append((stage, f)), **STIFF)
    assert [f for _, f in seen] == pytest.approx([(k + 1) / 8 for k in range(8)])
    assert {stage for stage, _ in seen} == {"rod3d sweep"}
    for prev, nxt in zip(results, results[1:]):
        assert np.abs(nxt.positions - prev.positions).max() <= 0.2 * 100.0
    cold = rod3d.solve(A, ends[-1], 100.0, guess=results[-2], **STIFF)
    assert np.abs(cold.positions - results[-1].positions).max() <= 1e-7 * 100.0


def test_sweep_refuses_bad_input() -> None:
    with pytest.raises(InputError, match="empty"):
        rod3d.sweep(A, [], 100.0, **STIFF)
    with pytest.raises(InputTypeError, match="sequence"):
        rod3d.sweep(A, B, 100.0, **STIFF)
    with pytest.raises(InputTypeError, match="progress"):
        rod3d.sweep(A, [B], 100.0, progress="yes", **STIFF)


def test_an_exactly_singular_pivot_of_the_second_variation_is_a_point_of_its_spectrum() -> None:
    """The Sturm count at a shift that makes a pivot block exactly singular reports it (no
    determinant) instead of dividing by zero: the zero operator shifted by 0 (a compiled 1/0
    raised ZeroDivisionError once in an exploratory solve)."""
    from planner.rod3d._stability import count

    negative, logdet = count(np.zeros((2, 3, 3)), np.zeros((1, 3, 3)), np.zeros((2, 3, 1)), 0, 0.0)
    assert negative == 0
    assert math.isnan(logdet)
