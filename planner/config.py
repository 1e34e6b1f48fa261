"""Cell configurations: TOML files loaded into typed, frozen dataclasses.

Files are written in the units a person types: **millimetres, degrees, seconds**
(Young's modulus in MPa = N/mm², density in kg/m³). The dataclasses hold millimetres
and **radians**. Every validation error is a :class:`~planner.errors.ConfigError` that
names the file, the key, the bad value and what is allowed.

A cell has a ``[cell]`` table (``name``, ``job`` = ``"wire"``, ``"blade"`` or
``"hotblade"``), a ``[bus]`` table (serial port of the Dynamixel bus), one or more
``[[arm]]`` tables with ``[[arm.joint]]`` sub-tables (one per revolute joint, with its
servo), and either ``[wire]`` + ``[job]`` (wire job) or ``[blade]`` + ``[job]`` (blade job).
See ``configs/wire_cell.toml`` and ``configs/blade_cell.toml``. A hot-blade cell
(``configs/hotblade_cell.toml``) has two arms, a ``[feed]`` table (the linear axis that moves
the foam block through the cutting plane, :class:`FeedSpec`), ``[hotblade]`` (the blade,
:class:`HotBladeSpec`), ``[block]`` (the foam block, :class:`BlockSpec`) and ``[job]``
(:class:`HotBladeJob`). Every table is
checked whole: a key it does not know (a typo) and a table the job does not use (``[blade]``
in a wire cell, ``[feed]`` anywhere but in a hot-blade cell) are refused, not ignored. Files
must be UTF-8 text, as TOML requires.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from planner import calibration
from planner.errors import ConfigError, InputError
from planner.geometry import MIN_RELATIVE_CHORD_ERROR, Pose
from planner.servos import EXTENDED_POSITION_MODE, MODE_NAMES, POSITION_MODE, SERVO_MODELS, ServoSpec
from planner.types import FloatArray
from planner.validate import show


@dataclass(frozen=True)
class JointSpec:
    """A revolute joint: position limits (rad), velocity (rad/s) and acceleration (rad/s²) limits."""

    name: str
    lower: float
    upper: float
    max_velocity: float
    max_acceleration: float
    servo: ServoSpec


@dataclass(frozen=True)
class ArmSpec:
    """A planar serial arm: base pose (mm, rad), link lengths (mm, one per joint), joints.

    Joint i rotates link i. The tool frame (gripper clamp or blade point) sits at ``tool``
    (x, y in mm, heading in rad) in the frame at the end of the last link, whose heading is
    the sum of the base heading and all joint angles; default: at the link end, aligned.
    """

    name: str
    base: Pose
    links: tuple[float, ...]
    joints: tuple[JointSpec, ...]
    tool: Pose = Pose(0.0, 0.0, 0.0)

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    @property
    def max_velocity(self) -> np.ndarray:
        return np.array([j.max_velocity for j in self.joints])

    @property
    def max_acceleration(self) -> np.ndarray:
        return np.array([j.max_acceleration for j in self.joints])


@dataclass(frozen=True)
class FeedSpec:
    """The feed axis: a Dynamixel servo in extended position mode turning a lead screw (or a
    belt drive) that moves a linear slide ``mm_per_revolution`` millimetres per revolution of
    the servo's output shaft.

    ``joint`` is the axis in **motor units**, so that trajectories, limit checks, calibration
    and drivers treat it as any other joint: ``lower``/``upper`` in rad of motor rotation,
    ``max_velocity`` rad/s, ``max_acceleration`` rad/s², at ``2π / mm_per_revolution`` rad per
    mm (:meth:`to_motor`). Motor angle 0 is slide position 0; the servo's ``offset`` (rad) is
    the motor angle of the slide position at its centre tick, and its mode is
    :data:`~planner.servos.EXTENDED_POSITION_MODE`. The properties give the axis in slide
    units (mm, mm/s, mm/s²), converted back by :meth:`to_slide` (exact to rounding).

    Extended position mode takes the ticks ±1 048 575 (±256 revolutions about the centre
    tick), so the slide range must lie within about 256 screw revolutions of ``offset``. The
    servo does not keep its turn count when powered off or when its mode is changed (ROBOTIS):
    it then reads within one revolution, so the slide must be within half a revolution of
    ``offset`` when the servo is powered on, or the calibration is off by whole revolutions.
    """

    joint: JointSpec
    mm_per_revolution: float

    def __post_init__(self) -> None:
        if not (is_finite_number(self.mm_per_revolution) and self.mm_per_revolution > 0):
            raise InputError(f"mm_per_revolution must be a positive number (mm), got {self.mm_per_revolution!r}")
        if self.joint.servo.mode != EXTENDED_POSITION_MODE:
            raise InputError(
                f"the feed servo {self.joint.servo.id} must run in {MODE_NAMES[EXTENDED_POSITION_MODE]} "
                f"({EXTENDED_POSITION_MODE}), got mode {self.joint.servo.mode!r}"
            )

    @property
    def rad_per_mm(self) -> float:
        """Motor rotation per millimetre of slide travel (rad/mm): 2π / mm_per_revolution."""
        return _rad_per_mm(self.mm_per_revolution)

    def to_motor(self, mm: ArrayLike) -> FloatArray:
        """Slide positions (mm; or velocities mm/s, accelerations mm/s²) → motor angles (rad;
        rad/s, rad/s²), elementwise."""
        return np.asarray(mm, dtype=float) * self.rad_per_mm

    def to_slide(self, rad: ArrayLike) -> FloatArray:
        """Motor angles (rad; or rad/s, rad/s²) → slide positions (mm; mm/s, mm/s²), elementwise:
        the inverse of :meth:`to_motor`."""
        return np.asarray(rad, dtype=float) / self.rad_per_mm

    @property
    def name(self) -> str:
        return self.joint.name

    @property
    def servo(self) -> ServoSpec:
        return self.joint.servo

    @property
    def lower(self) -> float:
        """Lowest slide position (mm)."""
        return float(self.to_slide(self.joint.lower))

    @property
    def upper(self) -> float:
        """Highest slide position (mm)."""
        return float(self.to_slide(self.joint.upper))

    @property
    def max_velocity(self) -> float:
        """Speed limit of the slide (mm/s)."""
        return float(self.to_slide(self.joint.max_velocity))

    @property
    def max_acceleration(self) -> float:
        """Acceleration limit of the slide (mm/s²)."""
        return float(self.to_slide(self.joint.max_acceleration))

    @property
    def offset(self) -> float:
        """The slide position (mm) at the servo's centre tick."""
        return float(self.to_slide(self.joint.servo.offset))


