"""``wireplan run``: plan a cell's job, stream it to the simulated cell or the servos, report.

The report folder holds the plan (trajectory CSV/JSON, shapes or contour, plots), the
stream log (``log.csv``: commanded and measured joint angles, rad, with timestamps and
jitter), a tracking plot and ``run.json`` (the summary returned by :func:`run`).

Drivers: ``"sim"`` streams to the MuJoCo model of the cell (:class:`drivers.mujoco.MujocoDriver`),
with the arms starting at the trajectory's first sample and, in a wire cell, the wire laid on
the planned first equilibrium; afterwards the simulated wire is compared with every planned
GNB shape, and the simulated tool tip with the planned cut path. ``"dynamixel"`` streams to
the servos on ``port`` (default: the config's), or to the built-in emulator with
``port="emulator"`` (its servos waiting at the job's start).

Order of work, so that whatever can be refused is refused before anything is planned,
written or sent: the options (:func:`check_options`) and every output path
(:mod:`planner.outputs`) → on servos, open the bus and ping every servo
(:meth:`drivers.dynamixel.DynamixelDriver.connect`, nothing written) → plan → on servos,
read where they are and prepend the move to the job's start (:func:`with_approach`) →
check every command against the limits and the calibration (:func:`drivers.base.stream`)
→ stream. The report folder is written whole (:func:`planner.outputs.staged_dir`): a
failure before streaming leaves no folder; a stream that fails leaves a complete folder
whose ``run.json`` says ``ended: "error: ..."`` and gives the ``error``, then the error is
raised.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from drivers import emulator as servo_emulator
from drivers.base import Driver, StreamLog, stream
from drivers.dynamixel import DynamixelDriver
from planner import jobs
from planner.config import CellConfig, JointSpec
from planner.errors import OutputError, WireplanError
from planner.motion.timing import parametrize
from planner.motion.trajectory import JointTrajectory
from planner.outputs import Staging, check_output_dir, check_output_file, staged_dir
from planner.plots import save_figure
from planner.progress import Progress, as_callback

DriverName = Literal["sim", "dynamixel"]
DRIVERS = ("sim", "dynamixel")


class OptionError(WireplanError, ValueError):
    """An unknown driver, or an option that does not apply to the chosen driver."""


def check_options(
    driver: str, port: str | None = None, realtime: bool = False, video: str | Path | None = None
) -> None:
    """Refuse an unknown ``driver`` and the options it does not use: ``port`` (the simulated
    cell has no bus), ``realtime`` and ``video`` (servos always run in real time and are not
    rendered). Raises :class:`OptionError`."""
    if driver not in DRIVERS:
        raise OptionError(f"unknown driver {driver!r}; expected 'sim' or 'dynamixel'")
    if driver == "sim" and port is not None:
        raise OptionError(f"--port {port} applies to --driver dynamixel only; the simulated cell has no bus")
    if driver == "dynamixel" and realtime:
        raise OptionError("--realtime applies to --driver sim only; servos are always streamed in real time")
    if driver == "dynamixel" and video is not None:
        raise OptionError("--video applies to --driver sim only; the servos are not rendered")


def _check_video(video: Path, out: Path) -> Path:
    """The video file ``video``, refused now (OutputError) if its format is unknown or it
    cannot be written; inside the report folder ``out`` it is written with the folder."""
    from sim.render import VIDEO_SUFFIXES

    if video.suffix.lower() not in VIDEO_SUFFIXES:
        raise OutputError(f"cannot write the video {str(video)!r}: its name must end in {' or '.join(VIDEO_SUFFIXES)}")
    return video if _relative_to(video, out) is not None else check_output_file(video)


def _relative_to(path: Path, folder: Path) -> Path | None:
    """``path`` relative to ``folder`` when it lies inside it, else None."""
    try:
        return path.resolve().relative_to(folder.resolve())
    except ValueError:
        return None


#: The ``port`` that starts the built-in servo emulator instead of opening a serial port.
EMULATOR_PORT = "emulator"
#: Reply allowance (ms per packet) on the emulated bus. The emulator answers from a thread of
#: this process, so a reply waits until the scheduler runs that thread: on a loaded machine
#: (2 cores, other jobs) that took over 200 ms in a row, which the allowance of a serial port
#: (:func:`drivers.dynamixel.port_latency_ms`: 22 ms on a pseudo-terminal) counts as three
#: failed cycles. The emulator never loses a reply, so the wait costs nothing but a late cycle.
EMULATOR_TIMEOUT_MS = 250.0


@dataclass
class _ServoBus:
    """The Dynamixel driver of a run, and the built-in emulator it talks to, if any."""

    driver: DynamixelDriver
    emulator: servo_emulator.ServoEmulator | None = None

    def close(self) -> None:
        """Close the driver, then stop the emulator (both idempotent)."""
        try:
            self.driver.close()
        finally:
            if self.emulator is not None:
                self.emulator.close()


def _connect(config: CellConfig, port: str | None) -> _ServoBus:
    """The Dynamixel driver of ``config`` on ``port``, connected: the port is open and every
    configured servo answered a ping with its model (DriverError otherwise); nothing written.
    ``port`` :data:`EMULATOR_PORT` starts the built-in emulator of the config's servos
    (:func:`drivers.emulator.emulator_for`) and connects to it, waiting up to
    :data:`EMULATOR_TIMEOUT_MS` for each reply."""
    emu = servo_emulator.emulator_for(config).start() if port == EMULATOR_PORT else None
    try:
        name = "dynamixel" if emu is None else "dynamixel (emulator)"
        driver = DynamixelDriver.from_config(
            config,
            port if emu is None else emu.port,
            name=name,
            timeout_ms=None if emu is None else EMULATOR_TIMEOUT_MS,  # None: the port's own allowance
        )
        bus = _ServoBus(driver, emu)
    except BaseException:
        if emu is not None:
            emu.close()
        raise
    try:
        bus.driver.connect()
    except BaseException:
        bus.close()
        raise
    return bus


def _sim_driver(config: CellConfig, plan: Any, realtime: bool) -> Driver:
    from drivers.mujoco import MujocoDriver

    return MujocoDriver(
        config,
        realtime=realtime,
        initial_q=plan.trajectory.q[0],
        initial_wire=jobs.job_for(config).simulated_wire(plan),
    )


def _to_the_start(
    bus: _ServoBus, trajectory: JointTrajectory, joints: Sequence[JointSpec], notes: list[str]
) -> JointTrajectory:
    """``trajectory`` preceded by the move from where the servos are to its start."""
    drv = bus.driver
    if bus.emulator is not None:  # the built-in emulator's servos wait at the job's start
        for servo_id, tick in zip(drv.ids, drv.cal.to_ticks(trajectory.q[0])):
            bus.emulator.set_position(servo_id, tick)
    moved = with_approach(trajectory, drv.read(), joints)
    if "approach_s" in moved.info:
        notes.append(
            f"moved to the job's start first: {moved.info['approach_s']:.2f} s at "
            f"{APPROACH_SCALE:g} of the joint limits"
        )
    return moved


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
    move = parametrize(
        np.vstack([q_now, trajectory.q[0]]), vmax, amax, rate_hz=trajectory.rate_hz, joint_names=trajectory.joint_names
    )
    n = len(move)
    join = lambda a, b: np.vstack([a, b[1:]])  # noqa: E731 - the move ends at rest on the job's first sample
    return JointTrajectory(
        t=np.arange(n + len(trajectory) - 1) / trajectory.rate_hz,
        q=join(move.q, trajectory.q),
        qd=join(move.qd, trajectory.qd),
        qdd=join(move.qdd, trajectory.qdd),
        joint_names=trajectory.joint_names,
        rate_hz=trajectory.rate_hz,
        info={**trajectory.info, "approach_samples": n - 1, "approach_s": (n - 1) / trajectory.rate_hz},
    )


def _start_video(drv: Any, video: Path, notes: list[str]) -> None:
    """Record the simulated run to ``video``; without an OpenGL context say so and go on."""
    from sim.render import RenderUnavailable

    try:
        drv.start_video(video)
    except RenderUnavailable as exc:
        notes.append(f"no video: {exc}")


def plot_sim_vs_plan(
    config: CellConfig, plan: Any, samples: Sequence[Any], errs: dict[str, np.ndarray], path: str | Path
) -> Path:
    """Simulated against planned geometry (what the job draws: wire shapes at a few steps, or
    the tool point's track on the planned cut path) and the errors ``errs`` (the job's
    :meth:`~planner.jobs.Job.errors`, mm) against time (s)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 5), layout="constrained")
    ax_xy, ax_e = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1]})
    jobs.job_for(config).plot_evaluation(plan, samples, errs, ax_xy, ax_e)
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
        (line,) = ax_q.plot(log.t, np.degrees(log.commanded[:, j]), lw=1.2, label=f"{name} commanded")
        ax_q.plot(log.t, np.degrees(log.measured[:, j]), lw=0.8, ls="--", color=line.get_color())
        ax_e.plot(log.t, np.degrees(log.tracking_error[:, j]), lw=1.0, color=line.get_color(), label=name)
    ax_q.set_ylabel("joint angle (deg); dashed: measured")
    ax_q.legend(fontsize=7, ncol=3)
    ax_e.set_ylabel("commanded − measured (deg)")
    ax_e.set_xlabel("time (s)")
    ax_e.legend(fontsize=7, ncol=6)
    ax_q.set_title(f"streamed to {log.driver}: {log.cycles} cycles, {log.ended}")
    return save_figure(fig, Path(path))


