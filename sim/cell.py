"""The MuJoCo model of a cell, built from a :class:`~planner.config.CellConfig`.

The model is generated as MJCF (with default classes per servo model and per part, the
way MuJoCo Menagerie models are organised), parsed into a :class:`mujoco.MjSpec`, edited
(the wire's far edge moved to the second clamp, :mod:`sim.wire`) and compiled.

Frames and units: MuJoCo works in SI; the world x, y are the config's table coordinates
(mm → m), z is up. Every arm moves in the horizontal plane ``z = PLANE_HEIGHT`` above the
table top (z = 0): hinge joints about z, so gravity (−z, kept on) loads only the bearings.

* Arm ``a`` with links ``L_1..L_n``: static body ``a_base`` at the config's base pose, then
  ``a_link1..a_linkn``, each turned by the hinge joint named as in the config (its range
  the config's limits), each link an aluminium tube with the next joint's servo at its end
  (:mod:`sim.servo` has the masses, gains and their sources). The site ``a_tool`` is the end
  of the last link: its pose is the planner's tool pose (``planner.motion.kinematics.PlanarArm.fk``).
* One position actuator per joint (named like the joint), class = servo model: gain,
  force limit and joint damping/armature as derived in :mod:`sim.servo`; ctrl = target
  angle (rad), limited to the joint range.
* Wire cell: a gripper on each tool; in it the body ``a_clamp`` holds the wire. The clamp
  frame's x axis is the wire tangent (pointing from the first arm's gripper to the
  second's), turned from the tool frame by :data:`TOOL_YAW` — the left arm's last link
  continues along the wire, the right arm's points back against it, so neither link lies
  along the wire. The wire (:mod:`sim.wire`) must be straight in ``qpos0``: the arms are
  built in a *rest posture* holding the wire straight (found by inverse kinematics) and
  their joints' ``ref`` are those angles, so ``qpos`` still equals the config's joint angle.
* Blade cell: the blade hangs below the tool point (its width along the tool heading, i.e.
  tangent to the cut), ``length × width × thickness`` from the config.
* Hot-blade cell: the arms and grippers of the wire cell hold the hot blade (the cell's
  "wire", flex ``wire``) in the cutting plane ``z = PLANE_HEIGHT``, a 1D flex with the
  blade's weak-axis stiffness and mass whose out-of-plane mode is held
  (:mod:`sim.hotblade`, which says why). The foam block rides the feed slide along world −z
  (:mod:`sim.hotblade`): joint and actuator named as the config's feed, after the arms' in
  the config's joint order; its joint angle is the feed *motor's* (rad), its ``qpos`` the
  slide position (m), :attr:`CellHandles.qpos_scale` converts. The straight rest layout of
  the blade runs along +x through the middle of the block's footprint; the work table has
  an opening the block passes through.
* No contacts are simulated (the planner checks collisions); geoms are for rendering.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from planner.clamps import TOOL_YAW
from planner.config import ArmSpec, CellConfig, WireJob
from planner.errors import InfeasibleError
from planner.geometry import Pose
from planner.motion.kinematics import PlanarArm
from planner.types import FloatArray
from sim import hotblade as hb
from sim import servo as sv
from sim import wire as wr
from sim.mjcf import numbers as _f
from sim.mjcf import quat_z as _quat_z

MM = wr.MM
PLANE_HEIGHT = 0.08  # m above the table top
TABLE_SIZE = (1.0, 0.8, 0.025)  # m, work-table top (x, y, thickness)
TABLE_CENTRE = (0.08, -0.05)  # m, centre of the top in world x, y
TABLE_HEIGHT = 0.75  # m, floor to table top
GRIPPER_MASS = 0.05  # kg, a small two-jaw gripper (estimate)
STEEL_DENSITY = 7850.0  # kg/m³, the blade
WIRE_NAME = "wire"
#: Margin (mm) of the table's opening around the block's footprint (hot-blade cell).
TABLE_OPENING_MARGIN = 20.0


@dataclass(frozen=True)
class SimOptions:
    """How the cell is simulated: ``timestep`` (s, see :data:`sim.wire.DEFAULT_TIMESTEP`), the
    discretisation of the wire (or hot blade: ``wire_edges``, ``wire_end_fraction``, see
    :class:`sim.wire.WireMesh`) and its ``wire_damping`` (s)."""

    timestep: float = wr.DEFAULT_TIMESTEP
    wire_edges: int = wr.DEFAULT_EDGES
    wire_end_fraction: float = wr.DEFAULT_END_FRACTION
    wire_damping: float = wr.DEFAULT_WIRE_DAMPING

    def __post_init__(self) -> None:
        if not (0 < self.timestep <= 0.01):
            raise ValueError(f"timestep must be in (0, 0.01] s, got {self.timestep!r}")
        if self.wire_damping < 0:
            raise ValueError(f"wire_damping must be >= 0 s, got {self.wire_damping!r}")


@dataclass(frozen=True)
class ArmHandles:
    """Indices of one arm in the compiled model."""

    name: str
    joint_names: tuple[str, ...]
    qpos_adr: NDArray[np.int64]
    dof_adr: NDArray[np.int64]
    actuator_ids: NDArray[np.int64]
    tool_site: int


@dataclass(frozen=True)
class CellHandles:
    """Indices of the compiled cell: all joints in config order (``joint_names``,
    ``qpos_adr``, ``dof_adr``, ``actuator_ids``: the arms', then the feed axis's in a
    hot-blade cell), the arms, ``rest_q`` (rad, config order: the arms' ``ref`` posture, the
    feed's motor angle at rest), ``qpos_scale`` (the joints' ``qpos`` per radian of joint
    angle: 1 for the arms' hinges, metres of slide per motor radian for the feed), the wire
    (the hot blade in a hot-blade cell; None in a blade cell) and the feed axis (None but in
    a hot-blade cell)."""

    joint_names: tuple[str, ...]
    qpos_adr: NDArray[np.int64]
    dof_adr: NDArray[np.int64]
    actuator_ids: NDArray[np.int64]
    arms: tuple[ArmHandles, ...]
    rest_q: FloatArray
    qpos_scale: FloatArray
    wire: wr.WireHandles | None = None
    feed: hb.FeedHandles | None = None
    info: dict = field(default_factory=dict)


def _add_defaults(root: ET.Element, config: CellConfig) -> None:
    default = ET.SubElement(ET.SubElement(root, "default"), "default", {"class": "cell"})
    ET.SubElement(default, "geom", {"contype": "0", "conaffinity": "0", "group": "2"})
    ET.SubElement(default, "site", {"group": "4", "size": "0.004"})
    models = sorted({j.servo.model.name: j.servo.model for j in config.joints}.items())
    for name, model in models:
        dyn = sv.servo_dynamics(model)
        cls = ET.SubElement(default, "default", {"class": name})
        ET.SubElement(
            cls, "joint", {"type": "hinge", "axis": "0 0 1", "damping": _f(dyn.damping), "armature": _f(dyn.armature)}
        )
        ET.SubElement(
            cls,
            "position",
            {"kp": _f(dyn.kp), "forcerange": _f(-dyn.stall_torque, dyn.stall_torque), "inheritrange": "1"},
        )
        if config.feed is not None and config.feed.servo.model.name == name:
            hb.add_feed_class(cls, config.feed)
    for cls_name, attrs in {
        "tube": {"type": "capsule", "size": _f(sv.TUBE_OUTER_RADIUS), "material": "aluminium"},
        "servo": {"type": "box", "size": _f(*(0.5 * np.array(sv.SERVO_SIZE))), "material": "servo"},
        "gripper": {"type": "box", "material": "gripper"},
    }.items():
        ET.SubElement(ET.SubElement(default, "default", {"class": cls_name}), "geom", attrs)


def _add_assets(root: ET.Element) -> None:
    asset = ET.SubElement(root, "asset")
    ET.SubElement(
        asset,
        "texture",
        {
            "name": "grid",
            "type": "2d",
            "builtin": "checker",
            "width": "512",
            "height": "512",
            "rgb1": "0.82 0.8 0.76",
            "rgb2": "0.74 0.72 0.68",
        },
    )
    ET.SubElement(asset, "material", {"name": "table", "texture": "grid", "texrepeat": "8 8"})
    ET.SubElement(asset, "material", {"name": "floor", "rgba": "0.35 0.36 0.38 1"})
    for name, rgba in {
        "aluminium": "0.7 0.72 0.75 1",
        "servo": "0.12 0.12 0.14 1",
        "gripper": "0.9 0.45 0.1 1",
        "blade": "0.85 0.2 0.15 1",
        "foam": "0.55 0.75 0.95 0.35",
    }.items():
        ET.SubElement(asset, "material", {"name": name, "rgba": rgba})


def _add_arm(world: ET.Element, arm: ArmSpec, q_rest: FloatArray) -> ET.Element:
    """The arm's bodies posed at ``q_rest`` (joint ``ref``); returns the last link's body."""
    base = ET.SubElement(
        world,
        "body",
        {
            "name": f"{arm.name}_base",
            "childclass": "cell",
            "pos": _f(arm.base.x * MM, arm.base.y * MM, PLANE_HEIGHT),
            "quat": _quat_z(arm.base.heading),
        },
    )
    ET.SubElement(base, "geom", {"class": "servo", "mass": _f(sv.servo_dynamics(arm.joints[0].servo.model).mass)})
    ET.SubElement(
        base,
        "geom",
        {
            "type": "cylinder",
            "size": _f(0.03, PLANE_HEIGHT / 2),
            "material": "servo",
            "pos": _f(0, 0, -PLANE_HEIGHT / 2 - 0.017),
        },
    )
    parent, offset = base, 0.0
    for i, (length_mm, joint) in enumerate(zip(arm.links, arm.joints)):
        length = length_mm * MM
        body = ET.SubElement(
            parent,
            "body",
            {"name": f"{arm.name}_link{i + 1}", "pos": _f(offset, 0, 0), "quat": _quat_z(float(q_rest[i]))},
        )
        ET.SubElement(
            body,
            "joint",
            {
                "name": joint.name,
                "class": joint.servo.model.name,
                "range": _f(joint.lower, joint.upper),
                "ref": _f(float(q_rest[i])),
            },
        )
        ET.SubElement(
            body, "geom", {"class": "tube", "fromto": _f(0, 0, 0, length, 0, 0), "mass": _f(sv.tube_mass(length))}
        )
        if i + 1 < arm.dof:
            nxt = arm.joints[i + 1].servo.model
            ET.SubElement(
                body, "geom", {"class": "servo", "pos": _f(length, 0, 0), "mass": _f(sv.servo_dynamics(nxt).mass)}
            )
        parent, offset = body, length
    ET.SubElement(parent, "site", {"name": f"{arm.name}_tool", **_tool_frame(arm)})
    return parent


def _tool_frame(arm: ArmSpec) -> dict[str, str]:
    """Position and orientation, in the last link's body, of the tool frame: the end of the
    link plus the config's tool offset (x, y in mm, heading in rad)."""
    return {"pos": _f(arm.links[-1] * MM + arm.tool.x * MM, arm.tool.y * MM, 0), "quat": _quat_z(arm.tool.heading)}


def _add_gripper(link: ET.Element, arm: ArmSpec, clamp_yaw: float) -> str:
    """A two-jaw gripper at the tool; returns the name of its clamp body."""
    grip = ET.SubElement(link, "body", {"name": f"{arm.name}_gripper", **_tool_frame(arm)})
    ET.SubElement(
        grip,
        "geom",
        {"class": "gripper", "size": _f(0.012, 0.016, 0.012), "pos": _f(-0.012, 0, 0), "mass": _f(GRIPPER_MASS * 0.6)},
    )
    for side in (-1, 1):
        ET.SubElement(
            grip,
            "geom",
            {
                "class": "gripper",
                "size": _f(0.006, 0.003, 0.01),
                "pos": _f(0.004, side * 0.0035, 0),
                "mass": _f(GRIPPER_MASS * 0.2),
            },
        )
    clamp = f"{arm.name}_clamp"
    ET.SubElement(grip, "body", {"name": clamp, "quat": _quat_z(-clamp_yaw)})
    return clamp


def _add_blade(link: ET.Element, arm: ArmSpec, config: CellConfig) -> None:
    blade = config.blade
    assert blade is not None
    body = ET.SubElement(link, "body", {"name": f"{arm.name}_blade", **_tool_frame(arm)})
    ET.SubElement(body, "geom", {"class": "gripper", "size": _f(0.01, 0.006, 0.012), "mass": "0.03"})
    half = 0.5 * MM * np.array([blade.width, blade.thickness, blade.length])
    ET.SubElement(
        body,
        "geom",
        {
            "type": "box",
            "material": "blade",
            "size": _f(*half),
            "pos": _f(0, 0, -0.012 - half[2]),
            "mass": _f(STEEL_DENSITY * 8 * float(np.prod(half))),
        },
    )


def _add_table(world: ET.Element, opening: tuple[float, float, float, float] | None = None) -> None:
    """The work table: a top of ``TABLE_SIZE`` whose upper face is z = 0 (the config's
    plane), centred on ``TABLE_CENTRE``, on four legs, standing on a floor. With an
    ``opening`` (x_min, y_min, x_max, y_max in m, inside the top) the top is four boxes
    around it: ``table`` (in front, y below the opening), ``table_back``, ``table_left``,
    ``table_right``."""
    hx, hy, hz = 0.5 * np.array(TABLE_SIZE)
    cx, cy = TABLE_CENTRE
    ET.SubElement(
        world,
        "geom",
        {
            "name": "floor",
            "type": "plane",
            "size": "2 2 0.1",
            "material": "floor",
            "pos": _f(0, 0, -TABLE_HEIGHT),
            "contype": "0",
            "conaffinity": "0",
        },
    )
    x0, y0, x1, y1 = cx - hx, cy - hy, cx + hx, cy + hy
    if opening is None:
        pieces = {"table": (x0, y0, x1, y1)}
    else:
        ox0, oy0, ox1, oy1 = opening
        if not (x0 < ox0 < ox1 < x1 and y0 < oy0 < oy1 < y1):
            raise ValueError(f"the table's opening {opening} m is not inside its top {(x0, y0, x1, y1)}")
        pieces = {
            "table": (x0, y0, x1, oy0),
            "table_back": (x0, oy1, x1, y1),
            "table_left": (x0, oy0, ox0, oy1),
            "table_right": (ox1, oy0, x1, oy1),
        }
    for name, (a, b, c, d) in pieces.items():
        ET.SubElement(
            world,
            "geom",
            {
                "name": name,
                "type": "box",
                "size": _f(0.5 * (c - a), 0.5 * (d - b), hz),
                "pos": _f(0.5 * (a + c), 0.5 * (b + d), -hz),
                "material": "table",
                "contype": "0",
                "conaffinity": "0",
            },
        )
    leg = 0.5 * (TABLE_HEIGHT - 2 * hz)
    for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1))):
        ET.SubElement(
            world,
            "geom",
            {
                "name": f"table_leg{i + 1}",
                "type": "box",
                "size": _f(0.02, 0.02, leg),
                "pos": _f(cx + sx * (hx - 0.03), cy + sy * (hy - 0.03), -2 * hz - leg),
                "material": "aluminium",
                "contype": "0",
                "conaffinity": "0",
            },
        )