def _rad_per_mm(mm_per_revolution: float) -> float:
    return 2 * math.pi / mm_per_revolution


#: Poisson's ratio of a hot blade whose ``[hotblade]`` table gives neither ``shear_modulus`` nor
#: ``poissons_ratio``: spring steel's (the blade's default density is steel's too).
DEFAULT_POISSONS_RATIO = 0.29
#: Gravitational acceleration (m/s²) of the blade's weight, as the simulation's (``sim/cell.py``).
GRAVITY = 9.81
#: Baud rates a Dynamixel X-series bus can run at (bit/s).
BAUD_RATES = (9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000)


@dataclass(frozen=True)
class BusSpec:
    """The Dynamixel bus: serial port, baud rate, Protocol 2.0 settings and fault policy."""

    port: str
    baudrate: int
    return_delay_us: int
    torque_off_on_close: bool
    retries: int
    max_consecutive_failures: int


@dataclass(frozen=True)
class WireSpec:
    """The elastic wire: length and radius (mm), Young's modulus (MPa = N/mm²),
    yield strain (dimensionless), density (kg/m³) and, optionally, the shear modulus G (MPa;
    ``[wire]`` gives it as ``shear_modulus`` or as ``poissons_ratio`` ν, G = E / (2(1 + ν))).
    With G the wire job also checks every step's stability in space (a Kirchhoff rod);
    without it, in the plane only."""

    length: float
    radius: float
    youngs_modulus: float
    yield_strain: float
    density: float
    shear_modulus: float | None = None

    @property
    def bending_stiffness(self) -> float:
        """EI in N·mm² for a solid round section, I = π r⁴ / 4 (about either axis)."""
        return self.youngs_modulus * math.pi * self.radius**4 / 4.0

    @property
    def torsional_stiffness(self) -> float | None:
        """GJ in N·mm² for a solid round section, J = π r⁴ / 2; None without a shear modulus."""
        if self.shear_modulus is None:
            return None
        return self.shear_modulus * math.pi * self.radius**4 / 2.0


@dataclass(frozen=True)
class BladeSpec:
    """The flexible blade carried by the cutting arm (mm)."""

    length: float
    width: float
    thickness: float


@dataclass(frozen=True)
class HotBladeSpec:
    """The hot blade: a thin heated steel strip held at both ends, standing on its edge in the
    cutting plane. Length, width, thickness and kerf in mm, Young's modulus in MPa (N/mm²),
    yield strain dimensionless, density kg/m³.

    The blade bends in the cutting plane about its weak axis, EI = E·w·t³/12
    (:attr:`bending_stiffness`); its width is perpendicular to the plane, so its own weight
    loads its stiff axis, (w/t)² times stiffer (:attr:`stiff_axis_ratio`). The kerf is the
    width of foam the hot blade melts: the blade's centre line runs half a kerf from the cut
    surface, on the waste side.

    In space (the lateral-torsional check) the strip also twists: ``shear_modulus`` G (MPa)
    gives its St Venant torsional stiffness (:attr:`torsional_stiffness`); the config gives G
    or Poisson's ratio ν (G = E/(2(1 + ν))), by default ν = :data:`DEFAULT_POISSONS_RATIO`."""

    length: float
    width: float
    thickness: float
    youngs_modulus: float
    yield_strain: float
    density: float
    kerf: float
    shear_modulus: float

    @property
    def bending_stiffness(self) -> float:
        """Weak-axis EI (N·mm²) = E·w·t³/12."""
        return self.youngs_modulus * self.width * self.thickness**3 / 12.0

    @property
    def stiff_axis_ratio(self) -> float:
        """Stiff-axis over weak-axis bending stiffness, (w/t)²."""
        return (self.width / self.thickness) ** 2

    @property
    def stiff_bending_stiffness(self) -> float:
        """Stiff-axis EI (N·mm²) = E·t·w³/12: bending about the thickness direction, out of the
        cutting plane."""
        return self.youngs_modulus * self.thickness * self.width**3 / 12.0

    @property
    def torsional_stiffness(self) -> float:
        """St Venant torsional stiffness GJ (N·mm²) of the thin rectangle,
        G·w·t³/3·(1 − 0.630·t/w): the series solution of the rectangle's torsion (Timoshenko &
        Goodier, *Theory of Elasticity*, 3rd ed. 1970, §109: J = w t³/3 (1 − (192/π⁵)(t/w)
        Σ tanh(nπw/2t)/n⁵, n odd) with the tanh terms taken as 1, (192/π⁵)·Σ n⁻⁵ = 0.630;
        within 1e-4 of the series for t/w ≤ 0.3, 0.15 % at t/w = 0.5 (for the shipped
        0.5 × 13 mm strip 1 − 0.630 t/w = 0.976)."""
        t, w = self.thickness, self.width
        return self.shear_modulus * w * t**3 / 3.0 * (1.0 - 0.630 * t / w)

    @property
    def weight_per_length(self) -> float:
        """The blade's weight per length (N/mm), ρ·w·t·g with g = :data:`GRAVITY`."""
        return self.density * 1e-9 * self.width * self.thickness * GRAVITY

    @property
    def strain_radius(self) -> float:
        """Half the thickness (mm): the bending strain is |κ|·t/2."""
        return self.thickness / 2.0

    @property
    def mass(self) -> float:
        """The blade's mass (kg)."""
        return self.density * self.length * self.width * self.thickness * 1e-9


