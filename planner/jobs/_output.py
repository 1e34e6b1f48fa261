"""Pieces every job's output shares: CSV tables, per-joint peaks against the limits, and the
joint-trajectory figure. Used by :mod:`planner.jobs.blade` and :mod:`planner.jobs.wire._output`.

Units: rad, rad/s, rad/s² in the data; degrees on the figure's axes (the labels say so).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from planner.config import CellConfig
from planner.geometry import Curve
from planner.motion.limits import Limits, joint_limits
from planner.motion.trajectory import JointTrajectory
from planner.outputs import writing
from planner.plots import save_figure  # the job figures are saved as every figure is (re-exported)
from planner.types import FloatArray

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def write_csv(path: Path, header: Sequence[str], data: FloatArray) -> Path:
    """A numeric table with a one-line header, 10 significant digits; returns ``path``
    (:class:`~planner.errors.OutputError` if it cannot be written)."""
    with writing(path):
        np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return path


def shape_rows(keyed: Sequence[tuple[Sequence[float], Curve]]) -> FloatArray:
    """Rows (keys…, s, x, y, heading, curvature) of every sample of every keyed curve: a table of
    shapes, one block of rows per curve, its keys (e.g. step and time) repeated on each row."""
    return np.vstack(
        [
            np.column_stack(
                [np.tile(np.asarray(keys, dtype=float), (len(c.s), 1)), c.s, c.x, c.y, c.heading, c.curvature]
            )
            for keys, c in keyed
        ]
    )


def trajectory_limits(traj: JointTrajectory, config: CellConfig) -> Limits:
    """The limits of ``config``'s joints for the columns of ``traj`` (rad, rad/s, rad/s²)."""
    return joint_limits(traj.joint_names, config.joints, traj.rate_hz)


def joint_peaks(traj: JointTrajectory, limits: Limits) -> list[dict[str, Any]]:
    """Per joint: peak |velocity| and |acceleration| and the position range, beside the limits
    (rad, rad/s, rad/s²); the entries of the ``joints`` list of a job summary."""
    lower, upper, vmax, amax = limits.lower, limits.upper, limits.max_velocity, limits.max_acceleration
    peak_v, peak_a = np.max(np.abs(traj.qd), axis=0), np.max(np.abs(traj.qdd), axis=0)
    lo, hi = np.min(traj.q, axis=0), np.max(traj.q, axis=0)
    return [
        {
            "name": name,
            "peak_velocity_rad_s": float(peak_v[j]),
            "max_velocity_rad_s": float(vmax[j]),
            "peak_acceleration_rad_s2": float(peak_a[j]),
            "max_acceleration_rad_s2": float(amax[j]),
            "min_position_rad": float(lo[j]),
            "max_position_rad": float(hi[j]),
            "lower_limit_rad": float(lower[j]),
            "upper_limit_rad": float(upper[j]),
        }
        for j, name in enumerate(traj.joint_names)
    ]


def plot_joints(
    traj: JointTrajectory, limits: Limits, path: Path, title: str = "joint trajectory (dashed: limits)"
) -> Path:
    """Positions, velocities, accelerations (degrees) of every joint against time, with the
    ``limits`` = (lower, upper, max velocity, max acceleration) in rad, rad/s, rad/s² dashed."""
    lower, upper, vmax, amax = (
        np.degrees(a) for a in (limits.lower, limits.upper, limits.max_velocity, limits.max_acceleration)
    )
    fig = Figure(figsize=(10, 9), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    rows = (
        (traj.q, "position [deg]", lower, upper),
        (traj.qd, "velocity [deg/s]", -vmax, vmax),
        (traj.qdd, "acceleration [deg/s²]", -amax, amax),
    )
    for ax, (values, label, low, high) in zip(axes, rows):
        for j, name in enumerate(traj.joint_names):
            col = COLORS[j % len(COLORS)]
            ax.plot(traj.t, np.degrees(values[:, j]), color=col, lw=1.2, label=name)
            ax.hlines([low[j], high[j]], traj.t[0], traj.t[-1], colors=col, linestyles="--", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(6, traj.dof))
    axes[0].set_title(title)
    axes[-1].set_xlabel("time [s]")
    return save_figure(fig, path)


def joint_lines(joints: Sequence[dict[str, Any]]) -> list[str]:
    """The joint table of a job summary: peaks against the limits (deg/s, deg/s²)."""
    lines = [f"  {'joint':<16}{'peak vel':>10}{'limit':>8}{'peak acc':>11}{'limit':>8}   (deg/s, deg/s²)"]
    for j in joints:
        v, vmax = math.degrees(j["peak_velocity_rad_s"]), math.degrees(j["max_velocity_rad_s"])
        a, amax = math.degrees(j["peak_acceleration_rad_s2"]), math.degrees(j["max_acceleration_rad_s2"])
        lines.append(f"  {j['name']:<16}{v:10.1f}{vmax:8.1f}{a:11.1f}{amax:8.1f}")
    return lines
