"""Cold start of the 3D rod: the planar GNB equilibrium in the plane that best holds both
grippers, lifted to space, and, when Newton does not converge from it, a homotopy from the
exactly planar problem it solves.

*The plane.* It contains the chord c = p_B − p_A (through p_A); its normal ν is the unit
vector across the chord that is most nearly perpendicular to both gripper tangents (the
eigenvector of the smallest eigenvalue of Σ (t̃ t̃ᵀ) over the tangents' components across
the chord). When that is not unique (both tangents along the chord, or a tie within 1e-9),
ν is the direction across the chord nearest the grippers' z-axes (the largest eigenvalue of
Σ z̃ z̃ᵀ). Its sign makes ν·(z_A + z_B) ≥ 0. A planar configuration (both frames turned
about one axis ν, the chord across it) gets exactly its own plane.

*The planar problem.* Headings are the tangents' directions in the plane; GNB
(:func:`planner.gnb.solve`) solves it with the bending stiffness about ν at the start
(1/(ν̃ᵀK⁻¹ν̃), ν̃ the body y–z components of ν) and the in-plane part of the load.

*The lift.* Along the planar shape (tangent d1, in-plane frame F = [d1, ν × d1, ν]) the
material frame is F rolled about d1 by φ(s), linear from the start gripper's roll φ_A to
the end gripper's φ_B (the difference taken in (−π, π]); its curvature is
u = (φ', κ sin φ, κ cos φ) with κ GNB's, the moment m = R K (u − u0), the force GNB's plus
the out-of-plane load shared by the two grippers. For a planar configuration (rolls zero)
this is GNB's equilibrium itself.

*The homotopy.* If Newton fails from the lift, the problem P(0) whose exact solution the
lift is when the twist is left out — both grippers' frames F rolled by the start gripper's
roll (a round wire) or by none (EI_y ≠ EI_z: bending about z), the in-plane load, no natural
curvature — is solved and continued to the real problem P(1) (:mod:`planner.rod3d._follow`):
both gripper rotations move along the geodesics from P(0)'s to the real ones, the load and
the natural curvature grow linearly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner import gnb
from planner.geometry import Pose
from planner.pose import wrap_angle
from planner.rod3d._flow import NODE
from planner.rod3d._model import Rod
from planner.rod3d._pose3 import Pose3
from planner.rod3d._rotation import matrices, quaternions
from planner.types import FloatArray

#: Eigenvalues of the tangents' matrix within this (relative) tie, and the plane is chosen
#: by the z-axes.
PLANE_TIE = 1e-9
#: About this many GNB elements in the planar start (a multiple of the segments).
PLANAR_ELEMENTS = 128


@dataclass(frozen=True)
class Plane:
    """Origin (the start position), in-plane axes ``ex`` (along the chord) and ``ey``, and the normal."""

    origin: FloatArray
    ex: FloatArray
    ey: FloatArray
    normal: FloatArray


def _across(v: FloatArray, ex: FloatArray) -> FloatArray:
    return v - (v @ ex) * ex


def _unit(v: FloatArray) -> FloatArray:
    return v / math.sqrt(float(v @ v))


def best_plane(start: Pose3, end: Pose3, length: float) -> Plane:
    """The plane of the planar start (see the module)."""
    ta, tb = start.rotation[:, 0], end.rotation[:, 0]
    za, zb = start.rotation[:, 2], end.rotation[:, 2]
    chord = end.position - start.position
    if math.sqrt(float(chord @ chord)) > 1e-12 * length:
        ex = _unit(chord)
    else:  # coincident grippers: the mean tangent stands in for the chord
        mean = ta + tb
        ex = _unit(mean) if float(mean @ mean) > 1e-12 else ta
    # an orthonormal basis (a1, a2) across ex, from the world axis least along ex
    helper = np.eye(3)[int(np.argmin(np.abs(ex)))]
    a1 = _unit(_across(helper, ex))
    a2 = np.cross(ex, a1)
    basis = np.stack([a1, a2])
    tt = sum(np.outer(basis @ t, basis @ t) for t in (ta, tb))
    w, v = np.linalg.eigh(tt)
    if w[1] - w[0] > PLANE_TIE * max(1.0, float(w[1])):
        normal = basis.T @ v[:, 0]
    else:
        zz = sum(np.outer(basis @ z, basis @ z) for z in (za, zb))
        normal = basis.T @ np.linalg.eigh(zz)[1][:, 1]
    normal = _unit(normal)
    if float(normal @ (za + zb)) < 0.0:
        normal = -normal
    return Plane(start.position, ex, np.cross(normal, ex), normal)


def turned_plane(plane: Plane, turn: float) -> Plane:
    """``plane`` turned about its chord axis ``ex`` by ``turn`` (rad, right-handed)."""
    c, s = math.cos(turn), math.sin(turn)
    normal = c * plane.normal - s * plane.ey  # ey = ν × ex, so ex × ν = −ey
    return Plane(plane.origin, plane.ex, np.cross(normal, plane.ex), normal)


def about_chord(X: FloatArray, plane: Plane, turn: float) -> FloatArray:
    """Nondimensional node states (positions from the start) turned rigidly by ``turn``
    (rad) about the chord axis ``plane.ex`` through the start: positions, frames, forces and
    moments alike."""
    k = plane.ex
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    Q = np.eye(3) + math.sin(turn) * K + (1.0 - math.cos(turn)) * (K @ K)
    out = X.copy()
    for j in (0, 7, 10):
        out[:, j : j + 3] = X[:, j : j + 3] @ Q.T
    frames = np.einsum("ab,ibc->iac", Q, matrices(np.ascontiguousarray(X[:, 3:7])))
    out[:, 3:7] = quaternions(np.ascontiguousarray(frames))
    return out


def _heading(plane: Plane, t: FloatArray) -> float:
    x, y = float(t @ plane.ex), float(t @ plane.ey)
    return math.atan2(y, x) if math.hypot(x, y) > 1e-12 else 0.0


def _in_plane_frame(plane: Plane, heading: float) -> FloatArray:
    """F = [d1, ν × d1, ν] for the in-plane tangent of ``heading``."""
    d1 = math.cos(heading) * plane.ex + math.sin(heading) * plane.ey
    return np.column_stack([d1, np.cross(plane.normal, d1), plane.normal])


def _roll(F: FloatArray, R: FloatArray) -> float:
    """The roll about F's x-axis that best turns F onto R (from R's y-axis)."""
    y = R[:, 1]
    return math.atan2(float(y @ F[:, 2]), float(y @ F[:, 1]))


def _roll_x(phi: float) -> FloatArray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@dataclass(frozen=True)
class PlanarStart:
    """A planar equilibrium in the plane's coordinates and what the lift needs: GNB's
    element-node states (x, y, θ, M, n_x, n_y; the start at the origin), the bending
    stiffness it was solved with and the grippers' rolls about their tangents."""

    plane: Plane
    nodes: FloatArray
    EI: float
    rolls: tuple[float, float]

    def frames(self, roll: float) -> tuple[Pose3, Pose3]:
        """The grippers of the planar problem P(0), both frames rolled by ``roll``."""
        first, last = self.nodes[0], self.nodes[-1]
        a = _in_plane_frame(self.plane, float(first[2])) @ _roll_x(roll)
        b = _in_plane_frame(self.plane, float(last[2])) @ _roll_x(roll)
        end = self.plane.origin + last[0] * self.plane.ex + last[1] * self.plane.ey
        return Pose3(self.plane.origin, a), Pose3(end, b)


