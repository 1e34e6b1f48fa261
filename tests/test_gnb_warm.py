"""Warm starts change the work, never the answer: a solve from a neighbouring solution equals
the cold solve of the same problem (changed length, stiffness, start pose, load)."""

import math

import numpy as np
import pytest

from planner import gnb
from planner.geometry import Pose

START, END = Pose(0.0, 0.0, math.pi / 2), Pose(150.0, 0.0, -math.pi / 2)


def _same(a, b, L):
    assert a.bending_energy == pytest.approx(b.bending_energy, rel=1e-10)
    assert np.max(np.hypot(a.x - b.x, a.y - b.y)) < 1e-9 * L
    assert np.allclose(a.force, b.force, rtol=1e-8, atol=1e-12)
    assert a.stable == b.stable


@pytest.mark.parametrize("change", ["length", "EI", "rotated start", "gravity", "varying EI"])
def test_warm_start_equals_cold_solve(change):
    guess = gnb.solve(START, END, 240.0)
    start, end, kw = START, END, {"length": 240.0}
    if change == "length":
        kw["length"] = 243.0
    elif change == "EI":
        kw["EI"] = 7.5
    elif change == "rotated start":
        c, s = math.cos(0.05), math.sin(0.05)
        start = Pose(0.0, 0.0, START.heading + 0.05)
        end = Pose(150.0 * c, 150.0 * s, END.heading + 0.05)
    elif change == "gravity":
        kw.update(EI=4000.0, gravity=(0.0, -0.05))
    else:
        kw["EI"] = np.linspace(1.0, 2.0, gnb.DEFAULT_ELEMENTS)
    cold = gnb.solve(start, end, **kw)
    warm = gnb.solve(start, end, guess=guess, **kw)
    _same(warm, cold, kw["length"])
