"""The cold start's choice among equilibria of equal potential (planner/rod3d/_cold.py).

A strip (EI_y = EI_z/2) between two grippers facing each other along x with the same frame,
0.8 L apart, buckles about its weak axis: up or down (along ±z). The half turn about the chord
followed by a half-turn roll of the material frame maps the clamps onto themselves and K onto
itself, so the two buckles are twins of equal potential. Which of them a least-potential
choice returns must not depend on the order the search found them in (nor on rounding): the
geometric rule picks the one farther along the best plane's normal (here +z: the tangents lie
along the chord, so the plane is chosen by the grippers' z-axes).
"""

from __future__ import annotations

import numpy as np

from planner import rod3d
from planner.rod3d import Pose3, _cold, _guess
from planner.rod3d._model import Rod, rod_of
from planner.rod3d._newton import Problem, newton
from planner.rod3d._rotation import matrices, quaternions

L = 100.0


def _twins() -> tuple[list[_cold.Candidate], rod3d.Rod3DResult, Problem, Rod, _guess.Plane]:
    start, end = Pose3(np.zeros(3), np.eye(3)), Pose3(np.array([0.8 * L, 0.0, 0.0]), np.eye(3))
    rod = rod_of(L, 500.0, 1000.0, 700.0, None, None)
    prob = rod.problem(start, end, rod3d.DEFAULT_SEGMENTS, rod3d.DEFAULT_STEPS)
    plane = _guess.best_plane(start, end, L)
    r = rod3d.solve(start, end, L, EI_y=500.0, EI_z=1000.0, GJ=700.0)
    X = _guess.about_chord(r._nodes, plane, np.pi)
    rolled = matrices(np.ascontiguousarray(X[:, 3:7])) @ np.diag([1.0, -1.0, -1.0])  # the material half turn
    X[:, 3:7] = quaternions(np.ascontiguousarray(rolled))
    X[0, 3:7] = start.quaternion
    found = []
    for nodes in (r._nodes.copy(), X):
        nodes[0, 3:7] = start.quaternion
        ev, _, factor = newton(nodes, prob, 1e-10, 20)
        found.append(_cold.Candidate("twin", ev, factor, _cold.potential(ev, prob)))
    return found, r, prob, rod, plane


def test_twins_are_chosen_by_geometry_whatever_order_they_are_found_in() -> None:
    (a, b), r, prob, rod, plane = _twins()
    assert abs(a.potential - b.potential) <= 1e-10 * a.potential
    za, zb = a.ev.samples[:, 2], b.ev.samples[:, 2]
    assert np.abs(za + zb).max() <= 1e-8 and np.abs(za).max() > 0.1  # mirror images in z
    up = a if za.sum() > 0 else b
    for order in ([a, b], [b, a]):
        best = _cold.choose(order, prob, rod, plane)
        assert rod3d.STABILITY_THRESHOLD < best.margin
        assert np.array_equal(best.ev.samples, up.ev.samples)
    assert plane.normal[2] > 0.99  # the rule's +ν is +z here
    assert r.positions[:, 2].sum() > 0.0  # the cold start (fast path: GNB's own twin rule) agrees
