"""The blade job: cut along a fair contour with the blade tangent to it.

From a blade :class:`~planner.config.CellConfig`:

1. the cut contour is the CBS (:func:`planner.cbs.solve`) through the design points with
   the configured start and end headings;
2. the tool path is a straight lead-in along the start heading, the contour, and a straight
   lead-out along the end heading; it is discretised into tool poses with the chord error
   bound of :func:`planner.motion.path.discretize` (mm), the tool heading equal to the path heading
   (the blade tangent to the cut);
3. the arm's joints reach every pose by :meth:`planner.motion.kinematics.PlanarArm.ik_path` on one
   continuous elbow branch inside the joint limits (otherwise an ``UnreachableError`` names
   the pose and where it lies on the path, before anything is written);
4. :func:`planner.motion.timing.parametrize` times the joint path with the tool's arc length as
   path parameter, the feed speed as a cap on the tool point's true speed |J(q) q̇| (the
   joint spline's tool point runs up to ~0.1 % more than one mm per mm of the parameter
   between the poses, so capping the parameter's speed would overshoot the feed), and the
   joints' velocity and acceleration limits (which shape the start and stop ramps);
5. the tool path the arm really follows (forward kinematics of the joint spline) is
   checked against the contour: its distance to the contour must stay below
   ``max_chord_error`` and its heading must follow the contour's; otherwise the waypoints
   are made denser and the plan is redone.

:func:`plan_blade` returns a :class:`BladePlan`; :func:`write_plan` writes its files and
plots; :func:`summary` gives the numbers the CLI prints. Units: mm, s, rad (degrees only
in file columns and plot labels that say so).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from planner import cbs, kernels, validate
from planner.config import BladeJob, CellConfig
from planner.errors import ConfigError, InfeasibleError
from planner.geometry import Curve, wrap_angle
from planner.types import FloatArray
from planner.jobs._output import arm_limits, joint_peaks, plot_joints, save_figure, write_csv
from planner.motion.kinematics import PlanarArm, UnreachableError
from planner.outputs import Staging, staged
from planner.motion.path import MAX_POSES, ToolPath, discretize, smallest_chord_error
from planner.progress import Progress
from planner.motion.timing import parametrize, path_spline
from planner.motion.trajectory import JointTrajectory

#: Default longest step between tool poses (mm); halved while the followed path deviates too much.
DEFAULT_MAX_STEP = 5.0
_REFINEMENTS = 5
#: The followed path is checked against the contour discretised to max_chord_error / this.
REFERENCE_FACTOR = 10.0
#: A sample counts as "at feed" in the report when its tool speed is within this fraction below it.
FEED_TOLERANCE = 1e-3
SEGMENTS = ("lead-in", "contour", "lead-out")


@dataclass(frozen=True, eq=False)
class BladePlan:
    """A planned cut.

    ``contour``: the CBS cut contour (a :class:`~planner.geometry.Curve`). ``poses``: the tool
    poses along lead-in, contour and lead-out (arc length ``s`` from the start of the
    lead-in, mm). ``segment``: 0 / 1 / 2 per pose for lead-in / contour / lead-out.
    ``waypoints``: joint angles (N, dof) at the poses. ``trajectory``: the timed joint
    trajectory. ``arm``: the kinematic model. ``report``: what was done (see :func:`plan_blade`).
    """

    config: CellConfig
    arm: PlanarArm
    contour: Curve
    poses: ToolPath
    segment: FloatArray
    waypoints: FloatArray
    trajectory: JointTrajectory
    report: Mapping[str, Any] = field(default_factory=dict)


def lead_heading(sigma: FloatArray, heading: float, kappa: float, length: float) -> FloatArray:
    """Tool heading on a straight lead at signed distance ``sigma`` from its junction with the
    contour (sigma in [-length, 0] for the lead-in, [0, length] for the lead-out).

    The heading blends quadratically so that at the junction it equals the contour's heading
    and turns at the contour's rate ``kappa`` (rad/mm), and at the lead's far end it stops
    turning: h(σ) = heading + κ σ - κ σ |σ| / (2 length). A constant heading on the lead would
    make the wrist's rate jump by κ·v at the junction (an infinite acceleration at feed
    speed v); with the blend the tool heading is C¹ along the whole path, so the blade is
    exactly tangent on the contour at feed speed. The blade turns by κ·length/2 on the lead."""
    sigma = np.asarray(sigma, dtype=float)
    return heading + kappa * sigma - kappa * sigma * np.abs(sigma) / (2.0 * length)


def _lead(start: FloatArray, direction: float, length: float, s0: float, max_step: float,
          heading: Callable[[FloatArray], FloatArray]) -> ToolPath:
    """Poses on a straight segment of ``length`` from ``start`` along ``direction`` (chord error 0),
    with tool heading ``heading(distance from start)``."""
    n = max(1, math.ceil(length / max_step)) + 1
    d = np.linspace(0.0, length, n)
    return ToolPath(s=s0 + d, x=start[0] + d * math.cos(direction), y=start[1] + d * math.sin(direction),
                    heading=heading(d), curvature=np.zeros(n), chord_bound=np.zeros(n - 1), max_chord_error=0.0)


def _join(parts: list[ToolPath], eps: float) -> tuple[ToolPath, FloatArray]:
    """Concatenate consecutive tool paths (each starts where the previous ended)."""
    keep = [parts[0]] + [ToolPath(p.s[1:], p.x[1:], p.y[1:], p.heading[1:], p.curvature[1:], p.chord_bound, eps)
                         for p in parts[1:]]
    seg = np.concatenate([np.full(len(p.s), k) for k, p in enumerate(keep)])
    cat = [np.concatenate([getattr(p, name) for p in keep]) for name in ("s", "x", "y", "heading", "curvature",
                                                                         "chord_bound")]
    return ToolPath(*cat, max_chord_error=eps), seg


def tool_path(contour: Curve, job: BladeJob, max_step: float = DEFAULT_MAX_STEP) -> tuple[ToolPath, FloatArray]:
    """Tool poses along lead-in, ``contour`` and lead-out, and each pose's segment (0/1/2).

    Arc length ``s`` runs from the start of the lead-in; positions on the leads are on the
    straight lines along the contour's end headings; headings there follow
    :func:`lead_heading`; the contour's poses come from :func:`planner.motion.path.discretize`."""
    on = discretize(contour, job.max_chord_error, max_step=max_step)
    h0, h1 = float(contour.heading[0]), float(contour.heading[-1])
    k0, k1 = float(contour.curvature[0]), float(contour.curvature[-1])
    parts: list[ToolPath] = []
    segs: list[int] = []
    if job.lead_in > 0:
        start = np.array([contour.x[0], contour.y[0]]) - job.lead_in * np.array([math.cos(h0), math.sin(h0)])
        parts.append(_lead(start, h0, job.lead_in, 0.0, max_step,
                           lambda d: lead_heading(d - job.lead_in, h0, k0, job.lead_in)))
        segs.append(0)
    parts.append(ToolPath(on.s - on.s[0] + job.lead_in, on.x, on.y, on.heading, on.curvature, on.chord_bound,
                          on.max_chord_error))
    segs.append(1)
    if job.lead_out > 0:
        end = np.array([contour.x[-1], contour.y[-1]])
        parts.append(_lead(end, h1, job.lead_out, job.lead_in + on.length, max_step,
                           lambda d: lead_heading(d, h1, k1, job.lead_out)))
        segs.append(2)
    path, seg = _join(parts, job.max_chord_error)
    return path, np.array(segs)[seg]


