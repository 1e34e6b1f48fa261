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

:func:`plan_blade` returns a :class:`~planner.jobs.blade.BladePlan`; ``_output`` writes its files and
plots and gives the numbers the CLI prints. Units: mm, s, rad (degrees only
in file columns and plot labels that say so).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from planner import cbs, kernels, validate
from planner.config import BladeJob, CellConfig
from planner.errors import ConfigError, InfeasibleError
from planner.geometry import Curve, wrap_angle
from planner.jobs.blade._types import SEGMENTS, BladePlan
from planner.motion.kinematics import PlanarArm, UnreachableError
from planner.motion.path import MAX_POSES, ToolPath, discretize, smallest_chord_error
from planner.motion.timing import parametrize, path_spline
from planner.motion.trajectory import JointTrajectory
from planner.polyline import distance_to_polyline
from planner.progress import Progress
from planner.types import FloatArray

#: Default longest step between tool poses (mm); halved while the followed path deviates too much.
DEFAULT_MAX_STEP = 5.0
_REFINEMENTS = 5
#: The followed path is checked against the contour discretised to max_chord_error / this.
REFERENCE_FACTOR = 10.0
#: A sample counts as "at feed" in the report when its tool speed is within this fraction below it.
FEED_TOLERANCE = 1e-3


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


def _lead(
    start: FloatArray,
    direction: float,
    length: float,
    s0: float,
    max_step: float,
    heading: Callable[[FloatArray], FloatArray],
) -> ToolPath:
    """Poses on a straight segment of ``length`` from ``start`` along ``direction`` (chord error 0),
    with tool heading ``heading(distance from start)``."""
    n = max(1, math.ceil(length / max_step)) + 1
    d = np.linspace(0.0, length, n)
    return ToolPath(
        s=s0 + d,
        x=start[0] + d * math.cos(direction),
        y=start[1] + d * math.sin(direction),
        heading=heading(d),
        curvature=np.zeros(n),
        chord_bound=np.zeros(n - 1),
        max_chord_error=0.0,
    )


def _join(parts: list[ToolPath], eps: float) -> tuple[ToolPath, FloatArray]:
    """Concatenate consecutive tool paths (each starts where the previous ended)."""
    keep = [parts[0]] + [
        ToolPath(p.s[1:], p.x[1:], p.y[1:], p.heading[1:], p.curvature[1:], p.chord_bound, eps) for p in parts[1:]
    ]
    seg = np.concatenate([np.full(len(p.s), k) for k, p in enumerate(keep)])
    s, x, y, heading, curvature, chord_bound = (
        np.concatenate([getattr(p, name) for p in keep])
        for name in ("s", "x", "y", "heading", "curvature", "chord_bound")
    )
    return ToolPath(s, x, y, heading, curvature, chord_bound, max_chord_error=eps), seg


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
        parts.append(
            _lead(start, h0, job.lead_in, 0.0, max_step, lambda d: lead_heading(d - job.lead_in, h0, k0, job.lead_in))
        )
        segs.append(0)
    parts.append(
        ToolPath(on.s - on.s[0] + job.lead_in, on.x, on.y, on.heading, on.curvature, on.chord_bound, on.max_chord_error)
    )
    segs.append(1)
    if job.lead_out > 0:
        end = np.array([contour.x[-1], contour.y[-1]])
        parts.append(
            _lead(
                end,
                h1,
                job.lead_out,
                job.lead_in + on.length,
                max_step,
                lambda d: lead_heading(d, h1, k1, job.lead_out),
            )
        )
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


def _intended_heading(contour: Curve, job: BladeJob, s: FloatArray) -> FloatArray:
    """Heading of the intended tool path at tool arc length ``s``: :func:`lead_heading` on the
    leads, the contour's heading (interpolated between its dense samples) on the contour."""
    sigma = s - job.lead_in
    h = contour.at(np.clip(sigma, 0.0, contour.length) + contour.s[0])[2]
    before, after = sigma < 0, sigma > contour.length
    if np.any(before):
        h[before] = lead_heading(sigma[before], float(contour.heading[0]), float(contour.curvature[0]), job.lead_in)
    if np.any(after):
        h[after] = lead_heading(
            sigma[after] - contour.length, float(contour.heading[-1]), float(contour.curvature[-1]), job.lead_out
        )
    return h


def _followed_deviation(
    arm: PlanarArm,
    path: ToolPath,
    q: FloatArray,
    reference: FloatArray,
    heading_at: Callable[[FloatArray], FloatArray],
    per_interval: int = 8,
) -> tuple[float, float]:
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
        raise ConfigError(
            f'this is a {config.job_kind} cell; the blade planner needs job = "blade"', file=config.path, key="cell.job"
        )
    arm = PlanarArm.from_spec(config.arms[0])
    if arm.dof < 3:
        raise ConfigError(
            f"arm '{arm.name}' has {arm.dof} joints; keeping the blade tangent to the contour "
            "needs at least 3 (position and heading)",
            file=config.path,
            key="arm[0].joint",
        )
    return config.job, arm


