"""``wireplan run``: plan a cell's job, stream it to the simulated cell or the servos, report.

The report folder holds the plan (trajectory CSV/JSON, shapes or contour, plots), the
stream log (``log.csv``: commanded and measured joint angles, rad, with timestamps and
jitter), a tracking plot and ``run.json`` (the summary returned by :func:`run`).

Drivers: ``"sim"`` streams to the MuJoCo model of the cell (:class:`drivers.mujoco.MujocoDriver`),
with the arms starting at the trajectory's first sample and, in a wire cell, the wire laid on
the planned first equilibrium; afterwards the simulated wire is compared with every planned
GNB shape, and the simulated tool tip with the planned cut path. ``"dynamixel"`` streams to
the servos on ``port`` (default: the config's), or to the built-in emulator with
``port="emulator"``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal, Sequence

import numpy as np

from drivers.base import Driver, StreamLog, stream
from planner import jobs
from planner.config import CellConfig, JointSpec
from planner.job_output import save_figure
from planner.timing import parametrize
from planner.trajectory import JointTrajectory
from planner.progress import Progress, as_callback

DriverName = Literal["sim", "dynamixel"]


def _make_driver(config: CellConfig, plan: Any, driver: str, port: str | None, realtime: bool) -> Driver:
    q0 = plan.trajectory.q[0]
    if driver == "sim":
        from drivers.mujoco import MujocoDriver

        wire = plan.steps[0].shape if config.job_kind == "wire" else None
        return MujocoDriver(config, realtime=realtime, initial_q=q0, initial_wire=wire)
    if driver == "dynamixel":
        from drivers.dynamixel import open_driver

        return open_driver(config, port, initial_q=q0)
    raise ValueError(f"unknown driver {driver!r}; expected 'sim' or 'dynamixel'")


#: Fraction of the joints' velocity and acceleration limits used to move to the job's start.
APPROACH_SCALE = 0.25
#: Joints farther than this (rad) from the job's first sample get an approach move first.
APPROACH_THRESHOLD = 1e-3


def with_approach(trajectory: JointTrajectory, q_now: np.ndarray, joints: Sequence[JointSpec]) -> JointTrajectory:
    """``trajectory`` preceded by a rest-to-rest move from ``q_now`` (rad, where the servos are)
    to its first sample at :data:`APPROACH_SCALE` of the joint limits; unchanged when already there."""
    q_now = np.asarray(q_now, dtype=float)
    if np.max(np.abs(q_now - trajectory.q[0])) <= APPROACH_THRESHOLD:
        return trajectory
    vmax = APPROACH_SCALE * np.array([j.max_velocity for j in joints])
    amax = APPROACH_SCALE * np.array([j.max_acceleration for j in joints])
    move = parametrize(np.vstack([q_now, trajectory.q[0]]), vmax, amax, rate_hz=trajectory.rate_hz,
                       joint_names=trajectory.joint_names)
    n = len(move)
    join = lambda a, b: np.vstack([a, b[1:]])  # noqa: E731 - the move ends at rest on the job's first sample
    return JointTrajectory(t=np.arange(n + len(trajectory) - 1) / trajectory.rate_hz, q=join(move.q, trajectory.q),
                           qd=join(move.qd, trajectory.qd), qdd=join(move.qdd, trajectory.qdd),
                           joint_names=trajectory.joint_names, rate_hz=trajectory.rate_hz,
                           info={**trajectory.info, "approach_samples": n - 1, "approach_s": (n - 1) / trajectory.rate_hz})


def _start_video(drv: Driver, video: str | Path | None, notes: list[str]) -> None:
    if video is None:
        return
    start = getattr(drv, "start_video", None)
    if start is None:
        notes.append(f"no video: the {getattr(drv, 'name', 'chosen')} driver does not render")
        return
    from sim.render import RenderUnavailable

    try:
        start(video)
    except RenderUnavailable as exc:
        notes.append(f"no video: {exc}")


def plot_sim_vs_plan(config: CellConfig, plan: Any, samples: Sequence[Any], errs: dict[str, np.ndarray],
                     path: str | Path) -> Path:
    """Simulated against planned geometry: wire shapes at a few steps (wire cell) or the tool
    point's track on the planned cut path (blade cell), and the errors ``errs``
    (:func:`sim.evaluate.errors`, mm) against time (s)."""
    from matplotlib.figure import Figure

    from sim import evaluate

    fig = Figure(figsize=(12, 5), layout="constrained")
    ax_xy, ax_e = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1]})
    if config.job_kind == "wire":
        steps = plan.steps
        picked = evaluate.nearest_samples(errs["time_s"], samples)
        for k in sorted({0, len(steps) // 2, len(steps) - 1}):
            ax_xy.plot(steps[k].shape.x, steps[k].shape.y, "-", color="tab:blue", lw=1.5,
                       label="planned GNB shape" if k == 0 else None)
            ax_xy.plot(picked[k].wire[:, 0], picked[k].wire[:, 1], "o", color="tab:red", ms=2.5,
                       label="simulated wire (MuJoCo flexcomp)" if k == 0 else None)
        ax_e.plot(errs["time_s"], errs["wire_shape_error_mm"], color="tab:red", label="wire vs planned shape")
        ax_e.plot(errs["time_s"], errs["wire_model_error_mm"], color="tab:gray",
                  label="wire vs GNB between the clamps reached (the wire model)")
        ax_xy.set_title("wire at start, middle and goal")
    else:
        tool = np.array([[sm.tools[0].x, sm.tools[0].y] for sm in samples])
        ax_xy.plot(plan.poses.x, plan.poses.y, "-", color="tab:blue", lw=1.5, label="planned tool path")
        ax_xy.plot(tool[:, 0], tool[:, 1], ".", color="tab:red", ms=1.5, label="simulated tool point")
        ax_e.plot(errs["time_s"], errs["tool_path_error_mm"], color="tab:red", label="tool point vs planned path")
        ax_xy.set_title("cut path")
    ax_xy.set_aspect("equal")
    ax_xy.set_xlabel("x [mm]")
    ax_xy.set_ylabel("y [mm]")
    ax_xy.legend(fontsize=8)
    ax_e.set_xlabel("time [s]")
    ax_e.set_ylabel("distance [mm]")
    ax_e.grid(alpha=0.3)
    ax_e.legend(fontsize=8)
    fig.suptitle(f"{config.name}: simulated against planned")
    return save_figure(fig, Path(path))


def plot_tracking(log: StreamLog, path: str | Path) -> Path:
    """Commanded and measured joint angles (deg) and their difference against time (s)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    ax_q, ax_e = fig.subplots(2, 1, sharex=True)
    for j, name in enumerate(log.joint_names):
        line, = ax_q.plot(log.t, np.degrees(log.commanded[:, j]), lw=1.2, label=f"{name} commanded")
        ax_q.plot(log.t, np.degrees(log.measured[:, j]), lw=0.8, ls="--", color=line.get_color())
        ax_e.plot(log.t, np.degrees(log.tracking_error[:, j]), lw=1.0, color=line.get_color(), label=name)
    ax_q.set_ylabel("joint angle (deg); dashed: measured")
    ax_q.legend(fontsize=7, ncol=3)
    ax_e.set_ylabel("commanded − measured (deg)")
    ax_e.set_xlabel("time (s)")
    ax_e.legend(fontsize=7, ncol=6)
    ax_q.set_title(f"streamed to {log.driver}: {log.cycles} cycles, {log.ended}")
    return save_figure(fig, Path(path))


