"""The blade job on a 2 m cut: planning time at 0.1 mm chord error (target: <= 20 x toppra's time
parametrisation of the same joint path, in the same run).

Run: python benchmarks/bench_blade.py
The demo cell's arm cannot reach a 2 m contour, so the script builds the same cell with a
longer arm (links 1000, 850, 100 mm, base 1100 mm below the cut) and an S-shaped contour: the
CBS through 9 design points on one period of a sine, x in [-700, 700] mm, scaled so that the
contour is 2 m long. Prints the median wall time of :func:`planner.jobs.blade.plan_blade` (contour,
poses, inverse kinematics, path check, time parametrisation) and of each stage, and beside it
toppra (ParametrizeConstAccel, 1000 gridpoints, joint limits only: it has no tool-speed cap)
timing the same joint path: the peer of the last stage, and the yardstick of the target.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import statistics
import time

import numpy as np
from bench_timing import toppra_run  # run as a script, benchmarks/ is on sys.path
from scipy.optimize import brentq

from planner import cbs
from planner.config import CellConfig, builtin_config_dir, load_config
from planner.geometry import Pose
from planner.jobs import blade

#: Target: the whole job in at most this many times toppra's parametrisation of its joint path.
TARGET_RATIO = 20.0
CONTOUR_MM = 2000.0
REPEAT = 7
HEADING = 0.5  # rad, the contour's heading at both ends


def design_points(amplitude: float) -> np.ndarray:
    x = np.linspace(-700.0, 700.0, 9)
    return np.column_stack([x, amplitude * np.sin(x / 700.0 * math.pi)])


def contour_length(amplitude: float) -> float:
    return cbs.solve(design_points(amplitude), start_heading=HEADING, end_heading=HEADING).length


def bench_config() -> CellConfig:
    """blade_cell.toml with a longer arm and a 2 m contour (0.1 mm chord error as in the demo)."""
    base = load_config(builtin_config_dir() / "blade_cell.toml")
    amplitude = brentq(lambda a: contour_length(a) - CONTOUR_MM, 100.0, 400.0, xtol=1e-6)
    arm = dataclasses.replace(base.arms[0], base=Pose(0.0, -1100.0, math.pi / 2), links=(1000.0, 850.0, 100.0))
    job = dataclasses.replace(
        base.job,
        points=tuple(map(tuple, design_points(amplitude).tolist())),
        start_heading=HEADING,
        end_heading=HEADING,
        max_chord_error=0.1,
    )
    return dataclasses.replace(base, name="bench_2m_cut", arms=(arm,), job=job)


def toppra_seconds(plan: blade.BladePlan) -> float:
    spec = plan.config.arms[0]
    # toppra reports this path "not controllable" when parameterised in mm (ṡ² up to ~1e6 is
    # badly conditioned for its LPs); on s / length in [0, 1] it solves it.
    t0 = time.perf_counter()
    toppra_run(plan.poses.s / plan.poses.s[-1], plan.waypoints, spec.max_velocity, spec.max_acceleration)
    return time.perf_counter() - t0


def main() -> None:
    logging.getLogger("toppra").setLevel(logging.ERROR)
    config = bench_config()
    plan = blade.plan_blade(config)
    totals, stages, peers = [], [], []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        plan = blade.plan_blade(config)
        totals.append(time.perf_counter() - t0)
        stages.append(plan.report["timing_s"])
        peers.append(toppra_seconds(plan))
    rep = plan.report
    print(
        f"contour {rep['contour']['length_mm']:.1f} mm, {rep['poses']['count']} tool poses, chord bound "
        f"{rep['poses']['max_chord_bound_mm']:.4f} mm (allowed {rep['poses']['max_chord_error_mm']} mm), followed "
        f"within {rep['followed_path']['max_deviation_mm']:.4f} mm; trajectory {plan.trajectory.duration:.2f} s, "
        f"{len(plan.trajectory)} samples at {plan.trajectory.rate_hz:g} Hz, feed {rep['feed']['feed_speed_mm_s']} mm/s"
    )
    print("\n| stage | median [ms] |")
    print("|---|---:|")
    for key in stages[0]:
        print(f"| {key} | {1e3 * statistics.median(s[key] for s in stages):.1f} |")
    total = statistics.median(totals)
    peer = statistics.median(peers)
    print(
        f"\nplan_blade, 2 m contour at 0.1 mm: median {1e3 * total:.1f} ms over {REPEAT} runs = "
        f"{total / peer:.2f} x toppra's {1e3 * peer:.1f} ms; target <= {TARGET_RATIO:g} x: "
        f"{'met' if total / peer <= TARGET_RATIO else 'MISSED'}"
    )
    time_stage = statistics.median(s["time_parametrisation"] for s in stages)
    print(
        f"time parametrisation {1e3 * time_stage:.1f} ms (with feed cap, sampled checks) vs toppra "
        f"{1e3 * peer:.1f} ms (joint limits only) on the same joint path: ratio {time_stage / peer:.2f}"
    )


if __name__ == "__main__":
    main()