@dataclass(frozen=True)
class BlockSpec:
    """The foam block: an axis-aligned box of ``size`` (Bx, By, Bz) mm in its own frame,
    x ∈ [0, Bx], y ∈ [0, By], z ∈ [0, Bz], with its x-y footprint at world ``origin`` (mm) in
    the cutting plane and moved along its z axis by the feed: at slide position ``f`` (mm) the
    cutting plane meets the block at z = f. ``part_side`` (``"left"`` or ``"right"``) is the
    side of the part (the piece kept) of a section profile walked from its end of smaller x to
    its end of larger x; the other side is waste."""

    size: tuple[float, float, float]
    origin: tuple[float, float]
    part_side: Literal["left", "right"]

    @property
    def footprint(self) -> tuple[float, float, float, float]:
        """The footprint in the world's cutting plane: (x_min, y_min, x_max, y_max), mm."""
        x0, y0 = self.origin
        return (x0, y0, x0 + self.size[0], y0 + self.size[1])


@dataclass(frozen=True)
class HotBladeJob:
    """Cut the design surface: a triangle mesh file ``design`` (STL, OBJ or PLY, block frame,
    mm) or ``stations`` of design points ((feed, ((x, y), ...)), ..., block frame, mm).

    The blade is fitted at stations every ``feed_step`` mm through the block
    (``tolerance``: the largest deviation of the cut from the design the job accepts, mm;
    ``clearance``: the least blade length beyond each end of a section, mm). The foam moves at
    most ``feed_speed`` mm/s, starting ``approach`` mm before the block and ending as far past
    it, with the blade held at the first and last station's shape there. ``max_gripper_speed``
    (mm/s or None), ``compensate_servo_load`` and ``rate_hz`` as in the wire job."""

    design: Path | None
    stations: tuple[tuple[float, tuple[tuple[float, float], ...]], ...] | None
    feed_step: float
    tolerance: float
    clearance: float
    feed_speed: float
    approach: float
    rate_hz: float
    max_gripper_speed: float | None = None
    compensate_servo_load: bool = True


@dataclass(frozen=True)
class WireJob:
    """Move the two grippers from ``start`` to ``goal`` (pairs of poses, mm and rad) in ``steps``
    quasi-static equilibrium steps; stream at ``rate_hz``. ``max_gripper_speed`` (mm/s, or
    None for the joints' limits alone) caps the speed of both grippers: a slow, quasi-static
    motion keeps the servos' dynamic lag and the wire's inertia out of the shape.
    ``compensate_servo_load`` (default true): stream joint commands that make the servos,
    springs under the wire's end loads and lagging a ramp, hold the planned joint angles
    (:mod:`planner.jobs._compensation`); false streams the planned joint angles themselves."""

    start: tuple[Pose, Pose]
    goal: tuple[Pose, Pose]
    steps: int
    rate_hz: float
    max_gripper_speed: float | None = None
    compensate_servo_load: bool = True


@dataclass(frozen=True)
class BladeJob:
    """Cut along the CBS through ``points`` (mm) with end headings (rad), at ``feed_speed`` (mm/s),
    with straight lead-in/lead-out (mm), discretised to ``max_chord_error`` (mm), streamed at
    ``rate_hz``."""

    points: tuple[tuple[float, float], ...]
    start_heading: float
    end_heading: float
    feed_speed: float
    lead_in: float
    lead_out: float
    max_chord_error: float
    rate_hz: float


@dataclass(frozen=True)
class CellConfig:
    """A whole cell: where it was loaded from, its bus, arms and job (and the feed axis of a
    hot-blade cell)."""

    name: str
    path: str
    job_kind: Literal["wire", "blade", "hotblade"]
    bus: BusSpec
    arms: tuple[ArmSpec, ...]
    job: WireJob | BladeJob | HotBladeJob
    wire: WireSpec | None = None
    blade: BladeSpec | None = None
    feed: FeedSpec | None = None
    hotblade: HotBladeSpec | None = None
    block: BlockSpec | None = None

    @property
    def joints(self) -> tuple[JointSpec, ...]:
        """All joints of all arms, in arm order, then the feed axis (in motor units) when the
        cell has one: the column order of the cell's trajectories."""
        feed = () if self.feed is None else (self.feed.joint,)
        return tuple(j for arm in self.arms for j in arm.joints) + feed


