"""The elastic wire as a MuJoCo 4 1D ``flexcomp``, clamped at both ends.

Model (SI inside MuJoCo, millimetres in every function of this module that takes or
returns positions — the planner's unit):

* A ``flexcomp type="direct" dim="1"`` of ``edges`` capsules with ``<elasticity young=E>``
  (discrete elastic rod: bending energy ``E I |κb − κb₀|² / (ℓ₀ + ℓ₁)`` per interior vertex,
  ``I = π r⁴/4`` from the flex radius) and ``<edge equality="true">`` (inextensible edges).
  What the flex needs of a rod is a :class:`FlexRod` (length, radius, E, mass):
  :func:`wire_rod` for a round wire; a rod of another section gives the flex the radius of
  the same ``I`` (the hot blade: :func:`sim.hotblade.blade_rod`).
* **Mass.** MuJoCo gives every vertex of a flexcomp the same mass, ``mass / (edges + 1)``;
  the clamped vertices' share is lost. The flex's ``mass`` is therefore set so that every
  vertex carries the mass of one interior edge, ``μ h`` (``μ`` the rod's mass per length):
  the lumped mass of a free vertex, whose two edges are interior edges.
* **Clamping.** A flexcomp pins points only to its parent body. The wire is declared in
  the world body with its first two and last two points pinned; after parsing, the flex's
  vertex bodies of points 0, 1 are moved to the first clamp body and of points n−1, n to
  the second (vertex coordinates in the clamp frames). A clamp frame's x axis is the wire
  tangent there, pointing from the first gripper to the second; point 0 (n) sits at the
  first (second) clamp's origin. The pinned end edges carry no twist joint: they fix the
  rod's end tangents — the clamped boundary condition of the GNB.
* **Short end edges.** The clamped edge is rigid, so the boundary condition acts over its
  whole length; uniform edges make the shape converge only to first order in the edge
  length. The points are ``0, e, e + h, …, L − e, L`` with ``e = end_fraction · h``: the
  error then falls like ``e + h²``.
* **Rest shape.** Vertices bent in ``qpos0`` keep their bend as rest curvature, so the
  wire is laid out *straight* in the model (``qpos0``) and the curved shape is set through
  ``qpos`` (:func:`set_wire_shape`).
* **Torsion.** MuJoCo's 1D flex is a discrete elastic rod with twist: every unclamped edge
  has a hinge (``<name>_twist_<i>``) about its tangent, a vertex stores the twist energy
  ``G J Δθ² / (ℓ₀ + ℓ₁)`` with ``J = π r⁴/2``, and a clamped end edge (both its points
  pinned) takes the clamp body's material frame — so the clamps prescribe the end tangents
  *and* the twist, as the Kirchhoff rod's grippers do. ``G`` is the rod's
  :attr:`FlexRod.shear_modulus` (MuJoCo's ``E / (2 (1 + ν))`` with :data:`POISSON` if unset).
* **Plane and gravity.** ``dof="2d"`` (the cell): each free vertex has two slide joints, x
  and y of the world — the wire moves in the table plane, as if supported on a frictionless
  surface. Gravity (−z) then does no work on it; the GNB comparison is without in-plane load.
  ``dof="full"`` (a wire between two :class:`~planner.rod3d.Pose3` grippers,
  :func:`build_clamped_wire`): three slides per vertex, the wire free in space.
* **Integrator.** ``discrete`` with the Newton solver: rod elasticity and the edge
  constraints are implicit in position, so a wire laid near its equilibrium settles in
  tens to hundreds of steps (at 0.5 ms: 62 for the seed's Task 1, ~640 for Task 4). The
  time step is set by the edge constraints' length residual (:data:`DEFAULT_TIMESTEP`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from planner.config import WireSpec
from planner.errors import ConvergenceError, InfeasibleError
from planner.geometry import Curve, Pose
from planner.rod3d import Pose3
from planner.types import FloatArray

MM = 1e-3  # metres per millimetre
DEFAULT_EDGES = 40
DEFAULT_END_FRACTION = 0.05
#: Rayleigh damping of the rod's elasticity (s): damping ratio ≈ 0.2 at the first bending
#: mode of the demo wire (≈ 60 Hz); the quasi-static shapes do not depend on it.
DEFAULT_WIRE_DAMPING = 1e-3
#: Edge-equality solref (a stiff time constant; under ``discrete`` equality rows are not
#: clamped to 2 timesteps). The length residual that remains is set by the time step,
#: see :data:`DEFAULT_TIMESTEP`; neither this solref nor solimp nor refsafe changes it.
EDGE_SOLREF = (1e-6, 1.0)
#: Time step (s). Under the ``discrete`` integrator an edge-equality row settles with a
#: length residual ∝ T h² n² (T the wire tension, h the step, n the edges): the wire comes
#: out *shorter* than it is. Measured on a taut 210 mm music wire (T = 1.6 N, T L²/EI ≈ 18):
#: length strain −3.0e-3 with 60 edges at 1 ms (shape off by 0.48 % of L), −1.35e-3 with 40
#: edges at 1 ms, −3.4e-4 with 40 edges at 0.5 ms (0.05 %), −2.0e-4 with 60 at 0.25 ms
#: (0.03 %). 40 edges at 0.5 ms keep every tested shape within 0.06 % of L and the wire cell
#: about twice faster than real time on one core (60 edges at 0.25 ms: slower than real time).
DEFAULT_TIMESTEP = 5e-4
#: Solver iterations; MuJoCo's default 100 is too few for the effective-metric solve of a
#: wire of more than ~40 edges (MuJoCo then warns that the M + h²K solve is under-converged).
SOLVER_ITERATIONS = 1000
POISSON = 0.3  # steel; enters only the torsional stiffness (a planar wire does not load it)
#: The flex's vertex degrees of freedom: ``"2d"`` (x, y slides: the table plane) or ``"full"`` (x, y, z).
DOFS = {"2d": 2, "full": 3}


@dataclass(frozen=True)
class WireMesh:
    """Arc length (mm) of the wire's ``edges + 1`` points: ``0, e, e + h, …, L − e, L``."""

    length: float
    edges: int
    end_fraction: float

    def __post_init__(self) -> None:
        if not (self.length > 0 and math.isfinite(self.length)):
            raise ValueError(f"wire length must be positive and finite, got {self.length!r}")
        if not (isinstance(self.edges, int) and self.edges >= 4):
            raise ValueError(f"wire edges must be an integer >= 4, got {self.edges!r}")
        if not 0 < self.end_fraction <= 1:
            raise ValueError(f"end_fraction must be in (0, 1], got {self.end_fraction!r}")

    @property
    def interior_edge(self) -> float:
        """Length h (mm) of the interior edges."""
        return self.length / (self.edges - 2 + 2 * self.end_fraction)

    @property
    def end_edge(self) -> float:
        """Length e (mm) of the two clamped end edges."""
        return self.end_fraction * self.interior_edge

    @property
    def s(self) -> FloatArray:
        e, h = self.end_edge, self.interior_edge
        s = np.concatenate([[0.0], e + h * np.arange(self.edges - 1), [self.length]])
        s[-2] = self.length - e  # exact, free of round-off
        return s


