"""Time parametrisation: planner.motion.timing.parametrize beside toppra on the same paths and limits.

Run: python benchmarks/bench_timing.py
For each path both libraries get the same not-a-knot cubic spline through the waypoints, the
same joint velocity and acceleration limits and 1000 grid points (toppra: TOPPRA with
``ParametrizeConstAccel``; ours also puts every waypoint on its grid). Timed: from the
waypoints to trajectory samples at 100 Hz (positions, velocities, accelerations; ours also
checks them against the limits). Prints a markdown table of median wall times and of the
trajectory durations, with their ratios (ours / toppra), and the largest ratio of joint
velocity or acceleration to its limit on toppra's trajectory (densely sampled; toppra
meets the limits only at its grid points, ours meets them at every output sample).
"""

from __future__ import annotations

import logging
import math
import statistics

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint
from benchtools import median_time  # run as a script, benchmarks/ is on sys.path

from planner.config import builtin_config_dir, load_config
from planner.geometry import Pose
from planner.jobs import blade
from planner.motion.kinematics import PlanarArm
from planner.motion.timing import parametrize

RATE_HZ = 100.0
GRIDPOINTS = 1000
VMAX = np.array([1.5, 1.5, 2.0])
AMAX = np.array([6.0, 6.0, 8.0])
ARM_V, ARM_A = np.radians([90.0, 90.0, 120.0]), np.radians([360.0, 360.0, 480.0])


def joint_distance(W: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])


def toppra_run(
    ss: np.ndarray, W: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> ta.interpolator.AbstractGeometricPath:
    """toppra from the waypoints to samples at RATE_HZ; returns its trajectory."""
    path = ta.SplineInterpolator(ss, W, bc_type="not-a-knot")
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
        constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])),
    ]
    inst = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(ss[0], ss[-1], GRIDPOINTS), parametrizer="ParametrizeConstAccel"
    )
    traj = inst.compute_trajectory()
    t = np.arange(0.0, traj.duration, 1.0 / RATE_HZ)
    traj(t), traj(t, 1), traj(t, 2)
    return traj


def peak_ratio(traj: ta.interpolator.AbstractGeometricPath, vmax: np.ndarray, amax: np.ndarray) -> float:
    """Largest |qd| / vmax or |qdd| / amax of a toppra trajectory on 100 000 samples."""
    t = np.linspace(0.0, traj.duration, 100_001)
    return float(max(np.max(np.abs(traj(t, 1)) / vmax), np.max(np.abs(traj(t, 2)) / amax)))


def cases() -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(name, path parameter, waypoints, vmax, amax) for every benchmarked path."""
    out = []
    for seed in (11, 12, 13):
        W = np.cumsum(np.random.default_rng(seed).normal(size=(8, 3)), axis=0)
        out.append((f"random walk, 8 waypoints (seed {seed})", joint_distance(W), W, VMAX, AMAX))
    W = np.cumsum(np.random.default_rng(7).normal(size=(60, 3)), axis=0)
    out.append(("random walk, 60 waypoints", joint_distance(W), W, VMAX, AMAX))
    arm = PlanarArm((180.0, 150.0, 50.0), Pose(0, -250, math.pi / 2), (-3.0,) * 3, (3.0,) * 3, ("a", "b", "c"))
    phi = np.linspace(0, math.pi / 2, 60)
    poses = np.column_stack([80 * np.cos(phi), 80 * np.sin(phi) - 40, phi + math.pi / 2])
    out.append(("3-link arm, quarter circle r=80 mm (s = tool arc length)", 80 * phi, arm.ik_path(poses), ARM_V, ARM_A))
    plan = blade.plan_blade(load_config(builtin_config_dir() / "blade_cell.toml"))
    spec = plan.config.arms[0]
    out.append(
        (
            f"blade_cell demo cut, {len(plan.waypoints)} poses (no feed cap)",
            plan.poses.s,
            plan.waypoints,
            spec.max_velocity,
            spec.max_acceleration,
        )
    )
    return out


def main() -> None:
    logging.getLogger("toppra").setLevel(logging.ERROR)
    print(
        "| path | wireplan [ms] | toppra [ms] | time ratio | wireplan T [s] | toppra T [s] | T ratio | "
        "toppra peak/limit |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    time_ratios, duration_ratios = [], []
    for name, ss, W, vmax, amax in cases():
        ours = parametrize(W, vmax, amax, rate_hz=RATE_HZ, path_s=ss, gridpoints=GRIDPOINTS)
        # ours ends on the first sample at or after the end of the path; compare the continuous ends
        T_ours = float(ours.info["duration_continuous"])
        ref = toppra_run(ss, W, vmax, amax)
        T_ref = float(ref.duration)
        t_ours = median_time(
            lambda: parametrize(W, vmax, amax, rate_hz=RATE_HZ, path_s=ss, gridpoints=GRIDPOINTS), repeat=7
        )
        t_ref = median_time(lambda: toppra_run(ss, W, vmax, amax), repeat=7)
        time_ratios.append(t_ours / t_ref)
        duration_ratios.append(T_ours / T_ref)
        print(
            f"| {name} | {1e3 * t_ours:.1f} | {1e3 * t_ref:.1f} | {t_ours / t_ref:.2f} | {T_ours:.4f} | "
            f"{T_ref:.4f} | {T_ours / T_ref:.4f} | {peak_ratio(ref, vmax, amax):.4f} |"
        )
    print(f"\nmedian runtime ratio (wireplan / toppra): {statistics.median(time_ratios):.2f}")
    print(
        f"median duration ratio (wireplan / toppra): {statistics.median(duration_ratios):.4f}; "
        f"worst {max(duration_ratios, key=lambda r: abs(r - 1)):.4f} (target: within 2 %)"
    )


if __name__ == "__main__":
    main()