def run(
    config: CellConfig,
    driver: DriverName = "sim",
    port: str | None = None,
    realtime: bool = False,
    out_dir: str | Path = "wireplan-run",
    video: str | Path | None = None,
    progress: bool | Progress = True,
) -> dict[str, Any]:
    """Plan ``config``'s job, stream it with ``driver``, write the report folder ``out_dir``
    (in the order of the module docstring).

    Returns the JSON-ready summary (also written to ``run.json``): ``plan`` (see
    :func:`planner.jobs.summary`), ``stream`` (cycles, durations in s, achieved rate in Hz,
    jitter p50/p99 in ms, max tracking error per joint in rad, how it ended), ``shape``
    (simulated vs planned geometry in mm, sim only, for a completed stream), ``notes`` and
    ``files``. Raises :class:`OptionError`, :class:`~planner.errors.OutputError` or
    :class:`~drivers.DriverError` before planning; a stream that fails raises its error
    after the report (with ``error``) is written.
    """
    check_options(driver, port, realtime, video)
    out = check_output_dir(out_dir)
    video_path = None if video is None else _check_video(Path(video), out)
    report = as_callback(progress)
    bus = _connect(config, port) if driver == "dynamixel" else None
    try:
        job_plan = jobs.plan(config, progress=report)
        with staged_dir(out) as stage:
            summary, failure = _stream_and_report(config, job_plan, bus, driver, realtime, video_path, stage, report)
    finally:
        if bus is not None:
            bus.close()  # idempotent; nothing is written by a driver that was only connected
    if failure is not None:
        raise failure
    return summary