def _flex_rod(config: CellConfig) -> wr.FlexRod | None:
    """The cell's flex: the wire of a wire cell, the hot blade of a hot-blade cell, None in a blade cell."""
    if config.job_kind == "wire":
        assert config.wire is not None
        return wr.wire_rod(config.wire)
    if config.job_kind == "hotblade":
        assert config.hotblade is not None
        return hb.blade_rod(config.hotblade)
    return None


def _rest_anchors(config: CellConfig) -> tuple[Pose, Pose]:
    """Two poses whose chord the straight rest layout follows: the wire job's start clamps; in a
    hot-blade cell, the ends of the blade laid along +x through the middle of the block's footprint."""
    if isinstance(config.job, WireJob):
        return config.job.start
    assert config.block is not None and config.hotblade is not None
    x0, y0, x1, y1 = config.block.footprint
    half = 0.5 * config.hotblade.length
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return Pose(cx - half, cy, 0.0), Pose(cx + half, cy, 0.0)


def straight_rest(config: CellConfig) -> tuple[Pose, FloatArray]:
    """Where the wire (or hot blade) lies straight in ``qpos0``: its first point (mm, rad) and
    the arms' joint angles (rad, config order; the arms' joints only) holding it there.

    The straight wire is centred on the midpoint of two anchor poses (the wire job's start
    clamps; in a hot-blade cell the ends of the blade laid along +x through the middle of the
    block's footprint), along their chord, shifted across the chord by up to ± the wire length
    until both arms reach it within their joint limits. Raises ``InfeasibleError`` if no such
    layout exists.
    """
    rod = _flex_rod(config)
    assert rod is not None
    a, b = _rest_anchors(config)
    mid = 0.5 * (a.xy + b.xy)
    chord = b.xy - a.xy
    heading = math.atan2(chord[1], chord[0]) if np.hypot(*chord) > 0 else a.heading
    t = np.array([math.cos(heading), math.sin(heading)])
    n = np.array([-t[1], t[0]])
    half = 0.5 * rod.length
    arms = [PlanarArm.from_spec(arm) for arm in config.arms]
    for shift in sorted(np.linspace(-rod.length, rod.length, 49), key=abs):
        c = mid + shift * n
        (x0, y0), (x1, y1) = c - half * t, c + half * t
        ends = (Pose(x0, y0, heading + TOOL_YAW[0]), Pose(x1, y1, heading + TOOL_YAW[1]))
        try:
            q = np.concatenate([arm.ik(pose) for arm, pose in zip(arms, ends)])
        except InfeasibleError:
            continue
        return Pose(x0, y0, heading), q
    raise InfeasibleError(
        f"no straight layout of the {rod.length:g} mm wire near the start clamps "
        f"{a} and {b} is reachable by both arms; the wire must be straight in the model's rest state"
    )


