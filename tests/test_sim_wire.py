"""The MuJoCo wire (1D flexcomp, discrete integrator, Newton) settled between two fixed
clamps, against the GNB (planner.gnb) and a closed form.

Stiffness: EI = E·π r⁴/4 of real wires — the 0.8 mm music wire of configs/wire_cell.toml
(E = 200 GPa, r = 0.4 mm → EI = 4021 N·mm²), a 0.5 mm one of the same steel (EI = 614 N·mm²)
and a 1 mm nitinol wire (E = 75 GPa, r = 0.5 mm → EI = 3682 N·mm²); the GNB gets the same
EI (the unloaded shape does not depend on it, the simulated dynamics do).

Distance: the largest distance between points of equal arc length (planner.jobs.wire._evaluate), which
also sees the wire sliding along itself; tolerance 0.1 % of the length (issue 8).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import gnb
from planner.config import WireSpec, load_config
from planner.geometry import Pose
from planner.jobs.wire._evaluate import wire_distance
from sim import wire as sw
from sim.sample import SimSample

pytestmark = pytest.mark.mujoco

MUSIC = load_config(Path(__file__).resolve().parents[1] / "configs" / "wire_cell.toml").wire
THIN = WireSpec(length=1.0, radius=0.25, youngs_modulus=200e3, yield_strain=0.01, density=7850.0)
NITINOL = WireSpec(length=1.0, radius=0.5, youngs_modulus=75e3, yield_strain=0.04, density=6450.0)
D = math.radians

# name: (start, end, length mm, wire). Seed angles are clockwise (README, Conventions).
CASES = {
    # seed 000, Task 1 (Horn): B1 (0, 0) at −90° cw, B2 (150, 0) at +90° cw; GNB 240 of Table 1
    "task1": (Pose(0, 0, D(90)), Pose(150, 0, D(-90)), 240.0, MUSIC),
    # seed 000, Task 3: B1 (0, 0), B2 (150, 150), both 60° cw; GNB 294 of Table 3
    "task3": (Pose(0, 0, D(-60)), Pose(150, 150, D(-60)), 294.0, MUSIC),
    # seed 000, Task 2 (−60° / +60° cw), GNB 185, the thin wire
    "task2": (Pose(0, 0, D(60)), Pose(150, 0, D(-60)), 185.0, THIN),
    # seed 000, Task 4: B2 (150, −150), −60° cw at B1, 0° at B2; length 260 (the CBS length)
    "task4": (Pose(0, 0, D(60)), Pose(150, -150, 0.0), 260.0, NITINOL),
    # the demo job's goal (configs/wire_cell.toml): a tilted, tensioned arch
    "demo_goal": (Pose(20, 30, D(60)), Pose(160, 60, D(-60)), 240.0, MUSIC),
    # a taut, nearly straight wire: tension T L²/EI ≈ 18, the hardest case for the edge constraints
    "taut": (Pose(0, 0, D(20)), Pose(200, 0, D(-20)), 210.0, MUSIC),
}


def with_length(wire: WireSpec, length: float) -> WireSpec:
    return WireSpec(
        length=length,
        radius=wire.radius,
        youngs_modulus=wire.youngs_modulus,
        yield_strain=wire.yield_strain,
        density=wire.density,
    )


def settled(start: Pose, end: Pose, wire: WireSpec, **kw) -> SimSample:
    model, data, h = sw.build_clamped_wire(wire, start, end, **kw)
    sw.settle(model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    return SimSample(
        t=float(data.time), q=np.zeros(0), tools=(), wire=sw.wire_centreline(data, h).copy(), wire_s=h.mesh.s
    )


@pytest.mark.parametrize("name", list(CASES))
def test_settled_wire_matches_gnb_within_0p1_percent(name):
    start, end, length, wire = CASES[name]
    wire = with_length(wire, length)
    sample = settled(start, end, wire)
    ref = gnb.solve(start, end, length=length, EI=wire.bending_stiffness)
    dev = wire_distance(sample, ref)
    assert dev < 1e-3 * length, f"{name}: {dev:.4f} mm = {100 * dev / length:.4f} % of {length} mm"
    # the ends are where the clamps hold them
    assert np.hypot(*(sample.wire[0] - start.xy)) < 1e-9
    assert np.hypot(*(sample.wire[-1] - end.xy)) < 1e-9


def test_semicircle_matches_the_closed_form():
    """Task 1 with L = π·75: the exact semicircle over the 150 mm chord (seed: GNB gives it)."""
    r = 75.0
    sample = settled(Pose(0, 0, D(90)), Pose(150, 0, D(-90)), with_length(MUSIC, math.pi * r))
    phi = math.pi - sample.wire_s / r
    exact = np.column_stack([r + r * np.cos(phi), r * np.sin(phi)])
    assert np.max(np.hypot(*(sample.wire - exact).T)) < 5e-4 * math.pi * r  # 0.05 % of L


def test_uniform_edges_are_first_order_short_end_edges_second_order():
    """Uniform edges clamp a whole edge: the error halves with twice the edges. Clamped end
    edges e = h/n (e ∝ h²) recover second order: the error quarters. At 0.1 ms steps, so that
    the edge constraints' residual (sim.wire.DEFAULT_TIMESTEP) stays out of the way."""
    start, end, length, wire = CASES["task1"]
    ref = gnb.solve(start, end, length=length, EI=wire.bending_stiffness)

    def error(n: int, fraction: float) -> float:
        return wire_distance(settled(start, end, wire, edges=n, end_fraction=fraction, timestep=1e-4), ref)

    uniform = [error(n, 1.0) for n in (20, 40)]
    assert 1.8 < uniform[0] / uniform[1] < 2.8
    short = [error(n, 1.0 / n) for n in (20, 40)]
    assert 3.5 < short[0] / short[1] < 5.0
    assert short[1] < uniform[1] / 20
    # the default 5 % end edges at 40 edges: 0.0144 % of L; uniform edges would need ~110 for 0.1 %
    assert error(40, sw.DEFAULT_END_FRACTION) < 0.2 * 1e-3 * length < uniform[1]