@dataclass(frozen=True)
class FlexRod:
    """The elastic rod a flexcomp models: ``length`` (mm), ``radius`` (mm) of the flex, whose
    ``π r⁴/4`` is the rod's second moment of area about its bending axis, Young's modulus
    ``youngs_modulus`` (MPa = N/mm²), ``mass`` (kg) and the shear modulus ``shear_modulus``
    (MPa) of its torsional stiffness ``G π r⁴/2`` (None: MuJoCo's ``E / (2 (1 + ν))`` with
    :data:`POISSON`)."""

    length: float
    radius: float
    youngs_modulus: float
    mass: float
    shear_modulus: float | None = None

    def __post_init__(self) -> None:
        for name in ("length", "radius", "youngs_modulus", "mass", "shear_modulus"):
            value = getattr(self, name)
            if value is None and name == "shear_modulus":
                continue
            if not (value > 0 and math.isfinite(value)):
                raise ValueError(f"rod {name} must be positive and finite, got {value!r}")

    @property
    def bending_stiffness(self) -> float:
        """EI (N·mm²) of the flex: ``E π r⁴/4``."""
        return self.youngs_modulus * math.pi * self.radius**4 / 4.0

    @property
    def torsional_stiffness(self) -> float:
        """GJ (N·mm²) of the flex: ``G π r⁴/2`` (a round section's torsion constant, J = 2I)."""
        g = self.youngs_modulus / (2.0 * (1.0 + POISSON)) if self.shear_modulus is None else self.shear_modulus
        return g * math.pi * self.radius**4 / 2.0