def _reference_polyline(contour: Curve, path: ToolPath, seg: FloatArray, eps: float) -> FloatArray:
    """The intended tool path as a dense polyline (within eps / REFERENCE_FACTOR of it): leads and contour."""
    dense = discretize(contour, eps / REFERENCE_FACTOR)
    pieces = []
    if np.any(seg == 0):
        pieces.append(np.array([[path.x[0], path.y[0]]]))
    pieces.append(dense.array[:, :2])
    if np.any(seg == 2):
        pieces.append(np.array([[path.x[-1], path.y[-1]]]))
    return np.vstack(pieces)


def project_to_polyline(points: FloatArray, poly: FloatArray, k: int = 4
                        ) -> tuple[FloatArray, NDArray[np.intp], FloatArray]:
    """Nearest point of the polyline ``poly`` (P, 2) to each point (M, 2): its distance, the
    segment index i and the fraction u ∈ [0, 1] along segment i → i + 1. Searches the
    segments next to the ``k`` nearest vertices (exact when the nearest segment touches
    one of them)."""
    tree = cKDTree(poly)
    _, idx = tree.query(points, k=min(k, len(poly)))
    idx = np.atleast_2d(idx.T).T if idx.ndim == 1 else idx
    best = np.full(len(points), np.inf)
    segment = np.zeros(len(points), dtype=np.intp)
    fraction = np.zeros(len(points))
    for col in range(idx.shape[1]):
        for off in (-1, 0):
            a = np.clip(idx[:, col] + off, 0, len(poly) - 2)
            p0, p1 = poly[a], poly[a + 1]
            d = p1 - p0
            dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
            u = np.clip(np.einsum("ij,ij->i", points - p0, d) / dd, 0.0, 1.0)
            dist = np.hypot(*(points - p0 - u[:, None] * d).T)
            closer = dist < best
            best[closer], segment[closer], fraction[closer] = dist[closer], a[closer], u[closer]
    return best, segment, fraction