@settings(max_examples=4, deadline=None)
@given(dx=st.floats(-300, 300), dy=st.floats(-300, 300), turn=st.floats(-math.pi, math.pi))
def test_settled_shape_moves_rigidly_with_the_clamps(dx, dy, turn):
    start, end, length, wire = CASES["task3"]
    c, s = math.cos(turn), math.sin(turn)

    def move(p: Pose) -> Pose:
        return Pose(c * p.x - s * p.y + dx, s * p.x + c * p.y + dy, p.heading + turn)

    base = settled(start, end, with_length(wire, length)).wire
    moved = settled(move(start), move(end), with_length(wire, length)).wire
    expected = base @ np.array([[c, s], [-s, c]]) + np.array([dx, dy])
    assert np.max(np.hypot(*(moved - expected).T)) < 1e-4 * length


def test_hermite_start_shape_has_the_wire_length():
    start, end, length, _ = CASES["task3"]
    s = np.linspace(0, length, 2001)
    pts = sw.hermite_shape(start, end, length, s)
    assert np.sum(np.hypot(*np.diff(pts, axis=0).T)) == pytest.approx(length, rel=1e-5)
    assert np.allclose(pts[0], start.xy) and np.allclose(pts[-1], end.xy)


def test_mesh_and_bad_input():
    mesh = sw.WireMesh(240.0, 60, 0.05)
    assert mesh.s[0] == 0 and mesh.s[-1] == 240.0
    assert np.diff(mesh.s)[0] == pytest.approx(0.05 * np.diff(mesh.s)[1])
    assert np.allclose(np.diff(mesh.s)[1:-1], mesh.interior_edge)
    with pytest.raises(ValueError, match="edges"):
        sw.WireMesh(240.0, 3, 0.05)
    with pytest.raises(ValueError, match="end_fraction"):
        sw.WireMesh(240.0, 60, 0.0)
    with pytest.raises(ValueError, match="wire shape"):
        model, data, h = sw.build_clamped_wire(MUSIC, *CASES["task1"][:2])
        sw.set_wire_shape(model, data, h, np.zeros((3, 2)))
    from planner.errors import InfeasibleError

    with pytest.raises(InfeasibleError, match="apart"):
        sw.hermite_shape(Pose(0, 0, 0), Pose(300, 0, 0), 240.0, mesh.s)


def test_settle_reports_non_convergence():
    from planner.errors import ConvergenceError

    model, data, _ = sw.build_clamped_wire(MUSIC, *CASES["task1"][:2])
    with pytest.raises(ConvergenceError, match="did not settle"):
        sw.settle(model, data, max_steps=3)
    assert isinstance(model, mujoco.MjModel)