def _stream_and_report(
    config: CellConfig,
    job_plan: Any,
    bus: _ServoBus | None,
    driver: str,
    realtime: bool,
    video: Path | None,
    stage: Staging,
    report: Progress,
) -> tuple[dict[str, Any], Exception | None]:
    """Write the plan into ``stage``, stream, write the log, plots and ``run.json``; returns
    the summary and the stream's failure (None when it ran to its end or was interrupted)."""
    files = jobs.write_plan(config, job_plan, stage)  # joins the stage: final paths, also in summary.json
    plan_summary = jobs.summary(config, job_plan, files)
    notes: list[str] = []
    trajectory = job_plan.trajectory
    drv: Driver
    if bus is not None:
        drv = bus.driver
        trajectory = _to_the_start(bus, trajectory, config.joints, notes)
    else:
        drv = _sim_driver(config, job_plan, realtime)
        if video is not None:
            inside = _relative_to(video, stage.target)
            _start_video(drv, video if inside is None else stage.path / inside, notes)
    failure: Exception | None = None
    try:
        log = stream(drv, trajectory, config.joints, realtime=realtime, progress=report)
    except Exception as exc:
        partial = getattr(exc, "stream_log", None)
        if partial is None:  # refused before anything was sent: no report
            raise
        log, failure = partial, exc
    files += [
        stage.final(log.to_csv(stage.path / "log.csv")),
        stage.final(plot_tracking(log, stage.path / "tracking.png")),
    ]
    samples = getattr(drv, "samples", None)  # recorded by simulated drivers only
    shape: dict[str, Any] = {}
    if samples and log.ended == "completed":
        job = jobs.job_for(config)
        errs = job.errors(job_plan, samples)
        shape = job.evaluation(job_plan, samples, errs)
        files += job.write_evaluation(job_plan, samples, stage)
        files.append(stage.final(plot_sim_vs_plan(config, job_plan, samples, errs, stage.path / "sim_vs_plan.png")))
    elif samples:
        notes.append(f"no comparison with the plan: the stream ended early ({log.ended})")
    video_path = getattr(drv, "video_path", None)
    if video_path is not None:
        inside = _relative_to(Path(video_path), stage.path)
        files.append(Path(video_path) if inside is None else stage.target / inside)
    summary: dict[str, Any] = {
        "plan": plan_summary,
        "driver": driver,
        "realtime": realtime,
        "stream": log.summary(),
        "shape": shape,
        "notes": notes,
        "files": [str(f) for f in files],
    }
    if failure is not None:
        summary["error"] = str(failure)
    summary_path = stage.path / "run.json"
    summary["files"].append(str(stage.final(summary_path)))
    summary_path.write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return summary, failure