def _ik(arm: PlanarArm, path: ToolPath, seg: FloatArray) -> FloatArray:
    try:
        return arm.ik_path(path.array)
    except UnreachableError as exc:
        i = exc.index if exc.index is not None else 0
        where = f"on the {SEGMENTS[int(seg[i])]} at arc length {path.s[i]:.2f} mm of the tool path"
        raise UnreachableError(
            f"{exc.detail}; the pose lies {where}", index=exc.index, pose=exc.pose, reason=exc.reason
        ) from None


def plan_blade(
    config: CellConfig,
    progress: Progress | None = None,
    *,
    max_step: float = DEFAULT_MAX_STEP,
    max_heading_error: float | None = None,
) -> BladePlan:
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
            raise ConfigError(
                f"{lead:g} mm is too long: with poses every {max_step:g} mm it would take more than {MAX_POSES} poses",
                file=config.path,
                key=f"job.{key}",
            )
    spec = config.arms[0]
    if max_heading_error is None:
        blade_length = config.blade.length if config.blade is not None else 100.0
        max_heading_error = job.max_chord_error / blade_length
    say = progress if progress is not None else (lambda stage, fraction: None)
    clock: dict[str, float] = {}
    t0 = time.perf_counter()
    say("contour (CBS)", 0.0)
    with kernels.compiling(say, kernels.CBS_MODULES):  # the first CBS solve
        contour = cbs.solve(np.array(job.points), start_heading=job.start_heading, end_heading=job.end_heading)
    clock["contour"] = time.perf_counter() - t0
    floor = REFERENCE_FACTOR * smallest_chord_error(contour)
    if job.max_chord_error < floor:
        raise ConfigError(
            f"{job.max_chord_error:g} mm is too small for this contour ({contour.length:.1f} mm "
            f"long): at least {floor:.3g} mm (the path check discretises the contour to a "
            f"{REFERENCE_FACTOR:g}th of it, within planner.motion.path's limits)",
            file=config.path,
            key="job.max_chord_error",
        )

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
                f"{math.degrees(max_heading_error):.3f} deg"
            )
        step /= 2.0
    t4 = time.perf_counter()
    say("time parametrisation", 0.5)
    traj = parametrize(
        q,
        spec.max_velocity,
        spec.max_acceleration,
        rate_hz=job.rate_hz,
        path_s=path.s,
        tool_speed=job.feed_speed,
        tool_speed_of=arm.tool_speed,
        joint_names=arm.joint_names,
        qmin=arm.lower,
        qmax=arm.upper,
    )
    clock["time_parametrisation"] = time.perf_counter() - t4
    clock["total"] = time.perf_counter() - t0
    say("done", 1.0)
    report = _report(config, contour, path, seg, traj, (deviation, heading_error, max_heading_error), step, clock, q)
    return BladePlan(
        config=config, arm=arm, contour=contour, poses=path, segment=seg, waypoints=q, trajectory=traj, report=report
    )


def _report(
    config: CellConfig,
    contour: Curve,
    path: ToolPath,
    seg: FloatArray,
    traj: JointTrajectory,
    errors: tuple[float, float, float],
    step: float,
    clock: dict[str, float],
    q: FloatArray,
) -> dict[str, Any]:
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
        "contour": {
            "length_mm": contour.length,
            "design_points": len(job.points),
            "max_abs_curvature_per_mm": float(np.max(np.abs(contour.curvature))),
            "bending_energy": float(info.get("bending_energy", np.nan)),
            "cbs_iterations": int(getattr(contour, "iterations", 0)),
        },
        "poses": {
            "count": len(path),
            "lead_in": int(np.sum(seg == 0)),
            "contour": int(np.sum(seg == 1)),
            "lead_out": int(np.sum(seg == 2)),
            "max_step_mm": step,
            "max_chord_bound_mm": float(np.max(path.chord_bound, initial=0.0)),
            "max_chord_error_mm": job.max_chord_error,
        },
        "followed_path": {
            "max_deviation_mm": deviation,
            "max_heading_error_deg": math.degrees(heading_error),
            "allowed_heading_error_deg": math.degrees(heading_tol),
            "elbow_branch": int(np.sign(q[0, 1])) if q.shape[1] > 1 else 0,
        },
        "feed": {
            "feed_speed_mm_s": job.feed_speed,
            "fraction_of_contour_samples_at_feed": float(np.mean(at_feed)) if at_feed.size else 0.0,
            "min_speed_on_contour_mm_s": float(np.min(speed[on])) if np.any(on) else 0.0,
            "max_tool_speed_mm_s": float(np.max(speed)),
        },
        "timing_s": clock,
    }
