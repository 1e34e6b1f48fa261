"""Twin equilibria of the shooting reference, and the twin rule restated for the tests.

Independent of :mod:`planner` (it works on :class:`rod_shooting.RodSolution`). A clamped
configuration can be symmetric under three motions of the plane that map the gripper poses
onto themselves — the half turn about the chord's midpoint, the mirror in the chord and the
mirror in its perpendicular bisector (the last two and the half turn reverse the wire or
the orientation) — and each maps an equilibrium onto an equilibrium of equal energy: its
twin. :func:`twins` builds them from a reference solution, keeps those that hold the same
boundary conditions (heading branch included) and re-shoots each from its own costates, so
every twin returned is a converged shooting solution.

The rule GNB states for choosing among twins (``docs/gnb.md``, "Twins"): the larger signed
area to the left of the chord (the polygon of the samples closed by the line from end to
start), areas within 1e-6 L² tying; then the midpoint farther along the chord towards the
end (within 1e-6 L tying); then the first.
"""

from __future__ import annotations

import math

import numpy as np
import rod_shooting as rs

AREA_TIE = 1e-6
ALONG_TIE = 1e-6


def _mirrors(start, end) -> tuple[np.ndarray, np.ndarray]:
    """Linear parts of the mirrors in the chord and in its perpendicular bisector."""
    t = np.array([end[0] - start[0], end[1] - start[1]])
    t /= np.hypot(*t)
    return 2.0 * np.outer(t, t) - np.eye(2), np.eye(2) - 2.0 * np.outer(t, t)


def _image(sol: rs.RodSolution, start, end, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Positions (2, N) of the twin of ``sol`` under ``kind`` at the same arc lengths, and its
    base costates (m0, nx0, ny0)."""
    chord_mirror, bisector_mirror = _mirrors(start, end)
    P = np.vstack([sol.x, sol.y])
    S, M = np.array(start[:2], float)[:, None], 0.5 * (np.array(start[:2], float) + np.array(end[:2], float))[:, None]
    n0, n1 = np.array([sol.nx[0], sol.ny[0]]), np.array([sol.nx[-1], sol.ny[-1]])
    if kind == "half turn":  # r'(s) = 2M − r(L − s): m' = −m(L − s), n' = n(L − s)
        return 2.0 * M - P[:, ::-1], np.array([-sol.m[-1], *n1])
    if kind == "chord mirror":  # r' = mirror(r): m' = −m, n' = mirror(n)
        return S + chord_mirror @ (P - S), np.array([-sol.m[0], *(chord_mirror @ n0)])
    # bisector mirror, reversed: r'(s) = mirror(r(L − s)), m' = m(L − s), n' = −mirror(n(L − s))
    return M + bisector_mirror @ (P[:, ::-1] - M), np.array([sol.m[-1], *(-(bisector_mirror @ n1))])


def _heading_ok(sol: rs.RodSolution, start, end, kind: str, pinned: bool) -> bool:
    """Whether the twin under ``kind`` keeps the start heading and (clamped end) the total
    turning."""
    chord = math.atan2(end[1] - start[1], end[0] - start[0])
    th0, th1 = sol.theta[0], sol.theta[-1]
    first, turning = {
        "half turn": (th1, th0 - th1),
        "chord mirror": (2 * chord - th0, th0 - th1),
        "bisector mirror": (2 * chord - th1, th1 - th0),
    }[kind]
    start_ok = abs(math.remainder(first - start[2], 2 * math.pi)) < 1e-7
    return start_ok and (pinned or abs(turning - (th1 - th0)) < 1e-7)


def twins(
    sol: rs.RodSolution, start, end, length: float, end_theta: float, pinned: bool = False
) -> list[rs.RodSolution]:
    """``sol`` and its twins under the configuration's symmetries (each re-shot), first ``sol``.
    With a ``pinned`` end only the chord's mirror keeps the ends' kinds."""
    out = [sol]
    for kind in ("chord mirror",) if pinned else ("half turn", "chord mirror", "bisector mirror"):
        if _heading_ok(sol, start, end, kind, pinned):
            P, costates = _image(sol, start, end, kind)
            twin = rs.solve_clamped(start, end, length, end_theta=end_theta, guess=costates, pinned=pinned)
            gap = float(np.max(np.hypot(twin.x - P[0], twin.y - P[1])))
            assert gap < 1e-7 * length, f"the {kind} twin shot from its costates is {gap:.3g} off its image"
            out.append(twin)
    return out


def keys(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(area, along) of a polyline with an odd number of samples equally spaced in arc length."""
    t = np.array([x[-1] - x[0], y[-1] - y[0]])
    t /= np.hypot(*t)
    u = (x - x[0]) * t[0] + (y - y[0]) * t[1]
    v = -(x - x[0]) * t[1] + (y - y[0]) * t[0]
    area = -0.5 * float(np.sum(u[:-1] * v[1:] - u[1:] * v[:-1]))
    return area, float(u[len(u) // 2] - 0.5 * u[-1])


def by_rule(candidates: list[rs.RodSolution], length: float) -> rs.RodSolution:
    """The candidate (equal energies assumed) the twin rule picks."""
    k = [keys(c.x, c.y) for c in candidates]
    top = max(a for a, _ in k)
    left = [i for i, (a, _) in enumerate(k) if a >= top - AREA_TIE * length**2]
    far = max(k[i][1] for i in left)
    return candidates[next(i for i in left if k[i][1] >= far - ALONG_TIE * length)]
