"""The wire job with 200 quasi-static equilibrium steps, beside scipy's BVP solver.

Run: python benchmarks/bench_wire.py
Target, as a ratio to the peer in the same run: the whole wire job (GNB continuation with
every check, joint path, time parametrisation) for 200 steps in at most half the time the
peer takes for the continuation alone - the same continuation with
``scipy.integrate.solve_bvp`` on the Kirchhoff equations (warm-started from the previous
step, tolerance 1e-8). Prints the median of the job and its stages, the per-step cost of the
GNB continuation and of the peer, and the largest shape difference between the two.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from benchtools import median_time  # run as a script, benchmarks/ is on sys.path
from scipy.integrate import solve_bvp

from planner import gnb
from planner.config import builtin_config_dir, load_config_text
from planner.geometry import Pose
from planner.jobs import wire

STEPS = 200
#: Target: the whole job in at most this fraction of solve_bvp's continuation of the same steps.
TARGET_RATIO = 0.5
REPEAT = 7


def bench_config():
    text = (builtin_config_dir() / "wire_cell.toml").read_text(encoding="utf-8")
    assert "steps = 120" in text
    return load_config_text(text.replace("steps = 120", f"steps = {STEPS}"), "wire_cell_200_steps.toml")


def poses(config) -> tuple[list[Pose], list[Pose]]:
    job = config.job
    u = np.linspace(0.0, 1.0, job.steps + 1)
    return wire.interpolate_poses(job.start[0], job.goal[0], u), wire.interpolate_poses(job.start[1], job.goal[1], u)


def gnb_continuation(config, left, right) -> list:
    spec = config.wire
    out, w = [], None
    for a, b in zip(left, right):
        w = gnb.solve(
            a, b, spec.length, EI=spec.bending_stiffness, guess=w, radius=spec.radius, yield_strain=spec.yield_strain
        )
        out.append(w)
    return out


def bvp_continuation(config, left, right, first) -> list:
    """The same steps with solve_bvp: y = (x, y, θ, m, nx, ny) in s ∈ [0, L], EI = 1."""
    L = config.wire.length
    s = np.linspace(0.0, L, 65)

    def rhs(_s, y):
        return np.vstack(
            [
                np.cos(y[2]),
                np.sin(y[2]),
                y[3],
                y[4] * np.sin(y[2]) - y[5] * np.cos(y[2]),
                np.zeros_like(y[0]),
                np.zeros_like(y[0]),
            ]
        )

    x, yy, th, _ = first.at(s)
    mu = np.interp(s, first.s, first.curvature)
    n0 = first.nodes[0, 4:6] / config.wire.bending_stiffness
    guess = np.vstack([x, yy, th, mu, np.full_like(s, n0[0]), np.full_like(s, n0[1])])
    out = []
    for a, b in zip(left, right):
        end_th = b.heading + 2 * math.pi * round((guess[2, -1] - b.heading) / (2 * math.pi))

        def bc(ya, yb, a=a, b=b, end_th=end_th):
            return np.array([ya[0] - a.x, ya[1] - a.y, ya[2] - a.heading, yb[0] - b.x, yb[1] - b.y, yb[2] - end_th])

        sol = solve_bvp(rhs, bc, s, guess, tol=1e-8, max_nodes=5000)
        if sol.status != 0:
            raise RuntimeError(f"solve_bvp failed: {sol.message}")
        s, guess = sol.x, sol.y
        out.append(sol)
    return out


def main() -> None:
    config = bench_config()
    left, right = poses(config)
    plan = wire.plan_wire(config)
    totals, stages = [], []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        plan = wire.plan_wire(config)
        totals.append(time.perf_counter() - t0)
        stages.append(plan.info["timing_s"])
    total = statistics.median(totals)
    facts = wire.summary(plan)["wire"]
    print(
        f"wire job: {STEPS} steps, {plan.method}; trajectory {plan.trajectory.duration:.2f} s, "
        f"{len(plan.trajectory)} samples; max strain {facts['max_strain']:.4g} (yield {facts['yield_strain']:g}), "
        f"min stability margin {facts['min_stability_margin']:.3g}"
    )
    print("\n| stage | median [ms] |")
    print("|---|---:|")
    for key in stages[0]:
        print(f"| {key} | {1e3 * statistics.median(s[key] for s in stages):.1f} |")

    ours = median_time(lambda: gnb_continuation(config, left, right), repeat=5)
    shapes = gnb_continuation(config, left, right)
    t0 = time.perf_counter()
    peer = bvp_continuation(config, left, right, shapes[0])
    theirs = time.perf_counter() - t0
    gap = 0.0
    for w, sol in zip(shapes, peer):
        x, y, _, _ = w.at(sol.x)
        gap = max(gap, float(np.max(np.hypot(x - sol.y[0], y - sol.y[1]))))
    n = len(left)
    cold = median_time(lambda: gnb.solve(left[n // 2], right[n // 2], config.wire.length), repeat=9)
    print(f"\n| continuation of {n} equilibria | total [ms] | per step [ms] |")
    print("|---|---:|---:|")
    print(f"| GNB (warm start, stability + strain) | {1e3 * ours:.1f} | {1e3 * ours / n:.2f} |")
    print(f"| scipy solve_bvp (warm start, tol 1e-8) | {1e3 * theirs:.1f} | {1e3 * theirs / n:.2f} |")
    print(
        f"\nratio scipy / GNB: {theirs / ours:.1f}; largest shape difference {gap:.2e} mm; "
        f"one cold GNB solve {1e3 * cold:.2f} ms"
    )
    ratio = total / theirs
    print(
        f"\nplan_wire, {STEPS} equilibrium steps: median {1e3 * total:.1f} ms over {REPEAT} runs = {ratio:.3f} x "
        f"solve_bvp's continuation; target <= {TARGET_RATIO:g} x: {'met' if ratio <= TARGET_RATIO else 'MISSED'}"
    )


if __name__ == "__main__":
    main()
