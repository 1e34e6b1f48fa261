"""GNB bad input and invariances: clear errors for impossible or malformed requests;
rigid-motion invariance and the length / stiffness scaling laws (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner import gnb
from planner.errors import ConvergenceError, InfeasibleError, WireplanError
from planner.geometry import Pose

S, E = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)


def test_grippers_farther_apart_than_the_wire_is_long() -> None:
    with pytest.raises(InfeasibleError, match=r"150 apart.*only 120 long"):
        gnb.solve(S, E, 120.0)
    with pytest.raises(InfeasibleError, match="150 apart"):
        gnb.solve(S, E, 150.0)
    assert issubclass(InfeasibleError, WireplanError)


@pytest.mark.parametrize("length", [0.0, -5.0, float("nan"), float("inf")])
def test_bad_length(length: float) -> None:
    with pytest.raises(ValueError, match="length must be a finite positive length"):
        gnb.solve(S, E, length)


@pytest.mark.parametrize("EI", [0.0, -1.0, float("nan"), [1.0, 0.0] * 64])
def test_bad_stiffness(EI: object) -> None:
    with pytest.raises(ValueError, match="EI must be (a finite )?positive"):
        gnb.solve(S, E, 240.0, EI)


def test_stiffness_array_of_the_wrong_length() -> None:
    with pytest.raises(ValueError, match=r"one value per element \(128\)"):
        gnb.solve(S, E, 240.0, np.ones(10))


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"end_condition": "glued"}, "end_condition must be"),
        ({"elements": 1}, "elements must be at least 2"),
        ({"EF": 0.0}, "EF must be a finite positive"),
        ({"gravity": (0.0, float("nan"))}, "gravity must be finite"),
        ({"pressure": float("inf")}, "pressure must be a finite number"),
        ({"radius": 0.5}, "give both radius and yield_strain"),
        ({"guess": "arc"}, "guess must be a GNBResult or a Curve"),
    ],
)
def test_bad_options(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gnb.solve(S, E, 240.0, **kwargs)


def test_missing_end_pose() -> None:
    with pytest.raises(ValueError, match="end must be a Pose"):
        gnb.solve(S, None, 240.0)


def test_non_convergence_reports_iterations_and_residual() -> None:
    with pytest.raises(ConvergenceError) as info:
        gnb.solve(S, E, 410.0, max_iterations=1)
    assert info.value.iterations == 1 and info.value.residual > 1e-12
    assert "after 1 iterations" in str(info.value)


def test_strain_check() -> None:
    w = gnb.solve(S, E, 240.0, radius=0.5, yield_strain=0.01)
    assert w.max_strain == pytest.approx(0.5 * np.max(np.abs(w.curvature)))
    assert w.elastic is (w.max_strain <= 0.01)
    tight = gnb.solve(S, E, 160.0, radius=0.5, yield_strain=0.01)
    assert tight.elastic is False and tight.max_strain > 0.01


poses = st.tuples(st.floats(-500, 500), st.floats(-500, 500), st.floats(-math.pi, math.pi))


@given(poses)
def test_rigid_motion_invariance(motion: tuple[float, float, float]) -> None:
    tx, ty, phi = motion
    c, s = math.cos(phi), math.sin(phi)

    def move(p: Pose) -> Pose:
        return Pose(tx + c * p.x - s * p.y, ty + s * p.x + c * p.y, p.heading + phi)

    a = gnb.solve(S, E, 240.0)
    b = gnb.solve(move(S), move(E), 240.0)
    assert b.bending_energy == pytest.approx(a.bending_energy, rel=1e-9)
    np.testing.assert_allclose(b.x, tx + c * a.x - s * a.y, atol=1e-8 * 240)
    np.testing.assert_allclose(b.y, ty + s * a.x + c * a.y, atol=1e-8 * 240)
    np.testing.assert_allclose(
        b.force, [c * a.force[0] - s * a.force[1], s * a.force[0] + c * a.force[1]], atol=1e-9 * np.max(np.abs(a.force))
    )
    assert b.moment == pytest.approx(a.moment, rel=1e-8)
    assert b.stability_margin == pytest.approx(a.stability_margin, rel=1e-6)


@given(st.floats(0.01, 100.0), st.floats(0.01, 100.0))
def test_length_and_stiffness_scaling(k: float, EI: float) -> None:
    """Scaling all lengths by k: shape scales, energy ∫κ² by 1/k, moments EI/k, forces EI/k²."""
    a = gnb.solve(S, E, 240.0)
    b = gnb.solve(Pose(k * S.x, k * S.y, S.heading), Pose(k * E.x, k * E.y, E.heading), 240.0 * k, EI)
    assert b.bending_energy == pytest.approx(a.bending_energy / k, rel=1e-9)
    assert b.elastic_energy == pytest.approx(a.elastic_energy * EI / k, rel=1e-9)
    np.testing.assert_allclose(b.x, k * a.x, atol=1e-8 * 240 * k)
    np.testing.assert_allclose(b.force, a.force * EI / k**2, rtol=1e-7, atol=1e-12 * EI / k**2)
    assert b.moment == pytest.approx(a.moment * EI / k, rel=1e-8)
    assert b.stable == a.stable