def build_mjcf(config: CellConfig, options: SimOptions = SimOptions()) -> tuple[str, FloatArray, Pose | None]:
    """The cell as MJCF text (before the wire's far edge is moved to its clamp), the rest
    joint angles (rad, config order) and the wire's straight rest pose (None in a blade cell)."""
    root = ET.Element("mujoco", {"model": config.name})
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    ET.SubElement(
        root,
        "option",
        {
            "timestep": _f(options.timestep),
            "integrator": "discrete",
            "solver": "Newton",
            "iterations": str(wr.SOLVER_ITERATIONS),
            "gravity": "0 0 -9.81",
        },
    )
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", {"offwidth": "1280", "offheight": "720"})
    ET.SubElement(visual, "headlight", {"ambient": "0.35 0.35 0.35", "diffuse": "0.3 0.3 0.3", "specular": "0 0 0"})
    _add_defaults(root, config)
    _add_assets(root)
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(
        world,
        "light",
        {
            "pos": "0.3 -0.6 1.5",
            "dir": "-0.2 0.4 -1",
            "directional": "true",
            "diffuse": "0.55 0.55 0.55",
            "specular": "0.1 0.1 0.1",
        },
    )
    opening = None
    if config.block is not None:
        x0, y0, x1, y1 = config.block.footprint
        m = TABLE_OPENING_MARGIN
        opening = ((x0 - m) * MM, (y0 - m) * MM, (x1 + m) * MM, (y1 + m) * MM)
    _add_table(world, opening)
    ET.SubElement(world, "camera", {"name": "top", "pos": _f(0.05, -0.05, 1.1), "quat": "1 0 0 0", "fovy": "55"})
    rod = _flex_rod(config)
    rest_pose: Pose | None = None
    if rod is not None:
        rest_pose, rest_q = straight_rest(config)
    else:
        rest_q = np.zeros(sum(arm.dof for arm in config.arms))
    col = 0
    for k, arm in enumerate(config.arms):
        link = _add_arm(world, arm, rest_q[col : col + arm.dof])
        col += arm.dof
        if rod is not None:
            _add_gripper(link, arm, TOOL_YAW[k])
        else:
            _add_blade(link, arm, config)
    if rod is not None:
        assert rest_pose is not None
        mesh = wr.WireMesh(rod.length, options.wire_edges, options.wire_end_fraction)
        wr.add_flexcomp(world, WIRE_NAME, rod, mesh, rest_pose, PLANE_HEIGHT, options.wire_damping)
    if config.feed is not None:
        assert config.block is not None
        hb.add_block(world, config.feed, config.block, PLANE_HEIGHT)
        rest_feed = float(np.clip(0.0, config.feed.lower, config.feed.upper))
        rest_q = np.append(rest_q, config.feed.to_motor(rest_feed))
    actuator = ET.SubElement(root, "actuator")
    for arm in config.arms:
        for joint in arm.joints:
            ET.SubElement(
                actuator, "position", {"name": joint.name, "joint": joint.name, "class": joint.servo.model.name}
            )
    if config.feed is not None:
        hb.add_feed_actuator(actuator, config.feed)
    return ET.tostring(root, encoding="unicode"), rest_q, rest_pose