def wire_rod(wire: WireSpec) -> FlexRod:
    """The round wire of ``wire`` as a flex rod (its own radius; mass ``ρ π r² L``)."""
    mass = wire.density * math.pi * (wire.radius * MM) ** 2 * wire.length * MM
    return FlexRod(length=wire.length, radius=wire.radius, youngs_modulus=wire.youngs_modulus, mass=mass)


@dataclass(frozen=True)
class WireHandles:
    """Indices of the compiled wire: flex ``flex_id`` with ``nvert`` vertices from
    ``vert_adr``; free vertex i (2 ≤ i ≤ n−2) has its ``dims`` slides (x, y and, for
    ``dof="full"``, z) at ``qpos_adr[i-2]``, ``qpos_adr[i-2] + 1``, …, measured from
    ``rest[i-2]`` (m); ``mesh`` gives the arc lengths."""

    name: str
    flex_id: int
    vert_adr: int
    nvert: int
    qpos_adr: NDArray[np.int64]
    dof_adr: NDArray[np.int64]
    rest: FloatArray
    clamp_bodies: tuple[int, int]
    mesh: WireMesh

    @property
    def dims(self) -> int:
        """2 for a wire in the table plane (``dof="2d"``), 3 for a wire in space (``dof="full"``)."""
        return int(self.rest.shape[1])


def add_flexcomp(
    parent: ET.Element,
    name: str,
    rod: FlexRod,
    mesh: WireMesh,
    rest: Pose,
    height: float,
    damping: float = DEFAULT_WIRE_DAMPING,
    dof: str = "2d",
) -> ET.Element:
    """Append the rod's ``flexcomp`` to the MJCF body element ``parent`` (the world body).

    The rod is laid straight from ``rest`` (mm, rad) along its heading at ``height`` (m);
    its end points are pinned here and moved to the clamps by :func:`clamp_ends`. Every
    vertex gets the mass ``μ h`` of an interior edge (see the module docstring). ``dof``:
    a key of :data:`DOFS`.
    """
    if not math.isclose(rod.length, mesh.length, rel_tol=1e-12):
        raise ValueError(f"the rod is {rod.length!r} mm long, its mesh {mesh.length!r} mm")
    if dof not in DOFS:
        raise ValueError(f"dof must be one of {sorted(DOFS)}, got {dof!r}")
    s = mesh.s * MM
    c, sn = math.cos(rest.heading), math.sin(rest.heading)
    pts = np.column_stack([rest.x * MM + c * s, rest.y * MM + sn * s, np.full_like(s, height)])
    n = mesh.edges
    mass = rod.mass * mesh.interior_edge / rod.length * (n + 1)
    fc = ET.SubElement(
        parent,
        "flexcomp",
        {
            "name": name,
            "type": "direct",
            "dim": "1",
            "dof": dof,
            "point": " ".join(f"{v:.12g}" for v in pts.ravel()),
            "element": " ".join(f"{i} {i + 1}" for i in range(n)),
            "radius": f"{rod.radius * MM:.12g}",
            "mass": f"{mass:.12g}",
            "rgba": "0.75 0.75 0.8 1",
        },
    )
    ET.SubElement(fc, "edge", {"equality": "true", "solref": f"{EDGE_SOLREF[0]:g} {EDGE_SOLREF[1]:g}"})
    elasticity = {"young": f"{rod.youngs_modulus * 1e6:.12g}", "poisson": f"{POISSON:g}", "damping": f"{damping:g}"}
    if rod.shear_modulus is not None:
        elasticity["shear"] = f"{rod.shear_modulus * 1e6:.12g}"
    ET.SubElement(fc, "elasticity", elasticity)
    ET.SubElement(fc, "pin", {"id": f"0 1 {n - 1} {n}"})
    ET.SubElement(fc, "contact", {"contype": "0", "conaffinity": "0", "selfcollide": "none"})
    return fc