def run(config: CellConfig, driver: DriverName = "sim", port: str | None = None, realtime: bool = False,
        out_dir: str | Path = "wireplan-run", video: str | Path | None = None,
        progress: bool | Progress = True) -> dict[str, Any]:
    """Plan ``config``'s job, stream it with ``driver``, write the report folder ``out_dir``.

    Returns the JSON-ready summary (also written to ``run.json``): ``plan`` (see
    :func:`planner.jobs.summary`), ``stream`` (cycles, durations in s, achieved rate in Hz,
    jitter p50/p99 in ms, max tracking error per joint in rad, how it ended), ``shape``
    (simulated vs planned geometry in mm, sim only), ``notes`` and ``files``.
    A stream that ends with an error still writes its log before the error is raised.
    """
    report = as_callback(progress)
    out = Path(out_dir)
    job_plan = jobs.plan(config, progress=report)
    files = jobs.write_plan(config, job_plan, out)
    plan_summary = jobs.summary(config, job_plan, files)

    notes: list[str] = []
    drv = _make_driver(config, job_plan, driver, port, realtime)
    _start_video(drv, video, notes)
    trajectory = job_plan.trajectory
    if driver == "dynamixel":
        drv.open()  # read where the servos are (torque still off); stream() reuses the open port
        try:
            trajectory = with_approach(trajectory, drv.read(), config.joints)
        except BaseException:
            drv.close()
            raise
        if "approach_s" in trajectory.info:
            notes.append(f"moved to the job's start first: {trajectory.info['approach_s']:.2f} s at "
                         f"{APPROACH_SCALE:g} of the joint limits")
    try:
        log = stream(drv, trajectory, config.joints, realtime=realtime,
                     progress=lambda k, n: report("streaming", k / n))
    except BaseException as exc:
        partial = getattr(exc, "stream_log", None)
        if partial is not None:
            partial.to_csv(out / "log.csv")
        raise
    files += [log.to_csv(out / "log.csv"), plot_tracking(log, out / "tracking.png")]
    samples = getattr(drv, "samples", None)  # recorded by simulated drivers only
    shape: dict[str, Any] = {}
    if samples:
        from sim import evaluate

        errs = evaluate.errors(job_plan, samples)
        shape = evaluate.summary(job_plan, samples, errs)
        files.append(plot_sim_vs_plan(config, job_plan, samples, errs, out / "sim_vs_plan.png"))
    video_path = getattr(drv, "video_path", None)
    if video_path is not None:
        files.append(Path(video_path))
    summary = {"plan": plan_summary, "driver": driver, "realtime": realtime, "stream": log.summary(), "shape": shape,
               "notes": notes, "files": [str(f) for f in files]}
    summary_path = out / "run.json"
    summary["files"].append(str(summary_path))
    summary_path.write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return summary


