"""Hot blade, per-station fit: wireplan's fit beside a plain least squares over solve_bvp elasticas.

Run: python benchmarks/bench_hotblade.py
Two feeds of 11 stations, 1 mm apart, across a 200 x 120 mm footprint: a cuttable design (GNB
shapes of a 380 mm blade between end poses that vary smoothly along the feed, the part inside
the footprint as the target: tests/hotblade_designs.py) and an elliptical dome (arcs of ellipses
whose height grows 1 mm per station, which no elastica reaches; a 290 mm blade). wireplan:
:func:`planner.jobs.hotblade._fit.fit_stations` (each station warm from the previous ones), timed
per station through its progress callback, median over the warm stations of 5 sweeps. The peer
(tests/hotblade_peer.py: least squares over the end poses, each residual a solve_bvp elastica at
tol 1e-7 warm from the last one, finite-difference Jacobian) on the same stations, warm from its
previous station along the same secant; one sweep. Both minimise the same objective (101 target
samples and the centring of the target on the blade); the deviation of each is measured at 1001
target points. Prints the median per-station times, their ratio and the deviations.
Target: the peer takes at least 20 x wireplan's time per station, at the same deviation.

Then the whole plan of the shipped example (configs/hotblade_cell.toml: 201 stations 1 mm apart,
the cut between them, every held blade in space (the lateral-torsional check), the deviation of the
predicted cut surface from the design, the joint path and its time parametrisation),
:func:`planner.jobs.hotblade._plan.plan_hotblade`: wall time, median of PLAN_RUNS runs after a
warm-up (which loads the compiled kernels), with the median of each stage (the plan's
``info["timing_s"]``). Target: at most 3 s.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

from planner import gnb
from planner.config import load_config
from planner.geometry import Curve
from planner.jobs.hotblade._fit import Footprint, fit_stations
from planner.jobs.hotblade._plan import plan_hotblade

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import hotblade_peer as peer  # noqa: E402
from hotblade_designs import design_poses, ellipse, inside_part  # noqa: E402

#: Target: the peer's median time per station over wireplan's, at least this.
TARGET_RATIO = 20.0
FOOTPRINT = Footprint(0.0, 0.0, 200.0, 120.0)
FEEDS = np.arange(0.0, 11.0, 1.0)
SWEEPS = 5
SAMPLES = 101
DENSE = 1001
#: The shipped example and the target of its whole plan (s, median wall time).
SHIPPED = Path(__file__).resolve().parent.parent / "configs" / "hotblade_cell.toml"
PLAN_TARGET_S = 3.0
PLAN_RUNS = 5


def cuttable(length: float) -> list[Curve]:
    shapes, prev = [], None
    for f in FEEDS:
        prev = gnb.solve(*design_poses(f), length, guess=prev)
        shapes.append(inside_part(prev, FOOTPRINT))
    return shapes


def dome() -> list[Curve]:
    return [ellipse(axes=(120.0, 50.0 + f)) for f in FEEDS]


def ours(targets: list[Curve], length: float) -> tuple[list[float], list[float], float]:
    """Warm per-station times (s) of all sweeps, the deviations (mm) and the cold station's time."""
    times: list[float] = []
    cold = []
    for _ in range(SWEEPS):
        stamps = [time.perf_counter()]
        fits = fit_stations(
            targets, length, FOOTPRINT, feeds=FEEDS, progress=lambda _s, _f: stamps.append(time.perf_counter())
        )
        steps = np.diff(stamps)
        cold.append(steps[0])
        times.extend(steps[1:])
    return times, [f.max_deviation for f in fits], statistics.median(cold)


