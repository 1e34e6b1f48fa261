"""Twin equilibria: which of two equal-energy shapes :func:`planner.gnb.solve` returns.

A configuration of the grippers can be symmetric under a motion of the plane that maps both
gripper poses (and the load) onto themselves:

* the **half turn** about the chord's midpoint (the same heading at both ends, no turning);
* the **chord mirror** (both headings along the chord, no turning — e.g. a wire buckled up or
  down between grippers facing each other; with a pinned end, the start heading along it);
* the **bisector mirror** in the chord's perpendicular bisector (end heading the mirror image
  of the start heading).

Each maps an equilibrium onto an equilibrium of equal energy, its *twin*; which one a
least-energy choice keeps would be decided by rounding, i.e. by the machine. The rule here
decides by geometry measured in the frame of the chord from start to end, so the chosen twin
moves with a rotation, translation or scaling of the whole configuration. Of a shape and its
twins, in this order (tolerance ``GEOMETRY_TIE``, relative to L² and L):

1. the larger signed area to the left of the chord wins (the polygon of the samples closed by
   the straight line from end to start, seen from start towards end) — the half-turn and the
   chord-mirror twins have opposite areas;
2. then the midpoint (in arc length) farther along the chord towards the end — the
   bisector-mirror twins have mirrored midpoints;
3. then the shape that, going from the start, is first farther to the left of the chord than
   the other (the first sample where their distances from the chord differ) — separates any
   twins that tie in 1 and 2 (e.g. S-shapes of zero area whose midpoint is the chord's);
4. then the shape the solver found.

Chord-relative headings at ±π (straight back along the chord) count as +π (:func:`from_chord`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numba
import numpy as np

from planner.geometry import Pose, wrap_angle
from planner.types import FloatArray

Kind = Literal["half turn", "chord mirror", "bisector mirror"]

#: Tolerance of the geometric keys (fractions of L² for areas, of L for lengths): far above
#: the ~1e-10 L by which a converged shape moves between machines, far below the keys of
#: twins that differ (0.01–0.3 on the symmetric test cases; exact zeros where a key cannot
#: tell the twins apart, and the next key decides).
GEOMETRY_TIE = 1e-6
#: A configuration within this of a symmetry (rad for angles; relative to the largest EI;
#: absolute for the loads per EI/L³) has it.
SYMMETRY_TOL = 1e-9
#: A chord-relative angle within this (rad) of −π counts as +π (:func:`from_chord`).
OPPOSITE_TOL = 1e-9


def from_chord(angle: float) -> float:
    """A chord-relative angle (rad) wrapped to (−π, π], except that one within
    ``OPPOSITE_TOL`` of −π counts as +π.

    A heading straight back along the chord is ±π from it, and which of the two rounding
    produced (the chord is an ``atan2`` of differences) would decide between mirror branches,
    e.g. the default turning ±π of a wire that must turn back: the tolerance, far above
    rounding (~1e-15 rad per operation), makes it +π on every machine. Exact angles wrap as
    by :func:`planner.geometry.wrap_angle`.
    """
    a = wrap_angle(angle)
    return a + 2.0 * math.pi if a <= OPPOSITE_TOL - math.pi else a


def chord_direction(start: Pose, end: Pose) -> tuple[float, float]:
    """Unit vector of the chord from ``start`` to ``end``; where the two positions coincide,
    the start heading's direction (the frame the rule is measured in must still turn with
    the grippers)."""
    dx, dy = end.x - start.x, end.y - start.y
    d = math.hypot(dx, dy)
    if d == 0.0:
        return math.cos(start.heading), math.sin(start.heading)
    return dx / d, dy / d


def _chord(start: Pose, end: Pose) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Unit chord t (:func:`chord_direction`), its midpoint, and the start position."""
    s, e = np.array([start.x, start.y]), np.array([end.x, end.y])
    return np.array(chord_direction(start, end)), 0.5 * (s + e), s