def is_finite_number(value: Any) -> bool:
    """True for an int or float (not a bool) that is a finite double; a TOML integer too large
    for a double is not."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


class _Table:
    """A TOML table with typed, validated accessors that raise ConfigError with file and key."""

    def __init__(self, data: Any, file: str, key: str):
        if not isinstance(data, dict):
            raise ConfigError(f"must be a table, got {show(data, 80)}", file=file, key=key or "<top>")
        self.data = data
        self.file = file
        self.key = key

    def _path(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def error(self, name: str, message: str) -> ConfigError:
        return ConfigError(message, file=self.file, key=self._path(name))

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = ...) -> Any:
        if name not in self.data:
            if default is ...:
                raise self.error(name, "is missing")
            return default
        return self.data[name]

    def number(
        self,
        name: str,
        default: Any = ...,
        *,
        low: float | None = None,
        high: float | None = None,
        positive: bool = False,
    ) -> float:
        value = self.raw(name, default)
        if not is_finite_number(value):
            raise self.error(name, f"must be a finite number, got {show(value, 80)}")
        value = float(value)
        if positive and not value > 0:
            raise self.error(name, f"must be positive, got {show(value, 80)}")
        if low is not None and value < low:
            raise self.error(name, f"must be at least {low:g}, got {show(value, 80)}")
        if high is not None and value > high:
            raise self.error(name, f"must be at most {high:g}, got {show(value, 80)}")
        return value

    def integer(
        self,
        name: str,
        default: Any = ...,
        *,
        low: int | None = None,
        high: int | None = None,
        choices: tuple[int, ...] | None = None,
    ) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"must be an integer, got {show(value, 80)}")
        if choices is not None and value not in choices:
            raise self.error(name, f"must be one of {', '.join(map(str, choices))}, got {show(value, 80)}")
        if low is not None and value < low:
            raise self.error(name, f"must be at least {low}, got {show(value, 80)}")
        if high is not None and value > high:
            raise self.error(name, f"must be at most {high}, got {show(value, 80)}")
        return value

    def boolean(self, name: str, default: Any = ...) -> bool:
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.error(name, f"must be true or false, got {show(value, 80)}")
        return value

    def string(self, name: str, default: Any = ..., *, choices: tuple[str, ...] | None = None) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str) or not value:
            raise self.error(name, f"must be a non-empty string, got {show(value, 80)}")
        if choices is not None and value not in choices:
            raise self.error(name, f"must be one of {', '.join(repr(c) for c in choices)}, got {show(value, 80)}")
        return value

    def table(self, name: str) -> _Table:
        return _Table(self.raw(name), self.file, self._path(name))

    def tables(self, name: str) -> list[_Table]:
        value = self.raw(name)
        if not isinstance(value, list) or not value:
            raise self.error(name, f"must be a non-empty array of tables ([[{name}]]), got {show(value, 80)}")
        return [_Table(v, self.file, f"{self._path(name)}[{i}]") for i, v in enumerate(value)]

    def vector(
        self, name: str, length: int | None = None, *, positive: bool = False, default: Any = ...
    ) -> tuple[float, ...]:
        value = self.raw(name, default)
        what = f"an array of {length} numbers" if length else "a non-empty array of numbers"
        if (
            not isinstance(value, list)
            or not value
            or (length is not None and len(value) != length)
            or not all(is_finite_number(v) for v in value)
        ):
            raise self.error(name, f"must be {what}, got {show(value, 80)}")
        if positive and any(v <= 0 for v in value):
            raise self.error(name, f"must contain only positive numbers, got {show(value, 80)}")
        return tuple(float(v) for v in value)

    def pose(self, name: str) -> Pose:
        x, y, heading_deg = self.vector(name, 3)
        return Pose(x, y, math.radians(heading_deg))

    def pose_pair(self, name: str) -> tuple[Pose, Pose]:
        value = self.raw(name)
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(
                name, f"must be two poses [[x, y, heading_deg], [x, y, heading_deg]], got {show(value, 80)}"
            )
        holder = _Table({"first": value[0], "second": value[1]}, self.file, self._path(name))
        return holder.pose("first"), holder.pose("second")

    def reject_unknown(self, allowed: set[str]) -> None:
        extra = sorted(set(self.data) - allowed)
        if extra:
            raise self.error(extra[0], f"is not a known key here; allowed keys: {', '.join(sorted(allowed))}")


def _servo(t: _Table, to_rad: Callable[[float], float] = math.radians, mode: int = POSITION_MODE) -> ServoSpec:
    """The servo of a joint table in operating ``mode``; ``to_rad`` converts its ``offset`` from
    the table's unit (degrees for a revolute joint) to rad."""
    model_name = t.string("model", choices=tuple(SERVO_MODELS))
    return ServoSpec(
        id=t.integer("servo_id", low=0, high=252),
        model=SERVO_MODELS[model_name],
        offset=to_rad(t.number("offset", 0.0)),
        direction=t.integer("direction", 1, choices=(1, -1)),
        mode=mode,
    )