def distance_to_polyline(points: FloatArray, poly: FloatArray, k: int = 4) -> FloatArray:
    """Distance from each point (M, 2) to the polyline ``poly`` (P, 2) (see
    :func:`project_to_polyline`)."""
    return project_to_polyline(points, poly, k)[0]


def _intended_heading(contour: Curve, job: BladeJob, s: FloatArray) -> FloatArray:
    """Heading of the intended tool path at tool arc length ``s``: :func:`lead_heading` on the
    leads, the contour's heading (interpolated between its dense samples) on the contour."""
    sigma = s - job.lead_in
    h = contour.at(np.clip(sigma, 0.0, contour.length) + contour.s[0])[2]
    before, after = sigma < 0, sigma > contour.length
    if np.any(before):
        h[before] = lead_heading(sigma[before], float(contour.heading[0]), float(contour.curvature[0]), job.lead_in)
    if np.any(after):
        h[after] = lead_heading(sigma[after] - contour.length, float(contour.heading[-1]),
                                float(contour.curvature[-1]), job.lead_out)
    return h


def _followed_deviation(arm: PlanarArm, path: ToolPath, q: FloatArray, reference: FloatArray,
                        heading_at: Callable[[FloatArray], FloatArray], per_interval: int = 8) -> tuple[float, float]:
    """Largest distance (mm) of the tool point from the intended path, and largest heading error
    (rad) against the intended heading, along the joint spline the trajectory follows."""
    spline = path_spline(q, path.s)
    frac = np.arange(per_interval) / per_interval
    s = np.concatenate([(path.s[:-1, None] + np.diff(path.s)[:, None] * frac).ravel(), path.s[-1:]])
    tool = arm.fk(spline(s))
    dist = float(np.max(distance_to_polyline(tool[:, :2], reference)))
    herr = float(np.max(np.abs(wrap_angle(tool[:, 2] - heading_at(s)))))
    return dist, herr


def _check_blade_cell(config: CellConfig) -> tuple[BladeJob, PlanarArm]:
    if config.job_kind != "blade" or not isinstance(config.job, BladeJob):
        raise ConfigError(f"this is a {config.job_kind} cell; the blade planner needs job = \"blade\"",
                          file=config.path, key="cell.job")
    arm = PlanarArm.from_spec(config.arms[0])
    if arm.dof < 3:
        raise ConfigError(f"arm '{arm.name}' has {arm.dof} joints; keeping the blade tangent to the contour "
                          "needs at least 3 (position and heading)", file=config.path, key="arm[0].joint")
    return config.job, arm


def _ik(arm: PlanarArm, path: ToolPath, seg: FloatArray) -> FloatArray:
    try:
        return arm.ik_path(path.array)
    except UnreachableError as exc:
        i = exc.index if exc.index is not None else 0
        where = f"on the {SEGMENTS[int(seg[i])]} at arc length {path.s[i]:.2f} mm of the tool path"
        raise UnreachableError(f"{exc.detail}; the pose lies {where}", index=exc.index, pose=exc.pose,
                               reason=exc.reason) from None


