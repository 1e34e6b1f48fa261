"""The hot-blade job's planner: the blade's end poses along the feed, the cut they make, the motion.

:func:`plan_hotblade` takes the design (a mesh, or stations of design points lofted into one)
and, at stations every ``feed_step`` mm through the block:

1. **Sections and targets.** The design's section at each station's feed
   (:func:`~planner.jobs.hotblade._design.section_profiles`), offset by half the kerf toward
   the waste side: the curve the blade's centre line must follow (in the world's cutting
   plane: the block frame shifted by the block's origin).
2. **Fit.** The blade's end poses whose part inside the block best fits each target
   (:func:`~planner.jobs.hotblade._fit.fit_stations`: one equilibrium branch along the feed,
   each station warm-started from the previous ones, stable, elastic, ends outside the block).
3. **Joint path.** Both arms' inverse kinematics on the elbow branches whose links stay off the
   blade, off each other and outside the block's footprint, and the feed axis (motor rad);
   ``approach`` mm of feed before and after the block, along which the joints continue the
   first and last stations' motion in a straight line (so the path enters and leaves the block
   without turning), the blade there checked like the stations'.
4. **The cut between stations.** The joints follow the spline through their waypoints
   (:func:`planner.motion.timing.path_spline`, the path the trajectory follows), so the blade
   between two stations is GNB between the grippers' poses there (forward kinematics), warm
   from the station before: :data:`BETWEEN` sections between every two stations are cut and
   checked like the stations themselves.
5. **In space.** Every held blade (approach, stations, between them, exit) is lifted into
   space under its weight and must be verified stable there too: a blade that would buckle
   sideways with a twist is refused, naming the stations
   (:mod:`planner.jobs.hotblade._spatial`).
6. **The cut surface and design feedback.** The part's face at every checked section is the
   blade inside the block offset by half the kerf toward the part; lofted, it is the predicted
   cut surface (:func:`~planner.jobs.hotblade._surface.cut_surface`), measured against the
   design mesh (:func:`~planner.jobs.hotblade._surface.deviation`). A cut off the design by more
   than ``tolerance`` is refused, naming the stations.
7. **Motion.** The seven joints time-parametrised as one path (every joint's limits, the feed
   at most ``feed_speed``, the grippers at most ``max_gripper_speed``), with the servo-load
   compensation of the wire job (:mod:`planner.jobs._compensation`: the blade's end loads on the
   arms; the feed carries none, the foam melting ahead of the blade).

Frames and units: see :mod:`planner.jobs.hotblade._types`; mm, rad, s; EI in N·mm².
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from planner import crossings, gnb, kernels
from planner.clamps import tool_poses, wire_pose
from planner.config import BlockSpec, CellConfig, FeedSpec, HotBladeJob, HotBladeSpec
from planner.errors import ConfigError, ConvergenceError, InfeasibleError
from planner.geometry import Curve
from planner.gnb import GNBResult
from planner.jobs import _compensation, _motion
from planner.jobs.hotblade._design import Station, load_design_mesh, offset_profile, section_profiles, stations_mesh
from planner.jobs.hotblade._fit import Footprint, StationFit, crossings_of, fit_stations
from planner.jobs.hotblade._spatial import SpatialCheck, in_space, refusal, unstable
from planner.jobs.hotblade._surface import Deviation, cut_surface, deviation
from planner.jobs.hotblade._types import CutSection, HotBladePlan, HotBladeStation
from planner.motion import timing
from planner.motion.kinematics import PlanarArm, UnreachableError
from planner.pose import Pose
from planner.progress import Progress
from planner.types import FloatArray

#: Sections checked between two consecutive stations, at equal steps of the path parameter.
BETWEEN = 1
#: Spacing (mm) of the points of a cut section along the blade.
SECTION_SPACING = 0.5
#: Links of the arms must stay this far (mm) outside the block's footprint.
LINK_CLEARANCE = 5.0
#: Largest distance (fraction of the length) of a blade between stations from the station
#: before it: farther is a snap-through (as the fit's jump rule).
MAX_JUMP = 0.05


@dataclass(frozen=True)
class _Cell:
    config: CellConfig
    arms: tuple[PlanarArm, PlanarArm]
    blade: HotBladeSpec
    block: BlockSpec
    feed: FeedSpec
    job: HotBladeJob
    footprint: Footprint

    @classmethod
    def from_config(cls, config: CellConfig) -> _Cell:
        job = config.job
        if (
            config.job_kind != "hotblade"
            or not isinstance(job, HotBladeJob)
            or config.hotblade is None
            or config.block is None
            or config.feed is None
        ):
            raise ConfigError(
                f'this is a {config.job_kind} cell; the hot-blade planner needs job = "hotblade"',
                file=config.path,
                key="cell.job",
            )
        left, right = (PlanarArm.from_spec(a) for a in config.arms)
        return cls(
            config, (left, right), config.hotblade, config.block, config.feed, job, Footprint(*config.block.footprint)
        )

    @property
    def EI(self) -> float:
        return self.blade.bending_stiffness


def station_feeds(depth: float, step: float) -> FloatArray:
    """Feeds (mm) of the stations: 0 to ``depth`` in equal steps of at most ``step``."""
    return np.linspace(0.0, depth, max(1, math.ceil(depth / step - 1e-9)) + 1)


def _design(cell: _Cell) -> trimesh.Trimesh:
    """The design mesh (block frame): the job's mesh file, or its stations lofted."""
    depth = cell.block.size[2]
    if cell.job.design is not None:
        return load_design_mesh(cell.job.design, (0.0, depth))
    assert cell.job.stations is not None
    return stations_mesh([Station(f, np.array(p)) for f, p in cell.job.stations], feed_step=cell.job.feed_step)