def build_spec(config: CellConfig, options: SimOptions = SimOptions()) -> tuple[mujoco.MjSpec, FloatArray]:
    """The edited spec of the cell (ready to compile) and the rest joint angles (rad)."""
    xml, rest_q, _ = build_mjcf(config, options)
    spec = mujoco.MjSpec.from_string(xml)
    mesh = _mesh(config, options)
    if mesh is not None:
        wr.clamp_ends(spec, WIRE_NAME, mesh, f"{config.arms[0].name}_clamp", f"{config.arms[1].name}_clamp")
    return spec, rest_q


def _mesh(config: CellConfig, options: SimOptions) -> wr.WireMesh | None:
    """The mesh of the cell's flex (None in a blade cell)."""
    rod = _flex_rod(config)
    return None if rod is None else wr.WireMesh(rod.length, options.wire_edges, options.wire_end_fraction)


def build_model(
    config: CellConfig, options: SimOptions = SimOptions()
) -> tuple[mujoco.MjModel, mujoco.MjData, CellHandles]:
    """Compile the cell of ``config``; return the model, fresh data (at ``qpos0``: the rest
    posture, actuator targets there) and the handles."""
    spec, rest_q = build_spec(config, options)
    model = spec.compile()
    data = mujoco.MjData(model)
    arms = []
    for arm in config.arms:
        names = tuple(j.name for j in arm.joints)
        jids = [model.joint(n).id for n in names]
        arms.append(
            ArmHandles(
                name=arm.name,
                joint_names=names,
                qpos_adr=np.array([model.jnt_qposadr[j] for j in jids]),
                dof_adr=np.array([model.jnt_dofadr[j] for j in jids]),
                actuator_ids=np.array([model.actuator(n).id for n in names]),
                tool_site=model.site(f"{arm.name}_tool").id,
            )
        )
    mesh = _mesh(config, options)
    wire = None
    if mesh is not None:
        wire = wr.wire_handles(model, WIRE_NAME, mesh, f"{config.arms[0].name}_clamp", f"{config.arms[1].name}_clamp")
    names = tuple(n for a in arms for n in a.joint_names)
    qpos_adr = [int(i) for a in arms for i in a.qpos_adr]
    dof_adr = [int(i) for a in arms for i in a.dof_adr]
    actuator_ids = [int(i) for a in arms for i in a.actuator_ids]
    scale = [1.0] * len(names)
    feed = None
    if config.feed is not None:
        feed = hb.feed_handles(model, config.feed)
        names += (config.feed.name,)
        qpos_adr.append(feed.qpos_adr)
        dof_adr.append(feed.dof_adr)
        actuator_ids.append(feed.actuator_id)
        scale.append(feed.metres_per_rad)
    handles = CellHandles(
        joint_names=names,
        qpos_adr=np.array(qpos_adr),
        dof_adr=np.array(dof_adr),
        actuator_ids=np.array(actuator_ids),
        arms=tuple(arms),
        rest_q=rest_q,
        qpos_scale=np.array(scale),
        wire=wire,
        feed=feed,
    )
    set_joint_positions(model, data, handles, rest_q)
    return model, data, handles