def plan_blade(config: CellConfig, progress: Progress | None = None, *, max_step: float = DEFAULT_MAX_STEP,
               max_heading_error: float | None = None) -> BladePlan:
    """Plan the cut of a blade cell (see the module docstring); ``progress(stage, fraction)``.

    ``max_step`` (mm) caps the spacing of the tool poses. The tool path the arm follows (the
    joint spline through the IK solutions) must stay within ``max_chord_error`` of the
    intended path and within ``max_heading_error`` (rad; default max_chord_error / blade
    length, i.e. the blade's far end stays within max_chord_error of the tangent) of its
    heading; otherwise the poses are made denser (``max_step`` halved) and the plan redone,
    up to 5 times.
    Raises ``ConfigError`` (not a blade cell, fewer than 3 joints, ``max_chord_error`` below
    ``REFERENCE_FACTOR`` times :func:`planner.motion.path.smallest_chord_error` of the contour), ``UnreachableError``
    (an ``InfeasibleError``: a pose out of reach, beyond a joint limit or singular, named
    by index, pose and place on the path), ``InfeasibleError`` (the tolerances cannot be
    met), ``LimitError`` or ``ConvergenceError``.
    """
    job, arm = _check_blade_cell(config)
    max_step = validate.number("max_step", max_step, positive=True, kind="length")
    for key, lead in (("lead_in", job.lead_in), ("lead_out", job.lead_out)):
        if lead / max_step > MAX_POSES:
            raise ConfigError(f"{lead:g} mm is too long: with poses every {max_step:g} mm it would take more than "
                              f"{MAX_POSES} poses", file=config.path, key=f"job.{key}")
    spec = config.arms[0]
    if max_heading_error is None:
        blade_length = config.blade.length if config.blade is not None else 100.0
        max_heading_error = job.max_chord_error / blade_length
    say = progress if progress is not None else (lambda stage, fraction: None)
    clock: dict[str, float] = {}
    t0 = time.perf_counter()
    say("contour (CBS)", 0.0)
    with kernels.compiling(say, kernels.CBS_MODULES):   # the first CBS solve
        contour = cbs.solve(np.array(job.points), start_heading=job.start_heading, end_heading=job.end_heading)
    clock["contour"] = time.perf_counter() - t0
    floor = REFERENCE_FACTOR * smallest_chord_error(contour)
    if job.max_chord_error < floor:
        raise ConfigError(f"{job.max_chord_error:g} mm is too small for this contour ({contour.length:.1f} mm "
                          f"long): at least {floor:.3g} mm (the path check discretises the contour to a "
                          f"{REFERENCE_FACTOR:g}th of it, within planner.motion.path's limits)",
                          file=config.path, key="job.max_chord_error")

    def heading_at(s: FloatArray) -> FloatArray:
        return _intended_heading(contour, job, s)

    step = float(max_step)
    reference: FloatArray | None = None
    for attempt in range(1, _REFINEMENTS + 2):
        t1 = time.perf_counter()
        say("tool poses", 0.1 + 0.05 * attempt)
        path, seg = tool_path(contour, job, step)
        if reference is None:
            reference = _reference_polyline(contour, path, seg, job.max_chord_error)
        clock["poses"] = time.perf_counter() - t1
        t2 = time.perf_counter()
        q = _ik(arm, path, seg)
        clock["inverse_kinematics"] = time.perf_counter() - t2
        t3 = time.perf_counter()
        deviation, heading_error = _followed_deviation(arm, path, q, reference, heading_at)
        clock["path_check"] = time.perf_counter() - t3
        if deviation <= job.max_chord_error and heading_error <= max_heading_error:
            break
        if attempt > _REFINEMENTS:
            raise InfeasibleError(
                f"the arm's joint path strays {deviation:.4f} mm and {math.degrees(heading_error):.3f} deg from the "
                f"contour even with poses every {step:.3g} mm; "
                f"allowed: max_chord_error = {job.max_chord_error:g} mm, "
                f"{math.degrees(max_heading_error):.3f} deg")
        step /= 2.0
    t4 = time.perf_counter()
    say("time parametrisation", 0.5)
    traj = parametrize(q, spec.max_velocity, spec.max_acceleration, rate_hz=job.rate_hz,
                       path_s=path.s, tool_speed=job.feed_speed, tool_speed_of=arm.tool_speed,
                       joint_names=arm.joint_names,
                       qmin=arm.lower, qmax=arm.upper)
    clock["time_parametrisation"] = time.perf_counter() - t4
    clock["total"] = time.perf_counter() - t0
    say("done", 1.0)
    report = _report(config, contour, path, seg, traj, (deviation, heading_error, max_heading_error),
                     step, clock, q)
    return BladePlan(config=config, arm=arm, contour=contour, poses=path, segment=seg, waypoints=q,
                     trajectory=traj, report=report)