def _bending_stiffness(start: Pose3, plane: Plane, rod: Rod) -> float:
    """The start frame's bending stiffness about the plane's normal: 1/(ν̃ᵀK⁻¹ν̃) over the
    body y–z components ν̃ of the normal."""
    nu = start.rotation.T @ plane.normal
    across = nu[1] ** 2 + nu[2] ** 2
    K = rod.stiffness
    return float(across / (nu[1] ** 2 / K[1] + nu[2] ** 2 / K[2])) if across > 1e-12 else float(K[2])


def _with_rolls(plane: Plane, nodes: FloatArray, EI: float, start: Pose3, end: Pose3) -> PlanarStart:
    Fa, Fb = _in_plane_frame(plane, float(nodes[0, 2])), _in_plane_frame(plane, float(nodes[-1, 2]))
    return PlanarStart(plane, nodes, EI, (_roll(Fa, start.rotation), _roll(Fb, end.rotation)))


def planar_start(start: Pose3, end: Pose3, rod: Rod, elements: int, winding: int = 0, turn: float = 0.0) -> PlanarStart:
    """GNB's equilibrium in :func:`best_plane` turned by ``turn`` (rad) about the chord, with
    ``winding`` extra turns (raises what :func:`planner.gnb.solve` raises: an
    :class:`~planner.errors.InfeasibleError` when the grippers are the length apart)."""
    plane = best_plane(start, end, rod.length)
    if turn:
        plane = turned_plane(plane, turn)
    ha, hb = _heading(plane, start.rotation[:, 0]), _heading(plane, end.rotation[:, 0])
    chord = float((end.position - start.position) @ plane.ex)
    EI = _bending_stiffness(start, plane, rod)
    f = rod.gravity
    shape = gnb.solve(
        Pose(0.0, 0.0, ha),
        Pose(chord, 0.0, hb),
        rod.length,
        EI=EI,
        gravity=(float(f @ plane.ex), float(f @ plane.ey)),
        elements=elements,
        winding=winding,
        stability=False,
    )
    return _with_rolls(plane, shape.nodes, EI, start, end)