def _to_world(curve: Curve, origin: tuple[float, float]) -> Curve:
    return Curve(
        s=curve.s,
        x=curve.x + origin[0],
        y=curve.y + origin[1],
        heading=curve.heading,
        curvature=curve.curvature,
        label=curve.label,
    )


def _waste_side(block: BlockSpec) -> str:
    return "left" if block.part_side == "right" else "right"


def _targets(cell: _Cell, profiles: Sequence[Curve]) -> list[Curve]:
    """The curves the blade's centre line must follow (world frame): each design section offset
    by half the kerf toward the waste."""
    return [
        _to_world(offset_profile(p, cell.blade.kerf / 2.0, _waste_side(cell.block)), cell.block.origin)
        for p in profiles
    ]


# --------------------------------------------------------------------------- joint path
def _links_enter(points: FloatArray, footprint: Footprint, margin: float) -> bool:
    """Whether the polyline of an arm's joints ``points`` (J, 2) comes within ``margin`` of the
    footprint: a vertex inside the grown rectangle, or a link crossing one of its sides."""
    x0, y0, x1, y1 = (
        footprint.x_min - margin,
        footprint.y_min - margin,
        footprint.x_max + margin,
        footprint.y_max + margin,
    )
    inside = (points[:, 0] > x0) & (points[:, 0] < x1) & (points[:, 1] > y0) & (points[:, 1] < y1)
    if inside.any():
        return True
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    return bool(
        crossings.crossing_pairs(crossings.polyline_segments(points), crossings.polyline_segments(corners)).any()
    )