def _report(config: CellConfig, contour: Curve, path: ToolPath, seg: FloatArray, traj: JointTrajectory,
            errors: tuple[float, float, float], step: float, clock: dict[str, float],
            q: FloatArray) -> dict[str, Any]:
    deviation, heading_error, heading_tol = errors
    job = config.job
    assert isinstance(job, BladeJob)
    s_t = np.asarray(traj.info["path_s"])
    speed = np.asarray(traj.info["tool_speed"])
    lo, hi = job.lead_in, job.lead_in + contour.length
    on = (s_t >= lo) & (s_t <= hi)
    at_feed = speed[on] >= job.feed_speed * (1 - FEED_TOLERANCE)
    info = getattr(contour, "info", {}) or {}
    return {
        "contour": {"length_mm": contour.length, "design_points": len(job.points),
                    "max_abs_curvature_per_mm": float(np.max(np.abs(contour.curvature))),
                    "bending_energy": float(info.get("bending_energy", np.nan)),
                    "cbs_iterations": int(getattr(contour, "iterations", 0))},
        "poses": {"count": len(path), "lead_in": int(np.sum(seg == 0)), "contour": int(np.sum(seg == 1)),
                  "lead_out": int(np.sum(seg == 2)), "max_step_mm": step,
                  "max_chord_bound_mm": float(np.max(path.chord_bound, initial=0.0)),
                  "max_chord_error_mm": job.max_chord_error},
        "followed_path": {"max_deviation_mm": deviation, "max_heading_error_deg": math.degrees(heading_error),
                          "allowed_heading_error_deg": math.degrees(heading_tol),
                          "elbow_branch": int(np.sign(q[0, 1])) if q.shape[1] > 1 else 0},
        "feed": {"feed_speed_mm_s": job.feed_speed,
                 "fraction_of_contour_samples_at_feed": float(np.mean(at_feed)) if at_feed.size else 0.0,
                 "min_speed_on_contour_mm_s": float(np.min(speed[on])) if np.any(on) else 0.0,
                 "max_tool_speed_mm_s": float(np.max(speed))},
        "timing_s": clock,
    }


def summary(plan: BladePlan, files: list[Path] | tuple[Path, ...] = ()) -> dict[str, Any]:
    """Duration, samples and per-joint peaks against the limits (rad, rad/s, rad/s²), files written."""
    traj = plan.trajectory
    joints = joint_peaks(traj, arm_limits(plan.config.arms))
    return {"job": "blade", "cell": plan.config.name, "duration_s": traj.duration, "samples": len(traj),
            "rate_hz": traj.rate_hz, "contour_length_mm": plan.contour.length, "poses": len(plan.poses),
            "max_deviation_mm": plan.report["followed_path"]["max_deviation_mm"],
            "feed_speed_mm_s": plan.report["feed"]["feed_speed_mm_s"], "joints": joints,
            "files": [str(f) for f in files]}