def set_joint_positions(model: mujoco.MjModel, data: mujoco.MjData, handles: CellHandles, q: FloatArray) -> None:
    """Put the joints at ``q`` (rad, config joint order; the feed's in motor radians) at rest,
    with the actuator targets there, and run ``mj_forward``. The wire's free vertices are not
    moved."""
    q = np.asarray(q, dtype=float)
    if q.shape != (len(handles.joint_names),) or not np.all(np.isfinite(q)):
        raise ValueError(f"q must be {len(handles.joint_names)} finite joint angles (rad), got {q!r}")
    data.qpos[handles.qpos_adr] = q * handles.qpos_scale
    data.qvel[handles.dof_adr] = 0.0
    data.ctrl[handles.actuator_ids] = q
    mujoco.mj_forward(model, data)


def joint_positions(data: mujoco.MjData, handles: CellHandles) -> FloatArray:
    """The joint angles (rad, config joint order; the feed's in motor radians)."""
    return np.asarray(data.qpos[handles.qpos_adr] / handles.qpos_scale)


def tool_pose(data: mujoco.MjData, handles: CellHandles, arm: int = 0) -> Pose:
    """The tool pose of arm number ``arm`` (mm, rad in (−π, π]); valid after ``mj_forward``/``mj_step``."""
    site = handles.arms[arm].tool_site
    x, y = data.site_xpos[site][:2] / MM
    R = data.site_xmat[site].reshape(3, 3)
    return Pose(float(x), float(y), math.atan2(R[1, 0], R[0, 0]))


def clamp_pose(data: mujoco.MjData, handles: CellHandles, end: int) -> Pose:
    """The wire's (or hot blade's) end pose held by clamp ``end`` (0: first, 1: second), mm and rad."""
    if handles.wire is None:
        raise ValueError("this cell has no wire")
    body = handles.wire.clamp_bodies[end]
    x, y = data.xpos[body][:2] / MM
    R = data.xmat[body].reshape(3, 3)
    return Pose(float(x), float(y), math.atan2(R[1, 0], R[0, 0]))