def _joint(t: _Table) -> JointSpec:
    t.reject_unknown(
        {"name", "servo_id", "model", "min", "max", "max_velocity", "max_acceleration", "offset", "direction"}
    )
    lower = t.number("min", low=-360.0, high=360.0)
    upper = t.number("max", low=-360.0, high=360.0)
    if not upper > lower:
        raise t.error("max", f"must be greater than min ({lower:g} deg), got {upper:g} deg")
    servo = _servo(t)
    if upper - lower >= 360.0 + 1e-9:
        raise t.error(
            "max",
            f"joint range {upper - lower:g} deg (min {lower:g} to max {upper:g}) exceeds one "
            "servo revolution (360 deg)",
        )
    vmax = math.radians(t.number("max_velocity", positive=True))
    if vmax > servo.model.max_speed:
        raise t.error(
            "max_velocity",
            f"{math.degrees(vmax):g} deg/s exceeds the {servo.model.name} no-load speed "
            f"{math.degrees(servo.model.max_speed):.0f} deg/s",
        )
    problem = calibration.range_problem(servo, math.radians(lower), math.radians(upper))
    if problem is not None:
        raise t.error("offset", f"joint {t.string('name')!r}: {problem}")
    return JointSpec(
        name=t.string("name"),
        lower=math.radians(lower),
        upper=math.radians(upper),
        max_velocity=vmax,
        max_acceleration=math.radians(t.number("max_acceleration", positive=True)),
        servo=servo,
    )


def _arm(t: _Table) -> ArmSpec:
    t.reject_unknown({"name", "base", "links", "tool", "joint"})
    links = t.vector("links", positive=True)
    joints = tuple(_joint(j) for j in t.tables("joint"))
    if len(joints) != len(links):
        raise t.error("joint", f"has {len(joints)} joints but links has {len(links)} lengths; give one joint per link")
    tool = t.pose("tool") if t.has("tool") else Pose(0.0, 0.0, 0.0)
    return ArmSpec(name=t.string("name"), base=t.pose("base"), links=links, joints=joints, tool=tool)


def _feed(t: _Table) -> FeedSpec:
    """The ``[feed]`` table: a linear slide (mm, mm/s, mm/s²) on a servo in extended position mode."""
    t.reject_unknown(
        {
            "name",
            "servo_id",
            "model",
            "mm_per_revolution",
            "min",
            "max",
            "max_velocity",
            "max_acceleration",
            "offset",
            "direction",
        }
    )
    pitch = t.number("mm_per_revolution", positive=True)
    k = _rad_per_mm(pitch)
    lower, upper = t.number("min"), t.number("max")
    if not upper > lower:
        raise t.error("max", f"must be greater than min ({lower:g} mm), got {upper:g} mm")
    servo = _servo(t, lambda mm: mm * k, EXTENDED_POSITION_MODE)
    speed = t.number("max_velocity", positive=True)
    if speed * k > servo.model.max_speed:
        rpm = 60 / (2 * math.pi)
        raise t.error(
            "max_velocity",
            f"{speed:g} mm/s turns the servo at {speed * k * rpm:.4g} rpm ({pitch:g} mm per revolution), beyond the "
            f"{servo.model.name} no-load speed {servo.model.max_speed * rpm:.0f} rpm "
            f"({servo.model.max_speed / k:.4g} mm/s)",
        )
    joint = JointSpec(
        name=t.string("name"),
        lower=lower * k,
        upper=upper * k,
        max_velocity=speed * k,
        max_acceleration=t.number("max_acceleration", positive=True) * k,
        servo=servo,
    )
    short = calibration.range_shortfall(servo, joint.lower, joint.upper)
    if short is not None:
        (lo, hi), (first, last) = (v / k for v in short.reach), (v / k for v in short.offsets)
        what = (
            f"offsets from {first:.6g} to {last:.6g} mm cover it"
            if short.some_offset_covers
            else f"no offset covers it: the range is wider than the {hi - lo:.6g} mm "
            f"({(hi - lo) / pitch:.6g} revolutions) the servo reaches"
        )
        raise t.error(
            "offset" if short.some_offset_covers else "max",
            f"feed {joint.name!r}: offset {t.number('offset', 0.0):g} mm: the {servo.model.name} in "
            f"{MODE_NAMES[short.mode]} (ticks {short.ticks[0]}..{short.ticks[1]}, direction {servo.direction:+d}) "
            f"at {pitch:g} mm per revolution reaches slide positions [{lo:.6g}, {hi:.6g}] mm, not the whole range "
            f"[{lower:g}, {upper:g}] mm; {what}",
        )
    return FeedSpec(joint, pitch)


def _bus(t: _Table) -> BusSpec:
    t.reject_unknown(
        {
            "port",
            "baudrate",
            "protocol",
            "return_delay_us",
            "torque_off_on_close",
            "retries",
            "max_consecutive_failures",
        }
    )
    if t.has("protocol") and t.number("protocol") != 2.0:
        raise t.error("protocol", f"only Dynamixel Protocol 2.0 is supported, got {t.raw('protocol')!r}")
    return BusSpec(
        port=t.string("port"),
        baudrate=t.integer("baudrate", choices=BAUD_RATES),
        return_delay_us=t.integer("return_delay_us", 0, low=0, high=508),
        torque_off_on_close=t.boolean("torque_off_on_close", False),
        retries=t.integer("retries", 2, low=0, high=10),
        max_consecutive_failures=t.integer("max_consecutive_failures", 3, low=1, high=100),
    )