def write_plan(plan: BladePlan, out_dir: str | Path | Staging) -> list[Path]:
    """Write the plan into the folder ``out_dir``, whole or not at all
    (:func:`planner.outputs.staged`); returns the final paths of the files written, which
    ``summary.json`` lists too: ``trajectory.csv``/``.json``, ``contour.csv``, ``poses.csv``,
    ``path.png``, ``curvature.png``, ``joints.png`` and ``summary.json``."""
    with staged(out_dir) as staging:
        out = staging.path
        files = [plan.trajectory.to_csv(out / "trajectory.csv"), plan.trajectory.to_json(out / "trajectory.json")]
        c = plan.contour
        files.append(write_csv(out / "contour.csv", ["s_mm", "x_mm", "y_mm", "heading_rad", "curvature_per_mm"],
                                np.column_stack([c.s, c.x, c.y, c.heading, c.curvature])))
        p = plan.poses
        names = [f"q_{n}_rad" for n in plan.arm.joint_names]
        files.append(write_csv(out / "poses.csv", ["segment", "s_mm", "x_mm", "y_mm", "heading_rad", *names],
                                np.column_stack([plan.segment, p.s, p.x, p.y, p.heading, plan.waypoints])))
        files += _plots(plan, out)
        summary_path = out / "summary.json"
        final = [staging.final(f) for f in [*files, summary_path]]
        summary_path.write_text(json.dumps({**summary(plan, final), "report": plan.report}, indent=2),
                                encoding="utf-8")
    return final


def _plots(plan: BladePlan, out: Path) -> list[Path]:
    """path.png (contour, leads, tool poses, arm), curvature.png, joints.png (limits dashed)."""
    from matplotlib.figure import Figure

    def save(fig: Figure, name: str) -> Path:
        return save_figure(fig, out / name, dpi=120)

    job = plan.config.job
    assert isinstance(job, BladeJob)
    c, p, arm = plan.contour, plan.poses, plan.arm
    fig = Figure(figsize=(9, 7), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(c.x, c.y, "-", color="tab:blue", lw=1.5, label="contour (CBS)")
    for k, style in ((0, "lead-in"), (2, "lead-out")):
        sel = plan.segment == k
        if np.any(sel):
            ax.plot(p.x[sel], p.y[sel], "--", color="tab:gray", lw=1.2, label=style)
    pts = np.array(job.points)
    ax.plot(pts[:, 0], pts[:, 1], "o", color="tab:red", ms=6, label="design points")
    blade = 0.5 * plan.config.blade.length if plan.config.blade is not None else 10.0
    every = max(1, len(p) // 60)
    for i in range(0, len(p), every):
        dx, dy = 0.5 * blade * math.cos(p.heading[i]), 0.5 * blade * math.sin(p.heading[i])
        ax.plot([p.x[i] - dx, p.x[i] + dx], [p.y[i] - dy, p.y[i] + dy], "-", color="tab:orange", lw=0.8,
                alpha=0.7, label="blade at tool poses" if i == 0 else None)
    ax.plot(p.x, p.y, ".", color="k", ms=2, label=f"tool poses ({len(p)})")
    for k, i in enumerate((0, len(p) // 2, len(p) - 1)):
        joints = np.vstack([arm.joint_points(plan.waypoints[i]), arm.fk(plan.waypoints[i])[:2]])  # + tool point
        ax.plot(joints[:, 0], joints[:, 1], "-o", color="tab:green", lw=2, ms=4, alpha=0.5 + 0.2 * k,
                label="arm (start, middle, end)" if k == 0 else None)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    dev = plan.report["followed_path"]["max_deviation_mm"]
    ax.set_title(f"{plan.config.name}: cut path, {c.length:.1f} mm contour; followed within {dev:.2g} mm")
    ax.legend(loc="best", fontsize=8)
    files = [save(fig, "path.png")]

    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(c.s, c.curvature, "-", color="tab:blue", label="contour curvature")
    ax.plot(p.s[plan.segment == 1] - job.lead_in, p.curvature[plan.segment == 1], ".", color="k", ms=3,
            label="at tool poses")
    real = getattr(c, "real_indices", None)
    if real is not None and len(real):
        for r in np.asarray(real, dtype=int):
            ax.axvline(c.s[r], color="tab:red", lw=0.6, ls=":")
    ax.set_xlabel("arc length along the contour s [mm] (dotted: design points)")
    ax.set_ylabel("curvature [1/mm]")
    ax.set_title("curvature profile of the cut contour")
    ax.legend(fontsize=8)
    files.append(save(fig, "curvature.png"))

    files.append(plot_joints(plan.trajectory, arm_limits(plan.config.arms), out / "joints.png"))
    return files