def format_summary(s: dict[str, Any]) -> str:
    """The human summary of :func:`run`: what was planned, how the stream went, the errors."""
    st = s["stream"]
    lines = [
        jobs.format_summary({**s["plan"], "files": []}),
        "",
        f"streamed to {st['driver']}: {st['cycles']} cycles, {st['duration_s']:.2f} s "
        f"({'simulated' if s.get('driver') == 'sim' else 'wall'} time), "
        f"{st['wall_time_s']:.2f} s wall, ended: {st['ended']}",
    ]
    if (
        st.get("jitter_p99_ms") is not None
        and st.get("achieved_rate_hz")
        and (s.get("realtime") or s.get("driver") != "sim")
    ):
        lines.append(
            f"  achieved rate {st['achieved_rate_hz']:.1f} Hz, loop jitter p50 {st['jitter_p50_ms']:.3f} ms, "
            f"p99 {st['jitter_p99_ms']:.3f} ms"
        )
    errs = ", ".join(f"{k} {math.degrees(v):.3f}" for k, v in st["max_tracking_error_rad"].items())
    compensated = s["plan"].get(s["plan"]["job"], {}).get("servo_compensation")
    lines.append(
        f"  max |commanded − measured| (deg{', includes the intended servo-load correction' if compensated else ''}): "
        f"{errs}"
    )
    shape = s.get("shape") or {}
    if shape:
        lines += jobs.job_of_kind(s["plan"]["job"]).format_evaluation(shape, s["plan"])
    lines += [f"  note: {n}" for n in s.get("notes", [])]
    folder = Path(s["files"][-1]).parent if s.get("files") else None
    if folder is not None:
        lines.append(f"report: {folder}/ ({len(s['files'])} files: plots, trajectory, log, run.json)")
    return "\n".join(lines)