def _wire(t: _Table) -> WireSpec:
    t.reject_unknown(
        {"length", "radius", "youngs_modulus", "yield_strain", "density", "shear_modulus", "poissons_ratio"}
    )
    E = t.number("youngs_modulus", positive=True)
    return WireSpec(
        length=t.number("length", positive=True),
        radius=t.number("radius", positive=True),
        youngs_modulus=E,
        yield_strain=t.number("yield_strain", positive=True, high=0.2),
        density=t.number("density", 7850.0, positive=True),
        shear_modulus=_shear_modulus(t, E),
    )


def _shear_modulus(t: _Table, E: float) -> float | None:
    """G (MPa) from ``shear_modulus`` or ``poissons_ratio`` (exactly one, or neither: None).
    An isotropic material has −1 < ν < 1/2, i.e. G > E/3."""
    if t.has("shear_modulus") and t.has("poissons_ratio"):
        raise t.error("poissons_ratio", "give shear_modulus or poissons_ratio, not both (G = E / (2(1 + nu)))")
    if t.has("poissons_ratio"):
        nu = t.number("poissons_ratio")
        if not -1.0 < nu < 0.5:
            raise t.error("poissons_ratio", f"must be above -1 and below 0.5 (an isotropic solid), got {nu:g}")
        return E / (2.0 * (1.0 + nu))
    if not t.has("shear_modulus"):
        return None
    G = t.number("shear_modulus", positive=True)
    if not G > E / 3.0:
        raise t.error(
            "shear_modulus",
            f"{G:g} MPa with youngs_modulus {E:g} MPa means Poisson's ratio E/(2G) - 1 = {E / (2.0 * G) - 1.0:.3g}, "
            "not below 0.5; an isotropic solid has G > E/3",
        )
    return G


def _blade(t: _Table) -> BladeSpec:
    t.reject_unknown({"length", "width", "thickness"})
    return BladeSpec(
        length=t.number("length", positive=True),
        width=t.number("width", positive=True),
        thickness=t.number("thickness", positive=True),
    )


def _wire_job(t: _Table) -> WireJob:
    t.reject_unknown({"start", "goal", "steps", "rate_hz", "max_gripper_speed", "compensate_servo_load"})
    speed = t.number("max_gripper_speed", positive=True) if t.has("max_gripper_speed") else None
    return WireJob(
        start=t.pose_pair("start"),
        goal=t.pose_pair("goal"),
        steps=t.integer("steps", 100, low=1, high=100000),
        rate_hz=t.number("rate_hz", 100.0, positive=True, high=2000.0),
        max_gripper_speed=speed,
        compensate_servo_load=t.boolean("compensate_servo_load", True),
    )


def _blade_job(t: _Table) -> BladeJob:
    t.reject_unknown(
        {"points", "start_heading", "end_heading", "feed_speed", "lead_in", "lead_out", "max_chord_error", "rate_hz"}
    )
    raw = t.raw("points")
    if not isinstance(raw, list) or len(raw) < 2:
        raise t.error("points", f"must be at least two [x, y] points, got {raw!r}")
    holder = _Table({str(i): p for i, p in enumerate(raw)}, t.file, t._path("points"))
    pairs = (holder.vector(str(i), 2) for i in range(len(raw)))  # each checked to be 2 numbers
    points = tuple((x, y) for x, y in pairs)
    for i in range(1, len(points)):
        if points[i] == points[i - 1]:
            raise t.error(
                "points", f"points {i - 1} and {i} coincide at {list(points[i])}; consecutive points must differ"
            )
    return BladeJob(
        points=points,
        start_heading=math.radians(t.number("start_heading")),
        end_heading=math.radians(t.number("end_heading")),
        feed_speed=t.number("feed_speed", positive=True),
        lead_in=t.number("lead_in", 0.0, low=0.0),
        lead_out=t.number("lead_out", 0.0, low=0.0),
        # floor: planner.motion.path's, relative to the design points' extent (the contour's is checked when planning)
        max_chord_error=t.number(
            "max_chord_error",
            0.1,
            positive=True,
            low=MIN_RELATIVE_CHORD_ERROR * math.hypot(*np.ptp(np.array(points), axis=0)),
        ),
        rate_hz=t.number("rate_hz", 100.0, positive=True, high=2000.0),
    )


#: The tables each job kind reads besides [cell], [bus], [[arm]] and [job]; a table of another
#: kind is refused (``[feed]`` in a wire cell).
_JOB_TABLES: dict[str, tuple[str, ...]] = {
    "wire": ("wire",),
    "blade": ("blade",),
    "hotblade": ("feed", "hotblade", "block"),
}