def format_summary(s: dict[str, Any]) -> str:
    """The human summary of :func:`run`: what was planned, how the stream went, the errors."""
    st = s["stream"]
    lines = [jobs.format_summary({**s["plan"], "files": []}), "",
             f"streamed to {st['driver']}: {st['cycles']} cycles, {st['duration_s']:.2f} s "
             f"({'simulated' if s.get('driver') == 'sim' else 'wall'} time), "
             f"{st['wall_time_s']:.2f} s wall, ended: {st['ended']}"]
    if st.get("jitter_p99_ms") is not None and st.get("achieved_rate_hz") and (s.get("realtime") or s.get("driver") != "sim"):
        lines.append(f"  achieved rate {st['achieved_rate_hz']:.1f} Hz, loop jitter p50 {st['jitter_p50_ms']:.3f} ms, "
                     f"p99 {st['jitter_p99_ms']:.3f} ms")
    errs = ", ".join(f"{k} {math.degrees(v):.3f}" for k, v in st["max_tracking_error_rad"].items())
    compensated = s["plan"].get("wire", {}).get("servo_compensation")
    lines.append(f"  max |commanded − measured| (deg{', includes the intended servo-load correction' if compensated else ''}): "
                 f"{errs}")
    shape = s.get("shape") or {}
    length = s["plan"].get("wire", {}).get("length_mm")
    if "wire_shape_error_max_mm" in shape:
        share = f" ({100.0 * shape['wire_shape_error_max_mm'] / length:.3f} % of the length)" if length else ""
        lines.append(f"  simulated wire vs planned GNB shapes: max {shape['wire_shape_error_max_mm']:.3f} mm{share}, "
                     f"median {shape['wire_shape_error_median_mm']:.3f} mm")
        lines.append(f"  of which the wire model (vs GNB between the clamp poses reached): max "
                     f"{shape['wire_model_error_max_mm']:.3f} mm; clamps off their planned positions by at most "
                     f"{shape['clamp_position_error_max_mm']:.3f} mm")
    if "tool_path_error_max_mm" in shape:
        lines.append(f"  simulated tool tip vs planned cut path: max {shape['tool_path_error_max_mm']:.3f} mm, "
                     f"median {shape['tool_path_error_median_mm']:.3f} mm; blade heading within "
                     f"{math.degrees(shape['tool_heading_error_max_rad']):.3f} deg of the tangent")
    lines += [f"  note: {n}" for n in s.get("notes", [])]
    folder = Path(s["files"][-1]).parent if s.get("files") else None
    if folder is not None:
        lines.append(f"report: {folder}/ ({len(s['files'])} files: plots, trajectory, log, run.json)")
    return "\n".join(lines)