def _collision(cell: _Cell, ql: FloatArray, qr: FloatArray, shapes: Sequence[GNBResult]) -> tuple[int, str] | None:
    """The first waypoint (index, why) at which the arms at ``ql``, ``qr`` hit the blade, each
    other or the block; None if none does."""
    pts = (cell.arms[0].joint_points(ql), cell.arms[1].joint_points(qr))
    for k, w in enumerate(shapes):
        arms = (pts[0][k], pts[1][k])
        idx = crossings.sample_indices(len(w.s), 128)
        hit = crossings.wire_link_crossing(w.points[idx], arms)
        if hit is not None:
            return k, f"the blade crosses link {hit[2] + 1} of the {cell.arms[hit[1]].name} arm"
        cross = crossings.arm_arm_crossing(arms)
        if cross is not None:
            return k, f"link {cross[0] + 1} of the {cell.arms[0].name} arm crosses link {cross[1] + 1} of the other"
        for arm, joints in zip(cell.arms, arms):
            if _links_enter(joints, cell.footprint, LINK_CLEARANCE):
                return k, f"the {arm.name} arm comes within {LINK_CLEARANCE:g} mm of the block"
    return None


def _joint_path(cell: _Cell, shapes: Sequence[GNBResult], feeds: FloatArray, names: Sequence[str]) -> FloatArray:
    """Joint waypoints (N, 7): both arms holding the blades ``shapes`` (on elbow branches free of
    collisions, tried +1 before −1 for each arm), then the feed at ``feeds`` mm (motor rad).
    ``names`` the waypoints in errors. Raises :class:`InfeasibleError`."""
    lt, rt = tool_poses([w.start for w in shapes], [w.end for w in shapes])
    options: list[list[FloatArray]] = []
    for arm, poses in zip(cell.arms, (lt, rt)):
        found, failures = [], []
        for branch in (1, -1):
            try:
                found.append(arm.ik_path(poses, branch=branch))
            except UnreachableError as exc:
                failures.append(exc)
        if not found:
            worst = max(failures, key=lambda e: e.index or 0)
            raise InfeasibleError(f"{names[worst.index or 0]}: the {arm.name} arm cannot hold the blade's end: {worst}")
        options.append(found)
    latest: tuple[int, str] | None = None
    for ql in options[0]:
        for qr in options[1]:
            hit = _collision(cell, ql, qr, shapes)
            if hit is None:
                return np.column_stack([ql, qr, cell.feed.to_motor(feeds)])
            if latest is None or hit[0] > latest[0]:
                latest = hit
    assert latest is not None
    raise InfeasibleError(f"{names[latest[0]]}: {latest[1]} on every elbow branch")


# --------------------------------------------------------------------------- the cut
def _blade_cut(cell: _Cell, w: GNBResult, fit: StationFit | None = None) -> FloatArray:
    """The part's face cut by the blade ``w`` (world frame): its part inside the footprint offset
    by half the kerf toward the part, in the block frame ((n, 2), mm, from its end of smaller x).
    ``fit``: the station fit whose entry and exit arc lengths are known (else found here)."""
    s_in, s_out = (fit.s_in, fit.s_out) if fit is not None else crossings_of(w, cell.footprint, "the blade")
    s = np.linspace(s_in, s_out, max(2, math.ceil((s_out - s_in) / SECTION_SPACING) + 1))
    x, y, heading, _ = w.at(s)
    sigma = 1.0 if cell.block.part_side == "left" else -1.0
    d = sigma * cell.blade.kerf / 2.0
    ox, oy = cell.block.origin
    return np.column_stack([x - d * np.sin(heading) - ox, y + d * np.cos(heading) - oy])


def _held(cell: _Cell, left: Pose, right: Pose, near: GNBResult, where: str) -> GNBResult:
    """The blade between the grippers' poses ``left``/``right``, on the branch of ``near``, checked
    stable, elastic and not jumping from ``near``."""
    b = cell.blade
    try:
        w = gnb.solve(
            left, right, b.length, EI=cell.EI, guess=near, radius=b.strain_radius, yield_strain=b.yield_strain
        )
    except (ConvergenceError, InfeasibleError) as exc:
        raise InfeasibleError(f"{where}: no blade equilibrium near the previous station's: {exc}") from exc
    if not w.stable:
        raise InfeasibleError(f"{where}: the blade is {w.stability_report}")
    if w.elastic is False:
        raise InfeasibleError(f"{where}: the blade bends beyond its yield strain ({w.max_strain:.4g})")
    px, py = (near.x, near.y) if np.array_equal(near.s, w.s) else near.at(w.s)[:2]
    jump = float(np.max(np.hypot(w.x - px, w.y - py)))
    if jump > MAX_JUMP * b.length:
        raise InfeasibleError(f"{where}: the blade jumps {jump:.3g} mm from the station before (a snap-through)")
    return w