def parse_config(data: dict[str, Any], source: str = "<config>") -> CellConfig:
    """Validate an already-parsed TOML document (``source`` names it in errors)."""
    top = _Table(data, source, "")
    top.reject_unknown({"cell", "bus", "arm", "job", *(name for names in _JOB_TABLES.values() for name in names)})
    cell = top.table("cell")
    cell.reject_unknown({"name", "job", "description"})
    if cell.has("description") and not isinstance(cell.raw("description"), str):
        raise cell.error("description", f"must be a string, got {show(cell.raw('description'))}")
    kind = cell.string("job", choices=tuple(_JOB_TABLES))
    for other, tables in _JOB_TABLES.items():
        for unused in (name for name in tables if top.has(name) and name not in _JOB_TABLES[kind]):
            raise top.error(
                unused,
                f"is not used by a {kind} job (cell.job = {kind!r}); remove the [{unused}] table, "
                f"or set cell.job = {other!r}",
            )
    arms = tuple(_arm(a) for a in top.tables("arm"))
    names = [a.name for a in arms]
    if len(set(names)) != len(names):
        raise top.error("arm", f"arm names must be unique, got {names}")
    joint_names = [j.name for a in arms for j in a.joints]
    if len(set(joint_names)) != len(joint_names):
        raise top.error("arm", f"joint names must be unique across arms, got {joint_names}")
    ids = [j.servo.id for a in arms for j in a.joints]
    if len(set(ids)) != len(ids):
        raise top.error("arm", f"servo IDs must be unique on the bus, got {ids}")
    if kind == "hotblade":
        return _hotblade_cell(top, cell, arms, joint_names, ids, source)
    job_table = top.table("job")
    if kind == "wire":
        if len(arms) != 2:
            raise top.error("arm", f"a wire cell needs exactly two arms (one per gripper), got {len(arms)}")
        return CellConfig(
            name=cell.string("name"),
            path=source,
            job_kind="wire",
            bus=_bus(top.table("bus")),
            arms=arms,
            job=_wire_job(job_table),
            wire=_wire(top.table("wire")),
        )
    if len(arms) != 1:
        raise top.error("arm", f"a blade cell needs exactly one arm, got {len(arms)}")
    return CellConfig(
        name=cell.string("name"),
        path=source,
        job_kind="blade",  # the only other choice
        bus=_bus(top.table("bus")),
        arms=arms,
        job=_blade_job(job_table),
        blade=_blade(top.table("blade")),
    )


def _hotblade_cell(
    top: _Table, cell: _Table, arms: tuple[ArmSpec, ...], joint_names: list[str], ids: list[int], source: str
) -> CellConfig:
    """A hot-blade cell: two arms holding the blade's ends (their ``joint_names`` and servo
    ``ids``), the feed axis, the blade, the block and the job."""
    if len(arms) != 2:
        raise top.error("arm", f"a hotblade cell needs exactly two arms (one per end of the blade), got {len(arms)}")
    feed_table = top.table("feed")
    feed = _feed(feed_table)
    if feed.name in joint_names:
        raise feed_table.error("name", f"{feed.name!r} is also the name of an arm joint; joint names must be unique")
    if feed.servo.id in ids:
        raise feed_table.error(
            "servo_id",
            f"{feed.servo.id} is also the servo of an arm joint ({ids}); servo IDs must be unique on the bus",
        )
    blade = _hotblade(top.table("hotblade"))
    block = _block(top.table("block"))
    job_table = top.table("job")
    job = _hotblade_job(job_table, block, source)
    lowest, highest = -job.approach, block.size[2] + job.approach
    if feed.lower > lowest or feed.upper < highest:
        raise feed_table.error(
            "min" if feed.lower > lowest else "max",
            f"the slide range [{feed.lower:g}, {feed.upper:g}] mm must cover the cut with its approach, "
            f"[{lowest:g}, {highest:g}] mm (block depth {block.size[2]:g} mm, job.approach {job.approach:g} mm)",
        )
    if job.feed_speed > feed.max_velocity:
        raise job_table.error(
            "feed_speed", f"{job.feed_speed:g} mm/s is beyond the feed axis's max_velocity {feed.max_velocity:g} mm/s"
        )
    return CellConfig(
        name=cell.string("name"),
        path=source,
        job_kind="hotblade",
        bus=_bus(top.table("bus")),
        arms=arms,
        job=job,
        feed=feed,
        hotblade=blade,
        block=block,
    )


def _hotblade(t: _Table) -> HotBladeSpec:
    t.reject_unknown(
        {
            "length",
            "width",
            "thickness",
            "youngs_modulus",
            "shear_modulus",
            "poissons_ratio",
            "yield_strain",
            "density",
            "kerf",
        }
    )
    width, thickness = t.number("width", positive=True), t.number("thickness", positive=True)
    if not thickness < width:
        raise t.error("thickness", f"must be less than the width ({width:g} mm), got {thickness:g} mm")
    youngs = t.number("youngs_modulus", positive=True)
    return HotBladeSpec(
        length=t.number("length", positive=True),
        width=width,
        thickness=thickness,
        youngs_modulus=youngs,
        yield_strain=t.number("yield_strain", positive=True, high=0.2),
        density=t.number("density", 7850.0, positive=True),
        kerf=t.number("kerf", low=0.0),
        shear_modulus=_blade_shear_modulus(t, youngs),
    )


def _blade_shear_modulus(t: _Table, youngs: float) -> float:
    """The blade's G (MPa): :func:`_shear_modulus`'s, or spring steel's Poisson's ratio
    DEFAULT_POISSONS_RATIO when the table gives neither key."""
    g = _shear_modulus(t, youngs)
    return youngs / (2.0 * (1.0 + DEFAULT_POISSONS_RATIO)) if g is None else g


def _block(t: _Table) -> BlockSpec:
    t.reject_unknown({"size", "origin", "part_side"})
    bx, by, bz = t.vector("size", 3, positive=True)
    x0, y0 = t.vector("origin", 2)
    side = t.string("part_side", choices=("left", "right"))
    return BlockSpec(size=(bx, by, bz), origin=(x0, y0), part_side="left" if side == "left" else "right")