def clamp_ends(spec: mujoco.MjSpec, name: str, mesh: WireMesh, clamp_a: str, clamp_b: str) -> None:
    """Move the wire's first edge to body ``clamp_a`` and its last edge to ``clamp_b``
    (vertex coordinates along each clamp's x axis), editing the parsed spec in place."""
    flex = spec.flex(name)
    if flex is None:
        raise ValueError(f"the spec has no flex named {name!r}")
    bodies = list(flex.vertbody)
    if len(bodies) != mesh.edges + 1:
        raise ValueError(f"flex {name!r} has {len(bodies)} vertices, the mesh {mesh.edges + 1}")
    for body in (clamp_a, clamp_b):
        if spec.body(body) is None:
            raise ValueError(f"the spec has no clamp body named {body!r}")
    e = mesh.end_edge * MM
    vert = np.array(flex.vert, dtype=float).reshape(-1, 3)
    bodies[0] = bodies[1] = clamp_a
    bodies[-2] = bodies[-1] = clamp_b
    vert[0], vert[1] = (0.0, 0.0, 0.0), (e, 0.0, 0.0)
    vert[-2], vert[-1] = (-e, 0.0, 0.0), (0.0, 0.0, 0.0)
    flex.vertbody = bodies
    flex.vert = vert.ravel()


def wire_handles(model: mujoco.MjModel, name: str, mesh: WireMesh, clamp_a: str, clamp_b: str) -> WireHandles:
    """Look up the compiled wire ``name`` (built by :func:`add_flexcomp` + :func:`clamp_ends`)."""
    fid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, name)
    if fid < 0:
        raise ValueError(f"the model has no flex named {name!r}")
    qadr, dadr, rest = [], [], []
    dims = int(model.body(f"{name}_2").jntnum[0])
    for i in range(2, mesh.edges - 1):
        body = model.body(f"{name}_{i}")
        j = body.jntadr[0]
        if body.jntnum[0] != dims or dims not in DOFS.values():
            raise ValueError(f"vertex body {name}_{i} has {body.jntnum[0]} joints, expected 2 or 3 (dof='2d', 'full')")
        qadr.append(model.jnt_qposadr[j])
        dadr.append(model.jnt_dofadr[j])
        rest.append(model.body_pos[body.id][:dims].copy())
    return WireHandles(
        name=name,
        flex_id=fid,
        vert_adr=int(model.flex_vertadr[fid]),
        nvert=int(model.flex_vertnum[fid]),
        qpos_adr=np.array(qadr),
        dof_adr=np.array(dadr),
        rest=np.array(rest),
        clamp_bodies=(model.body(clamp_a).id, model.body(clamp_b).id),
        mesh=mesh,
    )


def wire_centreline(data: mujoco.MjData, wire: WireHandles) -> FloatArray:
    """The wire's points (mm, shape (edges + 1, ``wire.dims``): x, y in the plane, x, y, z in
    space) at arc lengths ``wire.mesh.s``.

    Valid after ``mj_forward``/``mj_step`` (reads ``flexvert_xpos``).
    """
    xyz = data.flexvert_xpos[wire.vert_adr : wire.vert_adr + wire.nvert]
    return xyz[:, : wire.dims] / MM