def symmetries(
    start: Pose,
    end: Pose,
    turning: float,
    EI: FloatArray,
    gravity: FloatArray,
    pressure: float,
    start_condition: str,
    end_condition: str,
) -> list[Kind]:
    """The symmetries (within ``SYMMETRY_TOL``) of a wire from ``start`` to ``end`` with total
    turning ``turning`` (rad), EI per element (equal elements), dead load ``gravity`` and
    ``pressure`` (both per EI/L³), under which it has twins with the same ends, end conditions
    and turning. A free end has none here.

    Half turn and bisector mirror reverse the wire: they need two clamped ends and EI
    symmetric about the middle. The half turn and the chord mirror swap the sides of the
    wire, so need no pressure; the dead load must map onto itself (zero; along the chord;
    across it). The headings that shape the problem must map onto themselves: a clamp's,
    and at a pinned start the start heading the cold start bends from (it chooses the side
    of a pinned–pinned buckle; with a clamped end the end's clamp does). For the chord
    mirror those headings lie along the chord, and between two clamps the turning they
    prescribe is zero.
    """
    if end_condition == "free":
        return []
    tx, ty = chord_direction(start, end)
    chord_angle = math.atan2(ty, tx)
    phi_s = start.heading - chord_angle
    fx, fy = float(gravity[0]), float(gravity[1])
    no_along = abs(fx * tx + fy * ty) <= SYMMETRY_TOL
    no_across = abs(tx * fy - ty * fx) <= SYMMETRY_TOL
    no_pressure = abs(pressure) <= SYMMETRY_TOL
    flat = abs(turning) <= SYMMETRY_TOL
    held_end = end_condition == "clamped"
    both_held = start_condition == "clamped" and held_end
    half_turn = both_held and flat and no_along and no_across and no_pressure
    bisector = both_held and no_along and abs(math.remainder(2.0 * phi_s + turning, 2.0 * math.pi)) <= SYMMETRY_TOL
    if (half_turn or bisector) and float(np.abs(EI - EI[::-1]).max()) > SYMMETRY_TOL * float(EI.max()):
        half_turn = bisector = False  # the reversed wire is another wire
    start_shapes = start_condition == "clamped" or not held_end
    along_start = not start_shapes or abs(math.sin(phi_s)) <= SYMMETRY_TOL
    along_end = not held_end or abs(math.sin(end.heading - chord_angle)) <= SYMMETRY_TOL
    chord_mirror = along_start and along_end and (flat or not both_held) and no_across and no_pressure
    out: list[Kind] = []
    if half_turn:
        out.append("half turn")
    if chord_mirror:
        out.append("chord mirror")
    if bisector:
        out.append("bisector mirror")
    return out


def _image_points(points: FloatArray, start: Pose, end: Pose, kind: Kind) -> FloatArray:
    """Positions (N, 2) of the twin under ``kind`` of a wire sampled at ``points`` (N, 2),
    uniformly in arc length from start to end (the twin's samples in the same order)."""
    t, mid, s = _chord(start, end)
    if kind == "half turn":
        return 2.0 * mid - points[::-1]
    if kind == "chord mirror":
        return s + (points - s) @ (2.0 * np.outer(t, t) - np.eye(2))
    return mid + (points[::-1] - mid) @ (np.eye(2) - 2.0 * np.outer(t, t))


def image_nodes(nodes: FloatArray, start: Pose, end: Pose, kind: Kind) -> FloatArray:
    """Node states (x, y, θ, M, n_x, n_y) (n + 1, 6) of the twin under ``kind`` (headings
    continuous from the start heading; M is EIκ, n the force of the part beyond on the part
    before)."""
    t, _, _ = _chord(start, end)
    out = np.empty_like(nodes)
    th, m, n = nodes[:, 2], nodes[:, 3], nodes[:, 4:6]
    out[:, :2] = _image_points(nodes[:, :2], start, end, kind)
    if kind == "half turn":  # θ'(σ) = θ(1 − σ), κ' = −κ(1 − σ), n' = n(1 − σ)
        out[:, 2] = th[::-1] + (th[0] - th[-1])
        out[:, 3] = -m[::-1]
        out[:, 4:] = n[::-1]
    elif kind == "chord mirror":  # θ' − χ = −(θ − χ), κ' = −κ, n' mirrored
        out[:, 2] = 2.0 * th[0] - th
        out[:, 3] = -m
        out[:, 4:] = n @ (2.0 * np.outer(t, t) - np.eye(2))
    else:  # θ'(σ) − χ = −(θ(1 − σ) − χ), κ' = κ(1 − σ), n' = −mirrored
        out[:, 2] = th[0] + th[-1] - th[::-1]
        out[:, 3] = m[::-1]
        out[:, 4:] = -(n[::-1] @ (np.eye(2) - 2.0 * np.outer(t, t)))
    return out