def the_peer(targets: list[Curve], length: float) -> tuple[list[float], list[float], float]:
    """The peer's warm per-station times (s), its deviations (mm) and its cold station's time."""
    times, devs = [], []
    params: list[np.ndarray] = []
    blade = None
    for k, target in enumerate(targets):
        goal = np.column_stack(target.at(np.linspace(0.0, target.length, SAMPLES))[:2])
        arc = np.linspace(0.0, target.length, DENSE)
        dense = np.column_stack(target.at(arc)[:2])
        t0 = time.perf_counter()
        if k == 0:
            p0, z0 = peer.initial_states(goal, length)
            fit = peer.fit(goal, length, p0, initial=z0)
        else:
            p0 = params[-1] if k == 1 else 2.0 * params[-1] - params[-2]
            fit = peer.fit(goal, length, p0, guess=blade)
        times.append(time.perf_counter() - t0)
        params.append(fit.params)
        blade = fit.blade
        devs.append(peer.deviation(fit.blade, dense, arc)[0])
    return times[1:], devs, times[0]


def whole_plan() -> None:
    """The shipped example planned PLAN_RUNS times after a warm-up: the median wall time and stages."""
    config = load_config(SHIPPED)
    plan = plan_hotblade(config)  # the warm-up: the kernels' caches loaded (or compiled)
    walls: list[float] = []
    stages: dict[str, list[float]] = {}
    for _ in range(PLAN_RUNS):
        t0 = time.perf_counter()
        plan = plan_hotblade(config)
        walls.append(time.perf_counter() - t0)
        for stage, seconds in plan.info["timing_s"].items():
            stages.setdefault(stage, []).append(seconds)
    wall = statistics.median(walls)
    print(
        f"\nwhole plan of {SHIPPED.name} ({len(plan.stations)} stations every "
        f"{plan.stations[1].feed - plan.stations[0].feed:g} mm, "
        f"{len(plan.sections)} sections checked; max deviation {plan.deviation.max_mm:.3g} mm): "
        f"median of {PLAN_RUNS} runs after a warm-up\n"
    )
    print("| stage | median [s] |")
    print("|---|---:|")
    for stage, seconds in stages.items():
        if stage != "total":
            print(f"| {stage} | {statistics.median(seconds):.3f} |")
    print(f"| **whole plan (wall)** | **{wall:.3f}** |")
    verdict = "met" if wall <= PLAN_TARGET_S else "NOT met"
    spread = f"runs {min(walls):.2f}–{max(walls):.2f} s"
    print(f"\ntarget: the whole plan in <= {PLAN_TARGET_S:g} s: {verdict} ({wall:.2f} s; {spread})")


def main() -> None:
    cases = [("cuttable design, L = 380 mm", cuttable(380.0), 380.0), ("elliptical dome, L = 290 mm", dome(), 290.0)]
    fit_stations(cases[0][1][:2], 380.0, FOOTPRINT)  # compile and load the kernels
    print(f"{len(FEEDS)} stations 1 mm apart; wireplan: median of {SWEEPS} sweeps' warm stations; peer: one sweep\n")
    print(
        "| case | wireplan [ms] | peer [ms] | peer / wireplan | cold: wireplan, peer [ms] "
        "| max deviation: wireplan, peer [mm] | largest difference [mm] |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    ratios = []
    for name, targets, length in cases:
        t_ours, d_ours, c_ours = ours(targets, length)
        t_peer, d_peer, c_peer = the_peer(targets, length)
        m_ours, m_peer = statistics.median(t_ours), statistics.median(t_peer)
        ratios.append(m_peer / m_ours)
        diff = max(abs(a - b) for a, b in zip(d_ours, d_peer))
        print(
            f"| {name} | {1e3 * m_ours:.1f} | {1e3 * m_peer:.0f} | {m_peer / m_ours:.0f} | "
            f"{1e3 * c_ours:.0f}, {1e3 * c_peer:.0f} | {max(d_ours):.3g}, {max(d_peer):.3g} | {diff:.1e} |"
        )
    verdict = "met" if min(ratios) >= TARGET_RATIO else "NOT met"
    print(f"\ntarget: peer / wireplan >= {TARGET_RATIO:g} per station: {verdict} (least {min(ratios):.0f})")
    whole_plan()


if __name__ == "__main__":
    main()