def set_wire_shape(model: mujoco.MjModel, data: mujoco.MjData, wire: WireHandles, xy: FloatArray) -> None:
    """Place the free vertices at ``xy`` (mm, shape (edges + 1, ``wire.dims``), one row per
    mesh point; the four clamped rows are ignored: the clamps place them), zero their
    velocities and run ``mj_forward``."""
    xy = np.asarray(xy, dtype=float)
    if xy.shape != (wire.nvert, wire.dims) or not np.all(np.isfinite(xy)):
        raise ValueError(f"wire shape must be finite with shape ({wire.nvert}, {wire.dims}), got {xy.shape}")
    free = xy[2:-2] * MM - wire.rest
    for k in range(wire.dims):
        data.qpos[wire.qpos_adr + k] = free[:, k]
        data.qvel[wire.dof_adr + k] = 0.0
    mujoco.mj_forward(model, data)


def sample_curve(curve: Curve, mesh: WireMesh) -> FloatArray:
    """Points (mm, shape (edges + 1, 2)) of ``curve`` at the mesh's arc lengths, scaled to
    the curve's length (cubic Hermite interpolation of the samples, :meth:`Curve.at`)."""
    x, y, _, _ = curve.at(curve.s[0] + mesh.s * (curve.length / mesh.length))
    return np.column_stack([x, y])


def _clamp_vectors(start: Pose | Pose3, end: Pose | Pose3) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Positions and tangents of two clamps, both planar (2-vectors) or both spatial (3-vectors)."""
    if isinstance(start, Pose3) and isinstance(end, Pose3):
        return start.position, start.tangent, end.position, end.tangent
    if isinstance(start, Pose) and isinstance(end, Pose):
        return start.xy, start.tangent, end.xy, end.tangent
    kinds = f"{type(start).__name__}, {type(end).__name__}"
    raise TypeError(f"start and end must both be Pose or both Pose3, got {kinds}")


def hermite_shape(start: Pose | Pose3, end: Pose | Pose3, length: float, s: FloatArray) -> FloatArray:
    """An initial wire shape independent of any rod model: the cubic Hermite curve between
    the two clamp poses whose end-tangent magnitude makes its arc length ``length`` (mm),
    sampled by arc length at ``s`` (mm). Raises ``InfeasibleError`` when the clamps are
    farther apart than ``length``. A :class:`~planner.rod3d.Pose3` pair gives the curve in
    space (shape (len(s), 3)), a planar pair in the plane (shape (len(s), 2))."""
    p0, t0, p1, t1 = _clamp_vectors(start, end)
    chord = float(np.linalg.norm(p1 - p0))
    if not chord < length:
        raise InfeasibleError(f"the clamps are {chord:.6g} mm apart, not less than the wire length {length:.6g} mm")
    u = np.linspace(0.0, 1.0, 4001)[:, None]
    basis = (2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2)

    def points(d: float) -> FloatArray:
        return basis[0] * p0 + basis[1] * d * t0 + basis[2] * p1 + basis[3] * d * t1

    def arc(d: float) -> FloatArray:
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points(d), axis=0), axis=1))])

    d = brentq(lambda d: arc(d)[-1] - length, 1e-9 * length, 20.0 * length, xtol=1e-12 * length)
    pts, sc = points(d), arc(d)
    return np.column_stack([np.interp(s, sc, pts[:, k]) for k in range(pts.shape[1])])


def settle(
    model: mujoco.MjModel, data: mujoco.MjData, *, tol: float = 1e-8, min_steps: int = 5, max_steps: int = 20000
) -> int:
    """Step until every generalized velocity is below ``tol`` (m/s or rad/s); return the
    number of steps. Raises ``ConvergenceError`` after ``max_steps``."""
    for k in range(1, max_steps + 1):
        mujoco.mj_step(model, data)
        vmax = float(np.max(np.abs(data.qvel))) if model.nv else 0.0
        if k >= min_steps and vmax < tol:
            return k
    raise ConvergenceError(
        f"the simulation did not settle in {max_steps} steps: max |qvel| = {vmax:.3g} > {tol:g}",
        iterations=max_steps,
        residual=vmax,
    )


def max_deviation(points: FloatArray, curve: Curve) -> float:
    """Largest distance (mm) from ``points`` (N, 2) to the polyline through ``curve``'s samples."""
    pts = np.asarray(points, dtype=float)
    a = np.column_stack([curve.x[:-1], curve.y[:-1]])
    b = np.column_stack([curve.x[1:], curve.y[1:]])
    ab = b - a
    best = np.full(len(pts), np.inf)
    for start in range(0, len(pts), 256):  # chunks keep the (points × segments) arrays small
        p = pts[start : start + 256, None, :]
        t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
        d = np.hypot(*(p - (a + t[..., None] * ab)).transpose(2, 0, 1))
        best[start : start + 256] = d.min(axis=1)
    return float(best.max())