def planar_from(shape: gnb.GNBResult, start: Pose3, end: Pose3, rod: Rod, elements: int) -> PlanarStart:
    """A given planar equilibrium (a :class:`~planner.gnb.GNBResult`, e.g. of the grippers'
    planar poses) in :func:`best_plane`: its nodes turned and shifted so that its start is at
    the origin and its chord along the plane's x-axis, resampled to ``elements``."""
    plane = best_plane(start, end, rod.length)
    G = shape.nodes
    if len(G) != elements + 1:
        sigma, sg = np.linspace(0.0, 1.0, elements + 1), np.linspace(0.0, 1.0, len(G))
        G = np.column_stack([np.interp(sigma, sg, G[:, k]) for k in range(G.shape[1])])
    chord = G[-1, :2] - G[0, :2]
    turn = -math.atan2(chord[1], chord[0]) if float(chord @ chord) > 0.0 else -float(G[0, 2])
    c, s = math.cos(turn), math.sin(turn)
    Rt = np.array([[c, -s], [s, c]]).T
    nodes = np.column_stack([(G[:, :2] - G[0, :2]) @ Rt, G[:, 2] + turn, G[:, 3], G[:, 4:6] @ Rt])
    return _with_rolls(plane, nodes, _bending_stiffness(start, plane, rod), start, end)


def lift(
    planar: PlanarStart, rod: Rod, segments: int, roll: float, twist: float, out_of_plane: bool, natural: bool
) -> FloatArray:
    """Nondimensional node states (segments + 1, NODE) of the planar shape with the
    material frame rolled by ``roll`` + ``twist``·s/L, the out-of-plane load shared by the
    grippers if ``out_of_plane`` and the natural curvature in the moment if ``natural``.
    ``segments`` must divide the planar shape's element count."""
    L, K, EIr = rod.length, rod.stiffness, rod.EI_ref
    plane, nodes = planar.plane, planar.nodes[:: (len(planar.nodes) - 1) // segments]
    s = np.linspace(0.0, 1.0, segments + 1)
    c, sn = np.cos(nodes[:, 2])[:, None], np.sin(nodes[:, 2])[:, None]
    d1 = c * plane.ex + sn * plane.ey
    across = c * plane.ey - sn * plane.ex  # ν × d1
    phi = roll + twist * s
    cp, sp = np.cos(phi)[:, None], np.sin(phi)[:, None]
    R = np.stack([d1, cp * across + sp * plane.normal, cp * plane.normal - sp * across], axis=2)
    kappa = nodes[:, 3] / planar.EI
    u = np.column_stack([np.full_like(s, twist / L), kappa * sp[:, 0], kappa * cp[:, 0]])
    u0 = rod.u0 if natural else np.zeros(3)
    f_out = (rod.gravity @ plane.normal) * plane.normal if out_of_plane else np.zeros(3)
    X = np.empty((segments + 1, NODE))
    X[:, 0:3] = (nodes[:, 0:1] * plane.ex + nodes[:, 1:2] * plane.ey) / L
    X[:, 3:7] = quaternions(np.ascontiguousarray(R))
    force = nodes[:, 4:5] * plane.ex + nodes[:, 5:6] * plane.ey + f_out * L * (0.5 - s)[:, None]
    X[:, 7:10] = force * (L * L / EIr)
    X[:, 10:13] = np.einsum("iab,ib->ia", R, K * (u - u0)) * (L / EIr)
    return X


def twist_between(planar: PlanarStart, turns: int = 0) -> float:
    """The end gripper's roll minus the start gripper's, in (−π, π], plus ``turns`` full turns."""
    return float(wrap_angle(planar.rolls[1] - planar.rolls[0])) + 2.0 * math.pi * turns
