"""Invariants of rod3d (hypothesis): rigid motions, scaling, and reversing the wire.

* A rigid motion x ↦ Q x + t of both grippers (and of the load) moves the equilibrium
  rigidly: positions, frames, forces and moments turned by Q; energy and margin unchanged.
  Both are cold starts, so this also checks that the cold start is covariant.
* Scaling the length and the positions by λ (stiffnesses fixed) scales the shape by λ, the
  energy and the moments by 1/λ, the forces by 1/λ², and leaves the margin (μ L²/EI_z) alone.
* Reversing the wire — start and end gripper swapped, each frame turned by π about its
  z-axis so that the tangents point into the wire again — is the same equilibrium run
  backwards: n'(s') = −n(L − s'), m'(s') = −m(L − s'), so the reversed start reactions are
  the original end reactions. Its costates come from the original's end reactions; the
  chart integrated from them must end at the original start gripper.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from planner import rod3d
from planner.rod3d import Pose3

STIFF = dict(EI_y=1.6e3, EI_z=1.0e3, GJ=0.8e3)
L = 120.0
#: Costates of the base configurations (the chart from the identity start gives the end pose).
BASES = [
    np.array([1.0, -2.0, 3.0, 4.0, -1.0, 2.0]),
    np.array([-0.5, 1.5, -2.0, -3.0, 5.0, 0.5]),
    np.array([2.0, 0.3, 0.8, 1.0, 1.0, -6.0]),
]

rotvecs = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3)
shifts = st.lists(st.floats(-500.0, 500.0), min_size=3, max_size=3)


def _base(index: int) -> tuple[Pose3, Pose3]:
    start = Pose3(np.zeros(3), np.eye(3))
    return start, rod3d.from_costates(start, BASES[index], L, **STIFF).end


@pytest.fixture(scope="module")
def solved() -> list[rod3d.Rod3DResult]:
    return [rod3d.solve(*_base(i), L, gravity=(0.0, 0.0, -0.01), **STIFF) for i in range(len(BASES))]


@given(index=st.integers(0, len(BASES) - 1), rotvec=rotvecs, shift=shifts)
def test_a_rigid_motion_moves_the_equilibrium_rigidly(solved: list, index: int, rotvec: list, shift: list) -> None:
    Q, t = Rotation.from_rotvec(rotvec).as_matrix(), np.array(shift)
    start, end = _base(index)
    r = solved[index]
    moved = rod3d.solve(start.moved(Q, t), end.moved(Q, t), L, gravity=Q @ [0.0, 0.0, -0.01], **STIFF)
    assert moved.elastic_energy == pytest.approx(r.elastic_energy, rel=1e-8)
    assert np.abs(moved.positions - (r.positions @ Q.T + t)).max() <= 1e-8 * L
    assert np.abs(moved.rotations - Q @ r.rotations).max() <= 1e-8
    f, m = np.abs(r.internal_force).max(), np.abs(r.internal_moment).max()
    assert np.abs(moved.start_force - Q @ r.start_force).max() <= 1e-7 * f
    assert np.abs(moved.end_moment - Q @ r.end_moment).max() <= 1e-7 * m
    assert moved.stability_margin == pytest.approx(r.stability_margin, abs=1e-6 * (1 + abs(r.stability_margin)))


@given(index=st.integers(0, len(BASES) - 1), scale=st.floats(0.05, 20.0))
def test_scaling_the_wire_scales_energy_forces_and_moments(solved: list, index: int, scale: float) -> None:
    start, end = _base(index)
    r = solved[index]
    big = rod3d.solve(
        start, Pose3(end.position * scale, end.rotation), L * scale, gravity=(0.0, 0.0, -0.01 / scale**3), **STIFF
    )
    assert big.elastic_energy == pytest.approx(r.elastic_energy / scale, rel=1e-8)
    assert np.abs(big.positions - r.positions * scale).max() <= 1e-8 * L * scale
    assert np.abs(big.internal_force * scale**2 - r.internal_force).max() <= 1e-7 * np.abs(r.internal_force).max()
    assert np.abs(big.internal_moment * scale - r.internal_moment).max() <= 1e-7 * np.abs(r.internal_moment).max()
    assert big.stability_margin == pytest.approx(r.stability_margin, abs=1e-6 * (1 + abs(r.stability_margin)))


def _reversed(pose: Pose3) -> Pose3:
    """The gripper seen from the other end of the wire: its frame turned by π about z."""
    return Pose3(pose.position, pose.rotation @ np.diag([-1.0, -1.0, 1.0]))


@pytest.mark.parametrize("index", range(len(BASES)))
def test_the_reversed_wire_is_the_same_equilibrium_backwards(solved: list, index: int) -> None:
    start, end = _base(index)
    r = solved[index]
    a, b = _reversed(end), _reversed(start)
    EI = STIFF["EI_z"]
    costates = np.concatenate([a.rotation.T @ -r.end_moment * L / EI, a.rotation.T @ -r.end_force * L**2 / EI])
    chart = rod3d.from_costates(a, costates, L, gravity=(0.0, 0.0, -0.01), steps=512, **STIFF)
    assert np.abs(chart.positions[-1] - start.position).max() <= 1e-7 * L
    assert np.abs(chart.rotations[-1] - b.rotation).max() <= 1e-7
    back = rod3d.solve(a, b, L, gravity=(0.0, 0.0, -0.01), guess=chart, **STIFF)
    assert back.elastic_energy == pytest.approx(r.elastic_energy, rel=1e-8)
    assert np.abs(back.positions[::-1] - r.positions).max() <= 1e-8 * L
    assert np.abs(back.start_force - r.end_force).max() <= 1e-7 * np.abs(r.internal_force).max()
    assert np.abs(back.end_moment - r.start_moment).max() <= 1e-7 * np.abs(r.internal_moment).max()
    assert back.stability_margin == pytest.approx(r.stability_margin, abs=2 * r.stability_error)