def build_clamped_wire(
    wire: WireSpec | FlexRod,
    start: Pose | Pose3,
    end: Pose | Pose3,
    *,
    edges: int = DEFAULT_EDGES,
    end_fraction: float = DEFAULT_END_FRACTION,
    timestep: float = DEFAULT_TIMESTEP,
    gravity: bool = False,
) -> tuple[mujoco.MjModel, mujoco.MjData, WireHandles]:
    """A wire (or any :class:`FlexRod`) between two fixed clamps at ``start`` and ``end``, for
    checking the simulated shape against the GNB (planar :class:`~planner.geometry.Pose`
    clamps, mm and rad: the wire in the table plane, ``dof="2d"``) or against
    :mod:`planner.rod3d` (:class:`~planner.rod3d.Pose3` clamps: the wire in space,
    ``dof="full"``; the wire leaves each clamp along its x-axis, the clamp frames are the
    wire's material frame). The clamps are mocap bodies, so the wire is compiled straight and
    the clamps are then moved to their poses. The returned data has the clamps in place and
    the free vertices on :func:`hermite_shape` (not yet settled). ``gravity``: MuJoCo's
    −9.81 m/s² along world z on the vertex masses (in the plane it does no work).
    MuJoCo supports mocap clamps of an elastic rod only without elastic damping, so the rod
    here is undamped; the ``discrete`` integrator's own dissipation settles it.
    """
    spatial = len(_clamp_vectors(start, end)[0]) == 3
    rod = wire if isinstance(wire, FlexRod) else wire_rod(wire)
    mesh = WireMesh(rod.length, edges, end_fraction)
    root = ET.Element("mujoco", {"model": "clamped_wire"})
    ET.SubElement(
        root,
        "option",
        {
            "timestep": f"{timestep:g}",
            "integrator": "discrete",
            "solver": "Newton",
            "iterations": str(SOLVER_ITERATIONS),
            "gravity": "0 0 -9.81" if gravity else "0 0 0",
        },
    )
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "body", {"name": "clamp_a", "mocap": "true"})
    ET.SubElement(world, "body", {"name": "clamp_b", "mocap": "true", "pos": f"{rod.length * MM:.12g} 0 0"})
    add_flexcomp(world, "wire", rod, mesh, Pose(0.0, 0.0, 0.0), 0.0, damping=0.0, dof="full" if spatial else "2d")
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    clamp_ends(spec, "wire", mesh, "clamp_a", "clamp_b")
    model = spec.compile()
    data = mujoco.MjData(model)
    handles = wire_handles(model, "wire", mesh, "clamp_a", "clamp_b")
    for body, pose in zip(handles.clamp_bodies, (start, end)):
        pose3 = pose if isinstance(pose, Pose3) else Pose3.from_planar(pose)
        mocap = model.body_mocapid[body]
        data.mocap_pos[mocap] = pose3.position * MM
        data.mocap_quat[mocap] = pose3.quaternion
    _damp_twist(model, "wire", rod, mesh)
    set_wire_shape(model, data, handles, hermite_shape(start, end, rod.length, mesh.s))
    return model, data, handles