#: How each symmetry maps the keys (area, along) and the chord-frame offsets v(σ) of a shape
#: onto its twin's: signs, and whether the offsets are reversed (σ → 1 − σ).
_KEY_MAPS: dict[Kind, tuple[float, float, float, bool]] = {
    "half turn": (-1.0, -1.0, -1.0, True),
    "chord mirror": (-1.0, 1.0, -1.0, False),
    "bisector mirror": (1.0, -1.0, 1.0, True),
}


@numba.njit(cache=True)
def _area_along(x: FloatArray, y: FloatArray, sx: float, sy: float, tx: float, ty: float) -> tuple[float, float]:
    """Keys 1 and 2 of the module docstring for samples (x, y) uniform in arc length: the
    signed area left of the chord (polygon closed from the last sample to the first) and the
    arc-length midpoint's position along the chord beyond the middle of the polygon's ends.
    (sx, sy): the start; (tx, ty): the unit chord."""
    n = len(x)
    u0 = (x[0] - sx) * tx + (y[0] - sy) * ty
    v0 = (y[0] - sy) * tx - (x[0] - sx) * ty
    u, v, twice = u0, v0, 0.0
    mid, frac = (n - 1) // 2, 0.5 * (n - 1) - (n - 1) // 2
    u_mid = u0
    for i in range(1, n):
        un = (x[i] - sx) * tx + (y[i] - sy) * ty
        vn = (y[i] - sy) * tx - (x[i] - sx) * ty
        twice += u * vn - un * v
        if i == mid:
            u_mid = un
        elif i == mid + 1:
            u_mid += frac * (un - u_mid)
        u, v = un, vn
    twice += u * v0 - u0 * v
    return -0.5 * twice, u_mid - 0.5 * (u0 + u)


def pick(points: FloatArray, start: Pose, end: Pose, kinds: Sequence[Kind], length: float) -> int:
    """Which of a shape and its twins the rule picks: 0 for the shape (sampled (N, 2)
    uniformly in arc length from start to end), i for its twin under ``kinds[i - 1]``.

    The twins' keys follow from the shape's exactly (:data:`_KEY_MAPS`); ties go to the
    earlier candidate."""
    t, _, s = _chord(start, end)
    area, along = _area_along(points[:, 0], points[:, 1], float(s[0]), float(s[1]), float(t[0]), float(t[1]))
    maps = [(1.0, 1.0, 1.0, False)] + [_KEY_MAPS[k] for k in kinds]
    v: FloatArray | None = None
    best = 0
    for i in range(1, len(maps)):
        (a, b), (a_best, b_best) = (
            (maps[i][0] * area, maps[i][1] * along),
            (maps[best][0] * area, maps[best][1] * along),
        )
        if abs(a - a_best) > GEOMETRY_TIE * length**2:
            better = a > a_best
        elif abs(b - b_best) > GEOMETRY_TIE * length:
            better = b > b_best
        else:  # key 3: the first sample where the offsets differ
            if v is None:
                d = points - s
                v = d[:, 1] * t[0] - d[:, 0] * t[1]
            vi, vb = (maps[j][2] * (v[::-1] if maps[j][3] else v) for j in (i, best))
            differ = np.flatnonzero(np.abs(vi - vb) > GEOMETRY_TIE * length)
            better = bool(differ.size) and bool(vi[differ[0]] > vb[differ[0]])
        if better:
            best = i
    return best
