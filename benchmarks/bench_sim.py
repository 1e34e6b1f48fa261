"""The simulated cell: how fast MuJoCo runs it, and the wire's equilibrium two ways.

Run: python benchmarks/bench_sim.py
Prints markdown tables of median wall times:

1. the settled MuJoCo wire between two fixed clamps (sim.wire defaults: 40 edges, 0.5 ms steps)
   beside planner.gnb for the same shape, with the distance between the two results;
2. streaming the demo jobs to MujocoDriver as fast as possible: wall time, simulated time
   and the real-time factor.
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path

from benchtools import median_time

from drivers.base import stream
from drivers.mujoco import MujocoDriver
from planner import gnb
from planner.config import load_config
from planner.geometry import Pose
from planner.jobs.blade import plan_blade
from planner.jobs.wire import plan_wire
from planner.jobs.wire._evaluate import wire_distance
from sim import wire as sw
from sim.sample import SimSample

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    config = load_config(ROOT / "configs" / "wire_cell.toml")
    wire = config.wire
    d = math.radians
    cases = {
        "seed Task 1, L = 240": (Pose(0, 0, d(90)), Pose(150, 0, d(-90))),
        "demo goal, L = 240": (Pose(20, 30, d(60)), Pose(160, 60, d(-60))),
    }
    print("| equilibrium (240 mm music wire) | MuJoCo settle (ms) | steps | GNB solve (ms) | ratio | distance (mm) |")
    print("|---|---|---|---|---|---|")
    for name, (a, b) in cases.items():
        steps = [0]

        def settle() -> SimSample:
            model, data, h = sw.build_clamped_wire(wire, a, b)
            steps[0] = sw.settle(model, data)
            return SimSample(t=0.0, q=[], tools=(), wire=sw.wire_centreline(data, h).copy(), wire_s=h.mesh.s)

        def solve() -> gnb.GNBResult:
            return gnb.solve(a, b, length=wire.length, EI=wire.bending_stiffness)

        t_mj, t_gnb = median_time(settle), median_time(solve)
        dist = wire_distance(settle(), solve())
        print(f"| {name} | {1e3 * t_mj:.1f} | {steps[0]} | {1e3 * t_gnb:.2f} | {t_mj / t_gnb:.0f}x | {dist:.4f} |")

    print()
    print(
        "| stream to MujocoDriver (realtime=False) | open: build + settle (s) | stream wall (s) | simulated (s) "
        "| real-time factor of the stream |"
    )
    print("|---|---|---|---|---|")
    wplan = plan_wire(config)
    bconfig = load_config(ROOT / "configs" / "blade_cell.toml")
    bplan = plan_blade(bconfig)
    jobs = {
        "wire job (6 joints + 40-edge wire)": (config, wplan.trajectory, dict(initial_wire=wplan.steps[0].shape)),
        "blade job (3 joints)": (bconfig, bplan.trajectory, {}),
    }
    for name, (cfg, traj, extra) in jobs.items():
        opens, walls = [], []
        for _ in range(3):
            drv = MujocoDriver(cfg, initial_q=traj.q[0], record=False, **extra)
            t0 = time.perf_counter()
            drv.open()  # stream() finds it open
            t1 = time.perf_counter()
            stream(drv, traj, cfg.joints, realtime=False)
            opens.append(t1 - t0)
            walls.append(time.perf_counter() - t1)
        wall, sim_t = statistics.median(walls), len(traj.t) / traj.rate_hz
        print(f"| {name} | {statistics.median(opens):.2f} | {wall:.2f} | {sim_t:.2f} | {sim_t / wall:.1f}x |")


if __name__ == "__main__":
    main()