def _damp_twist(model: mujoco.MjModel, name: str, rod: FlexRod, mesh: WireMesh) -> None:
    """Damp the flex's twist hinges critically in their slowest mode (the equilibrium does
    not depend on it): m hinges of polar inertia I coupled by the vertices' twist springs
    k = GJ / 2h, both ends clamped, have ω₁ = 2 √(k/I) sin(π / 2(m + 1)); the hinges get
    c = 2 I ω₁. Without it a soft wire (small GJ) twists to and fro for minutes: the
    ``discrete`` integrator's own dissipation acts only on modes faster than the step."""
    dofs = [model.jnt_dofadr[j] for j in range(model.njnt) if model.joint(j).name.startswith(f"{name}_twist")]
    if not dofs:
        return
    inertia = float(np.max(model.dof_M0[dofs] + model.dof_armature[dofs]))
    k = rod.torsional_stiffness * MM**3 / (2.0 * mesh.interior_edge * MM)  # N·m per rad
    omega = 2.0 * math.sqrt(k / inertia) * math.sin(math.pi / (2.0 * (len(dofs) + 1)))
    model.dof_damping[dofs] = 2.0 * inertia * omega


@dataclass(frozen=True)
class SettledWire:
    """A flex settled between two :class:`~planner.rod3d.Pose3` clamps: its points
    ``positions`` (mm, (edges + 1, 3)) at arc lengths ``s`` (mm), its bending stiffness
    ``EI`` (N·mm²) and the simulation ``steps`` it took."""

    s: FloatArray
    positions: FloatArray
    EI: float
    steps: int

    @property
    def bending_energy(self) -> float:
        """The flex's bending energy (N·mm), MuJoCo's discrete elastic rod's: Σ EI |κb|² / (ℓ₀ + ℓ₁)
        over the interior vertices, κb = 2 e₀ × e₁ / (|e₀||e₁| + e₀·e₁) (rest lengths ℓ₀, ℓ₁ of the
        edges e₀, e₁ at the vertex; a straight rest shape). MuJoCo's ``mjData.energy`` leaves it out."""
        e = np.diff(self.positions, axis=0)
        rest = np.diff(self.s)
        dot = np.linalg.norm(e[:-1], axis=1) * np.linalg.norm(e[1:], axis=1) + np.sum(e[:-1] * e[1:], axis=1)
        kb = 2.0 * np.cross(e[:-1], e[1:]) / dot[:, None]
        return float(np.sum(self.EI * np.sum(kb * kb, axis=1) / (rest[:-1] + rest[1:])))


def settle_between(
    start: Pose3,
    end: Pose3,
    rod: FlexRod,
    *,
    gravity: bool = False,
    edges: int = DEFAULT_EDGES,
    end_fraction: float = DEFAULT_END_FRACTION,
    timestep: float = DEFAULT_TIMESTEP,
    max_steps: int = 100_000,
) -> SettledWire:
    """The flex ``rod`` settled in space between grippers at ``start`` and ``end`` (positions
    mm; the wire leaves each along its x-axis, the gripper frames are its material frame at
    the clamps, as in :mod:`planner.rod3d`): :func:`build_clamped_wire` + :func:`settle`.
    Raises ``ConvergenceError`` if it does not settle, ``RuntimeError`` on a MuJoCo warning."""
    model, data, handles = build_clamped_wire(
        rod, start, end, edges=edges, end_fraction=end_fraction, timestep=timestep, gravity=gravity
    )
    steps = settle(model, data, max_steps=max_steps)
    warned = [int(w.number) for w in data.warning]
    if any(warned):
        raise RuntimeError(f"MuJoCo warned while the wire settled (mjData.warning counts {warned})")
    return SettledWire(handles.mesh.s, wire_centreline(data, handles).copy(), rod.bending_stiffness, steps)