def _gripper_poses(cell: _Cell, q: FloatArray) -> tuple[Pose, Pose]:
    """The blade's end poses held by the arms at joint angles ``q`` (7,: arms, then the feed)."""
    a = cell.arms[0].dof
    left, right = cell.arms[0].fk(q[:a]), cell.arms[1].fk(q[a : a + cell.arms[1].dof])
    return wire_pose(Pose(*map(float, left)), 0), wire_pose(Pose(*map(float, right)), 1)


def _between(
    cell: _Cell, path: FloatArray, first: int, shapes: Sequence[GNBResult], names: Sequence[str]
) -> list[tuple[float, FloatArray, int, GNBResult]]:
    """The sections cut between consecutive stations (waypoints ``first`` … ``first + len(shapes)
    − 1`` of ``path``): (feed mm, face points, index of the station before, the blade). The joints
    there are the path spline's (the last 7 columns of ``path``: where the arms are)."""
    spline = timing.path_spline(path)
    knots = spline.x
    out = []
    for i in range(len(shapes) - 1):
        a, b = knots[first + i], knots[first + i + 1]
        near = shapes[i]
        for j in range(1, BETWEEN + 1):
            q = spline(a + (b - a) * j / (BETWEEN + 1))[-7:]
            left, right = _gripper_poses(cell, q)
            near = _held(cell, left, right, near, f"between {names[first + i]} and {names[first + i + 1]}")
            out.append((float(cell.feed.to_slide(q[-1])), _blade_cut(cell, near), i, near))
    return out


def _extended(
    cell: _Cell, q_end: FloatArray, f_end: FloatArray, feeds: FloatArray, near: GNBResult, names: Sequence[str]
) -> tuple[FloatArray, list[GNBResult]]:
    """The joints at the approach (or exit) ``feeds``: the tangent of the joint path at the
    first (last) station continued in a straight line to each feed, so the path runs through the
    block's face without a kink (a waypoint held still, or a chord, would make the path's spline
    ring into the first stations' cut). ``q_end`` (3, 7): the waypoints of the three stations
    nearest the face at ``f_end`` (equally spaced, the face first); the tangent is their
    one-sided second-order difference. The blade there is GNB on the branch of the station
    ``near``, from the nearest station outward, checked like the stations' (joint limits,
    stable, elastic, no collision). Returns the waypoints (len(feeds), 7) and the blades."""
    if not len(feeds):
        return np.zeros((0, q_end.shape[1])), []
    if len(q_end) < 3:
        slope = (q_end[1] - q_end[0]) / (f_end[1] - f_end[0])
    else:
        slope = (-3.0 * q_end[0] + 4.0 * q_end[1] - q_end[2]) / (f_end[2] - f_end[0])
    q = q_end[0] + (feeds - f_end[0])[:, None] * slope
    q[:, -1] = cell.feed.to_motor(feeds)
    lower = np.array([j.lower for j in cell.config.joints])
    upper = np.array([j.upper for j in cell.config.joints])
    order = np.argsort(np.abs(feeds - f_end[0]))  # from the block outward
    shapes: list[GNBResult | None] = [None] * len(feeds)
    for k in order:
        bad = np.flatnonzero((q[k] < lower) | (q[k] > upper))
        if len(bad):
            j = cell.config.joints[int(bad[0])]
            raise InfeasibleError(f"{names[k]}: joint {j.name!r} leaves its limits continuing the stations' motion")
        near = _held(cell, *_gripper_poses(cell, q[k]), near, names[k])
        shapes[k] = near
    held = [w for w in shapes if w is not None]
    arm = cell.arms[0].dof
    hit = _collision(cell, q[:, :arm], q[:, arm : arm + cell.arms[1].dof], held)
    if hit is not None:
        raise InfeasibleError(f"{names[hit[0]]}: {hit[1]}")
    return q, held


