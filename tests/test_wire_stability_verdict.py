"""The wire job refuses a step whose equilibrium is not verified stable (its stability margin
within its error estimate of zero), like an unstable one, and says which."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import gnb
from planner.config import builtin_config_dir, load_config
from planner.geometry import Curve, Pose
from planner.jobs import wire
from planner.jobs.wire import _plan as wire_plan


@pytest.fixture(scope="module")
def cell() -> wire_plan._Cell:
    return wire_plan._Cell.from_config(load_config(builtin_config_dir() / "wire_cell.toml"))


def _solve(cell: wire_plan._Cell, start: Pose, end: Pose, **kwargs: object) -> gnb.GNBResult:
    spec = cell.wire
    return gnb.solve(start, end, spec.length, EI=cell.EI, radius=spec.radius, yield_strain=spec.yield_strain, **kwargs)  # type: ignore[arg-type]


def test_a_loop_free_to_slide_is_refused_as_not_verified_stable(cell: wire_plan._Cell) -> None:
    """Grippers facing each other along the chord, the wire 10 % longer, one extra turn: the
    loop slides along the taut wire at no cost (converged margin 0, see
    tests/test_gnb_stability_convergence.py); GNB's margin is within its error of 0."""
    L = cell.wire.length
    w = _solve(cell, Pose(0, 0, 0), Pose(L / 1.1, 0, 0), winding=1)
    assert w.stability_verdict == "not verified stable"
    with pytest.raises(
        wire.StepFailure,
        match=r"^step 3 of \d+: the wire equilibrium is not verified stable "
        r"\(stability margin \S+ ± \S+: within its error estimate of zero",
    ):
        wire_plan._check_shape(cell, w, None, 3)


def test_an_unstable_step_is_refused_as_unstable(cell: wire_plan._Cell) -> None:
    """The S-shaped second buckling mode between aligned clamps (tests/test_gnb_seed.py)."""
    L = cell.wire.length
    bump = _solve(cell, Pose(0, 0, 0), Pose(L / 1.5, 0, 0))
    s_mode = _solve(cell, Pose(0, 0, 0), Pose(L / 1.5, 0, 0), guess=_s_curve(bump), elements=256)
    assert s_mode.stability_verdict == "unstable"
    with pytest.raises(
        wire.StepFailure,
        match=r"^step 4 of \d+: the wire equilibrium is unstable \(stability "
        r"margin -\S+ ± \S+: a conjugate point, it would snap\)",
    ):
        wire_plan._check_shape(cell, s_mode, None, 4)


def _s_curve(w: gnb.GNBResult) -> Curve:
    """An S over ``w``'s arc length: heading 1.2 (sin 3πσ − sin πσ / 3), zero at both ends."""
    sig = (w.s - w.s[0]) / w.length
    th = 1.2 * (np.sin(3 * math.pi * sig) - np.sin(math.pi * sig) / 3)
    k = 1.2 * math.pi * (3 * np.cos(3 * math.pi * sig) - np.cos(math.pi * sig) / 3) / w.length
    return Curve(s=w.s, x=w.x, y=w.y, heading=th, curvature=k)
