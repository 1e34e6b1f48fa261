"""Cell configurations: TOML files loaded into typed, frozen dataclasses.

Files are written in the units a person types: **millimetres, degrees, seconds**
(Young's modulus in MPa = N/mm², density in kg/m³). The dataclasses hold millimetres
and **radians**. Every validation error is a :class:`~planner.errors.ConfigError` that
names the file, the key, the bad value and what is allowed.

A cell has a ``[cell]`` table (``name``, ``job`` = ``"wire"`` or ``"blade"``), a
``[bus]`` table (serial port of the Dynamixel bus), one or more ``[[arm]]`` tables with
``[[arm.joint]]`` sub-tables (one per revolute joint, with its servo), and either
``[wire]`` + ``[job]`` (wire job) or ``[blade]`` + ``[job]`` (blade job). See
``configs/wire_cell.toml`` and ``configs/blade_cell.toml``. Every table is checked whole: a
key it does not know (a typo) and a table the job does not use (``[blade]`` in a wire cell)
are refused, not ignored. Files must be UTF-8 text, as TOML requires.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np

from planner import calibration
from planner.errors import ConfigError
from planner.geometry import MIN_RELATIVE_CHORD_ERROR, Pose
from planner.servos import SERVO_MODELS, ServoSpec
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
    yield strain (dimensionless), density (kg/m³)."""

    length: float
    radius: float
    youngs_modulus: float
    yield_strain: float
    density: float

    @property
    def bending_stiffness(self) -> float:
        """EI in N·mm² for a solid round section, I = π r⁴ / 4."""
        return self.youngs_modulus * math.pi * self.radius**4 / 4.0


@dataclass(frozen=True)
class BladeSpec:
    """The flexible blade carried by the cutting arm (mm)."""

    length: float
    width: float
    thickness: float


@dataclass(frozen=True)
class WireJob:
    """Move the two grippers from ``start`` to ``goal`` (pairs of poses, mm and rad) in ``steps``
    quasi-static equilibrium steps; stream at ``rate_hz``. ``max_gripper_speed`` (mm/s, or
    None for the joints' limits alone) caps the speed of both grippers: a slow, quasi-static
    motion keeps the servos' dynamic lag and the wire's inertia out of the shape.
    ``compensate_servo_load`` (default true): stream joint commands that make the servos,
    springs under the wire's end loads and lagging a ramp, hold the planned joint angles
    (:mod:`planner.jobs.wire._compensation`); false streams the planned joint angles themselves."""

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
    """A whole cell: where it was loaded from, its bus, arms and job."""

    name: str
    path: str
    job_kind: Literal["wire", "blade"]
    bus: BusSpec
    arms: tuple[ArmSpec, ...]
    job: WireJob | BladeJob
    wire: WireSpec | None = None
    blade: BladeSpec | None = None

    @property
    def joints(self) -> tuple[JointSpec, ...]:
        """All joints of all arms, in arm order."""
        return tuple(j for arm in self.arms for j in arm.joints)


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


def _servo(t: _Table) -> ServoSpec:
    model_name = t.string("model", choices=tuple(SERVO_MODELS))
    return ServoSpec(
        id=t.integer("servo_id", low=0, high=252),
        model=SERVO_MODELS[model_name],
        offset=math.radians(t.number("offset", 0.0)),
        direction=t.integer("direction", 1, choices=(1, -1)),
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
    t.reject_unknown({"length", "radius", "youngs_modulus", "yield_strain", "density"})
    return WireSpec(
        length=t.number("length", positive=True),
        radius=t.number("radius", positive=True),
        youngs_modulus=t.number("youngs_modulus", positive=True),
        yield_strain=t.number("yield_strain", positive=True, high=0.2),
        density=t.number("density", 7850.0, positive=True),
    )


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


def parse_config(data: dict[str, Any], source: str = "<config>") -> CellConfig:
    """Validate an already-parsed TOML document (``source`` names it in errors)."""
    top = _Table(data, source, "")
    top.reject_unknown({"cell", "bus", "arm", "wire", "blade", "job"})
    cell = top.table("cell")
    cell.reject_unknown({"name", "job", "description"})
    if cell.has("description") and not isinstance(cell.raw("description"), str):
        raise cell.error("description", f"must be a string, got {show(cell.raw('description'))}")
    kind = cell.string("job", choices=("wire", "blade"))
    unused = {"wire": "blade", "blade": "wire"}[kind]
    if top.has(unused):
        raise top.error(
            unused,
            f"is not used by a {kind} job (cell.job = {kind!r}); remove the [{unused}] table, "
            f"or set cell.job = {unused!r}",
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
    """The folder of the example cells shipped with wireplan (``wire_cell.toml``, ``blade_cell.toml``).

    They are package data (``planner/configs``, found through :mod:`importlib.resources`), so
    they are there in a wheel install as in a checkout, whose ``configs/`` links to them.
    """
    return Path(str(resources.files("planner").joinpath("configs")))  # pip installs wireplan unpacked