def _ranges(indices: Sequence[int]) -> str:
    """Indices as ranges: "3, 7–12"."""
    groups: list[list[int]] = []
    for k in sorted(set(indices)):
        if groups and k == groups[-1][1] + 1:
            groups[-1][1] = k
        else:
            groups.append([k, k])
    return ", ".join(str(a) if a == b else f"{a}–{b}" for a, b in groups)


def _in_space(
    cell: _Cell,
    approach: tuple[FloatArray, Sequence[GNBResult]],
    cut: tuple[FloatArray, Sequence[GNBResult]],
    between: Sequence[tuple[float, FloatArray, int, GNBResult]],
    exit_: tuple[FloatArray, Sequence[GNBResult]],
    names: Sequence[str],
) -> SpatialCheck:
    """Every blade the plan holds in space, in feed order (the approach, the stations and the
    sections between them, the exit; :mod:`planner.jobs.hotblade._spatial`); each ``(feeds,
    blades)``, ``names`` the waypoints'. Raises :class:`InfeasibleError` naming the stations
    (and the approach or exit waypoints) whose blade, stable in the plane, is not verified
    stable in space: a station itself, or both stations around a section between them."""
    first = len(approach[0])
    inner: list[tuple[float, GNBResult, str, int, tuple[int, ...]]] = [
        (float(f), w, names[first + k], k, (k,)) for k, (f, w) in enumerate(zip(*cut))
    ]
    inner += [
        (f, w, f"between {names[first + i]} and {names[first + i + 1]}", -1, (i, i + 1)) for f, _, i, w in between
    ]
    inner.sort(key=lambda r: r[0])
    outer = [(f, w, n, -1, ()) for f, w, n in zip(approach[0], approach[1], names[:first])]
    last = [(f, w, n, -1, ()) for f, w, n in zip(exit_[0], exit_[1], names[first + len(cut[0]) :])]
    rows = outer + inner + last
    check = in_space(cell.blade, [r[1] for r in rows], [r[2] for r in rows], [r[0] for r in rows], [r[3] for r in rows])
    bad = unstable(check)
    if bad:
        stations = sorted({k for i in bad for k in rows[i][4]})
        words = [rows[i][2] for i in bad if not rows[i][4]]
        if stations:
            n = len(cut[0])
            words.insert(0, f"stations {_ranges(stations)} (of 0–{n - 1}, every {cell.job.feed_step:g} mm of feed)")
        raise refusal(check, bad, "; ".join(words))
    return check


def _approach_feeds(cell: _Cell) -> tuple[FloatArray, FloatArray]:
    """Feeds (mm) of the waypoints before the block (from −approach, excluding 0) and after it
    (excluding the block's depth, to depth + approach), at most ``feed_step`` apart."""
    d, step, depth = cell.job.approach, cell.job.feed_step, cell.block.size[2]
    if d == 0.0:
        return np.zeros(0), np.zeros(0)
    n = max(1, math.ceil(d / step - 1e-9))
    return np.linspace(-d, 0.0, n + 1)[:-1], np.linspace(depth, depth + d, n + 1)[1:]