def _design_path(t: _Table, source: str) -> Path:
    """``job.design``: a mesh file, relative to the config's folder (to the working folder for a
    config that is not a file)."""
    name = t.string("design")
    path = Path(name)
    if not path.is_absolute() and not source.startswith("<"):
        path = Path(source).parent / path
    if path.suffix.lower() not in (".stl", ".obj", ".ply"):
        raise t.error("design", f"must be a triangle mesh file (.stl, .obj or .ply), got {name!r}")
    if not path.is_file():
        raise t.error("design", f"{name!r}: no such file ({path})")
    return path


def _stations(t: _Table, block: BlockSpec) -> tuple[tuple[float, tuple[tuple[float, float], ...]], ...]:
    """``[[job.station]]`` tables: ``feed`` (mm, increasing, the first at 0 and the last at the
    block's depth) and ``points`` (at least two [x, y], mm, block frame)."""
    out: list[tuple[float, tuple[tuple[float, float], ...]]] = []
    for st in t.tables("station"):
        st.reject_unknown({"feed", "points"})
        feed = st.number("feed", low=0.0, high=block.size[2])
        if out and not feed > out[-1][0]:
            raise st.error("feed", f"must exceed the previous station's feed ({out[-1][0]:g} mm), got {feed:g}")
        raw = st.raw("points")
        if not isinstance(raw, list) or len(raw) < 2:
            raise st.error("points", f"must be at least two [x, y] points, got {show(raw, 80)}")
        holder = _Table({str(i): p for i, p in enumerate(raw)}, st.file, st._path("points"))
        points = tuple((x, y) for x, y in (holder.vector(str(i), 2) for i in range(len(raw))))
        out.append((feed, points))
    if len(out) < 2:
        raise t.error("station", f"needs at least two stations along the feed, got {len(out)}")
    if out[0][0] != 0.0 or out[-1][0] != block.size[2]:
        raise t.error(
            "station",
            f"the stations must span the block, from feed 0 to its depth {block.size[2]:g} mm; "
            f"they span {out[0][0]:g} to {out[-1][0]:g} mm",
        )
    return tuple(out)


def _hotblade_job(t: _Table, block: BlockSpec, source: str) -> HotBladeJob:
    t.reject_unknown(
        {
            "design",
            "station",
            "feed_step",
            "tolerance",
            "clearance",
            "feed_speed",
            "approach",
            "rate_hz",
            "max_gripper_speed",
            "compensate_servo_load",
        }
    )
    if t.has("design") == t.has("station"):
        raise t.error("design", "give the design as either a mesh file (design = ...) or [[job.station]] tables")
    speed = t.number("max_gripper_speed", positive=True) if t.has("max_gripper_speed") else None
    return HotBladeJob(
        design=_design_path(t, source) if t.has("design") else None,
        stations=_stations(t, block) if t.has("station") else None,
        feed_step=t.number("feed_step", 1.0, positive=True, high=block.size[2]),
        tolerance=t.number("tolerance", positive=True),
        clearance=t.number("clearance", 10.0, positive=True),
        feed_speed=t.number("feed_speed", positive=True),
        approach=t.number("approach", 10.0, low=0.0),
        rate_hz=t.number("rate_hz", 100.0, positive=True, high=2000.0),
        max_gripper_speed=speed,
        compensate_servo_load=t.boolean("compensate_servo_load", True),
    )


def read_toml_text(path: str | Path, what: str = "a cell config") -> str:
    """The text of the TOML file ``path`` (``what`` it should be, for the messages).

    Raises :class:`ConfigError` naming the file when it is missing, a folder, unreadable, or
    not UTF-8 text (TOML files are UTF-8).
    """
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise ConfigError("cannot read the file: file not found", file=str(path)) from exc
    except IsADirectoryError as exc:
        raise ConfigError(f"cannot read the file: it is a folder; give {what} (a TOML file)", file=str(path)) from exc
    except OSError as exc:
        raise ConfigError(f"cannot read the file: {exc.strerror or exc}", file=str(path)) from exc
    except UnicodeDecodeError as exc:  # (a ValueError, so caught before the next clause)
        raise ConfigError(
            f"is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start}); "
            f"{what} must be a UTF-8 TOML file",
            file=str(path),
        ) from exc
    except ValueError as exc:  # a NUL character in the name
        raise ConfigError(f"cannot read the file: {exc}", file=repr(str(path))) from exc


def load_config(path: str | Path) -> CellConfig:
    """Load and validate a cell configuration file (TOML; mm, degrees, seconds)."""
    return load_config_text(read_toml_text(path), str(path))


def load_config_text(text: str, source: str = "<string>") -> CellConfig:
    """Parse and validate TOML text (``source`` names it in errors)."""
    try:
        data = tomllib.loads(text)
    except ValueError as exc:  # TOMLDecodeError, or an integer beyond Python's digit limit
        raise ConfigError(f"is not valid TOML: {exc}", file=source) from exc
    return parse_config(data, source)


def builtin_config_dir() -> Path:
    """The folder of the example cells shipped with wireplan (``wire_cell.toml``, ``blade_cell.toml``,
    ``hotblade_cell.toml`` with its design mesh ``hotblade_design.stl``).

    They are package data (``planner/configs``, found through :mod:`importlib.resources`), so
    they are there in a wheel install as in a checkout, whose ``configs/`` links to them.
    """
    return Path(str(resources.files("planner").joinpath("configs")))  # pip installs wireplan unpacked