def plan_hotblade(config: CellConfig, progress: Progress | None = None) -> HotBladePlan:
    """Plan the hot-blade job of ``config`` (see the module docstring).

    ``progress(stage, fraction)`` is called now and then. Raises
    :class:`~planner.errors.ConfigError` (not a hot-blade cell), :class:`~planner.errors.InputError`
    (a design that cannot be read or sliced) and :class:`~planner.errors.InfeasibleError` (a station
    the blade cannot fit or the arms cannot hold, a snap-through, a blade that would buckle sideways
    in space, a cut off the design by more than the tolerance, the joints' limits); nothing is
    written in those cases.
    """
    cell = _Cell.from_config(config)
    job, blade = cell.job, cell.blade
    say = progress if progress is not None else (lambda stage, fraction: None)
    clock: dict[str, float] = {}
    t0 = time.perf_counter()
    say("design sections", 0.0)
    design = _design(cell)
    feeds = station_feeds(cell.block.size[2], job.feed_step)
    profiles = section_profiles(design, feeds, cell.block.size[:2])
    goals = _targets(cell, profiles)
    clock["sections"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    with kernels.compiling(say, kernels.GNB_MODULES + kernels.ROD_MODULES + kernels.HOTBLADE_MODULES):
        fits = fit_stations(
            goals,
            blade.length,
            cell.footprint,
            feeds=feeds.tolist(),
            EI=cell.EI,
            radius=blade.strain_radius,
            yield_strain=blade.yield_strain,
            clearance=job.clearance,
            progress=say,
        )
    clock["fit"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    say("joint path", 0.0)
    before, after = _approach_feeds(cell)
    shapes = [f.shape for f in fits]
    names = (
        [f"the approach (feed {f:g} mm)" for f in before]
        + [f"station {k} (feed {f:g} mm)" for k, f in enumerate(feeds)]
        + [f"the exit (feed {f:g} mm)" for f in after]
    )
    q_cut = _joint_path(cell, shapes, feeds, names[len(before) : len(before) + len(feeds)])
    q_in, held_in = _extended(cell, q_cut[:3], feeds[:3], before, shapes[0], names[: len(before)])
    q_out, held_out = _extended(
        cell, q_cut[::-1][:3], feeds[::-1][:3], after, shapes[-1], names[len(before) + len(feeds) :]
    )
    q = np.vstack([q_in, q_cut, q_out])
    held = held_in + shapes + held_out
    arm_dof = sum(a.dof for a in cell.arms)
    joints = config.joints
    command = q.copy()
    if job.compensate_servo_load:
        stiffness = _compensation.joint_stiffness(joints[:arm_dof])
        command[:, :arm_dof] -= _compensation.load_corrections(cell.arms, stiffness, q[:, :arm_dof], held)
    path = np.hstack([command, q]) if job.compensate_servo_load else q
    say("the cut between stations", 0.0)
    between = _between(cell, path, len(before), shapes, names)
    clock["joint_path_and_between"] = time.perf_counter() - t2
    t_space = time.perf_counter()
    say("the blade in space", 0.0)
    with kernels.compiling(say, kernels.ROD3D_MODULES):
        space = _in_space(cell, (before, held_in), (feeds, shapes), between, (after, held_out), names)
    clock["spatial"] = time.perf_counter() - t_space
    t3 = time.perf_counter()
    say("cut surface", 0.0)
    inside = slice(len(held_in), len(space.blades) - len(held_out))
    with kernels.compiling(say, kernels.HOTBLADE_MODULES):
        sections = _cut_sections(cell, fits, between, design, space.margins[inside])
    clock["cut_surface"] = time.perf_counter() - t3
    t4 = time.perf_counter()
    say("time parametrisation", 0.0)
    lead = _compensation.command_lead(joints, job.rate_hz) if job.compensate_servo_load else 0.0
    speeds = [j.max_velocity for j in joints]
    speeds[-1] = min(speeds[-1], float(cell.feed.to_motor(job.feed_speed)))
    both = _motion.parametrize(
        joints, cell.arms, path, rate_hz=job.rate_hz, max_gripper_speed=job.max_gripper_speed, max_velocity=speeds
    )
    times = _motion.waypoint_times(both, path) + lead
    trajectory = _compensation.hold_at_end(_motion.columns(both, len(joints), tuple(j.name for j in joints)), lead)
    clock["time_parametrisation"] = time.perf_counter() - t4
    clock["total"] = time.perf_counter() - t0
    cut, dev, faces = sections
    station_max = {c.station: c.max_deviation for c in faces if c.station is not None}
    first = len(before)
    spatial_index = {int(k): i for i, k in enumerate(space.stations) if k >= 0}
    stations = tuple(
        HotBladeStation(
            index=k,
            feed=float(feeds[k]),
            time=float(times[first + k]),
            left=fit.shape.start,
            right=fit.shape.end,
            shape=fit.shape,
            target=goals[k],
            fit=fit,
            q=q[first + k],
            command=command[first + k],
            max_deviation=station_max[k],
            spatial=space.blades[spatial_index[k]],
        )
        for k, fit in enumerate(fits)
    )
    say("done", 1.0)
    return HotBladePlan(
        config=config,
        stations=stations,
        sections=faces,
        cut=cut,
        design=design,
        deviation=dev,
        trajectory=trajectory,
        spatial=space,
        info={
            "EI": cell.EI,
            "timing_s": clock,
            "between_stations": BETWEEN,
            "approach_waypoints": (len(before), len(after)),
            "servo_compensation": {
                "compensated": job.compensate_servo_load,
                "lead_s": lead,
                "max_correction_rad": float(np.max(np.abs(command - q))),
            },
        },
    )


def _cut_sections(
    cell: _Cell,
    fits: Sequence[StationFit],
    between: Sequence[tuple[float, FloatArray, int, GNBResult]],
    design: trimesh.Trimesh,
    spatial: FloatArray,
) -> tuple[trimesh.Trimesh, Deviation, tuple[CutSection, ...]]:
    """The predicted cut surface through the stations' and the between-stations' sections, its
    deviation from ``design``, and the sections with their largest deviation (at their vertices
    of the cut mesh) and ``spatial`` margin (one per section, in feed order). Raises
    :class:`InfeasibleError` naming the stations where the cut is off the design by more than
    the tolerance."""
    rows: list[tuple[float, FloatArray, int | None, int]] = [
        (float(f), _blade_cut(cell, fit.shape, fit), k, k)
        for k, (fit, f) in enumerate(zip(fits, station_feeds(cell.block.size[2], cell.job.feed_step)))
    ]
    rows += [(f, pts, None, k) for f, pts, k, _ in between]
    rows.sort(key=lambda r: r[0])
    feeds = np.array([r[0] for r in rows])
    if (np.diff(feeds) <= 0.0).any():
        i = int(np.flatnonzero(np.diff(feeds) <= 0.0)[0])
        raise InfeasibleError(
            f"the feed does not advance between sections at {feeds[i]:g} and {feeds[i + 1]:g} mm: the joint path "
            f"moves the block backward there"
        )
    cut = cut_surface(feeds, [r[1] for r in rows])
    dev = deviation(cut, design)
    per_section = dev.vertex_mm.reshape(len(rows), -1).max(axis=1)
    faces = tuple(
        CutSection(feed=r[0], points=r[1], station=r[2], max_deviation=float(m), spatial_margin=float(mu))
        for r, m, mu in zip(rows, per_section, spatial, strict=True)
    )
    tol = cell.job.tolerance
    if dev.max_mm > tol:
        bad = [r[3] for r, m in zip(rows, per_section) if m > tol]
        x, y, z = dev.where
        raise InfeasibleError(
            f"the design cannot be cut within its tolerance of {tol:g} mm: the nearest surface the blade can cut "
            f"is {dev.max_mm:.3g} mm from it at ({x:.1f}, {y:.1f}, {z:.1f}) mm (block frame); stations "
            f"{_ranges(bad)} (of 0–{len(fits) - 1}, every {cell.job.feed_step:g} mm of feed) are off by more"
        )
    return cut, dev, faces


__all__ = ["BETWEEN", "LINK_CLEARANCE", "MAX_JUMP", "SECTION_SPACING", "plan_hotblade", "station_feeds"]
