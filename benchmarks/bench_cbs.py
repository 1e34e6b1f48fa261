"""Corotational beam spline: speed and accuracy beside pyclothoids on the same run.

Run: python benchmarks/bench_cbs.py [--quick]

1. Two real points with end headings (the seed's Tasks 1-4 and 20 random cases) at the
   default settings: median wall time of ``cbs.solve`` beside pyclothoids' G1 Hermite
   clothoid (Bertolazzi-Frego, C++), and the relative length/energy differences.
   Target: median <= 50 x pyclothoids' median in the same run.
2. Through n = 10 ... 10,000 real points (a meander, same local geometry for every n,
   clamped ends): median time, time per point and growth per decade beside a chain of
   pyclothoids G1 Hermite clothoids with circle-through-three-points tangents (G1 only:
   its curvature jumps at the points, so its energy is higher). Target: linear growth,
   1,000 points <= 10 x the G1 chain in the same run.
3. The seed's own scheme (``finish="cbs"``) with N imaginary points on Task 3: errors of
   length, energy and pointwise curvature against pyclothoids and the measured order, and
   the bending-energy error of four curvature formulas on the same converged polygons
   (the table in docs/cbs.md).

Timings are medians of repeated runs on whatever else the machine is doing; the
ratios on the same run are the stable figures, so the targets are ratios.
"""

from __future__ import annotations

import math
import statistics
import sys

import numpy as np
from benchtools import median_time  # run as a script, benchmarks/ is on sys.path
from pyclothoids import Clothoid

from planner import cbs
from planner.cbs._tmm import EndSpec, Polygon, linear_step
from planner.geometry import Pose

#: Targets, as ratios to the peer measured in the same run.
TWO_POINT_RATIO = 50.0
THOUSAND_POINT_RATIO = 10.0


def clothoid_energy(c: Clothoid) -> float:
    L, k0, dk = c.length, c.KappaStart, c.dk
    return k0 * k0 * L + k0 * dk * L * L + dk * dk * L**3 / 3


def two_point_cases() -> list[tuple[str, tuple[float, float, float, float, float, float]]]:
    d = math.radians
    cases = [
        ("Task 1", (0, 0, d(90), 150, 0, d(-90))),
        ("Task 2", (0, 0, d(60), 150, 0, d(-60))),
        ("Task 3", (0, 0, d(-60), 150, 150, d(-60))),
        ("Task 4", (0, 0, d(60), 150, -150, 0.0)),
    ]
    rng = np.random.default_rng(7)
    for i in range(20):
        x1, y1 = rng.uniform(-200, 200, 2)
        a0, a1 = rng.uniform(-math.pi, math.pi, 2)
        cases.append((f"random {i}", (0.0, 0.0, float(a0), float(x1), float(y1), float(a1))))
    return cases


def bench_two_points(repeat: int) -> None:
    print("## 1. Two real points, default settings (finish='clothoid')\n")
    print("| case | CBS ms | pyclothoids ms | ratio | |dL/L| | |dE/E| | imaginary pts | iterations |")
    print("|---|---|---|---|---|---|---|---|")
    ours, theirs, worst_l, worst_e = [], [], 0.0, 0.0
    for name, (x0, y0, a0, x1, y1, a1) in two_point_cases():
        poses = [Pose(x0, y0, a0), Pose(x1, y1, a1)]
        t_c = median_time(lambda: cbs.solve(poses), repeat)
        t_p = median_time(lambda: Clothoid.G1Hermite(x0, y0, a0, x1, y1, a1), repeat)
        r = cbs.solve(poses)
        ref = Clothoid.G1Hermite(x0, y0, a0, x1, y1, a1)
        dl, de = abs(r.length / ref.length - 1), abs(r.bending_energy / clothoid_energy(ref) - 1)
        ours.append(t_c)
        theirs.append(t_p)
        worst_l, worst_e = max(worst_l, dl), max(worst_e, de)
        if not name.startswith("random") or name == "random 0":
            print(
                f"| {name} | {t_c * 1e3:.3f} | {t_p * 1e3:.4f} | {t_c / t_p:.0f} | {dl:.1e} | {de:.1e} "
                f"| {r.imaginary_points} | {r.iterations} |"
            )
    m_c, m_p = statistics.median(ours), statistics.median(theirs)
    print(
        f"| **all {len(ours)} (median)** | **{m_c * 1e3:.3f}** | {m_p * 1e3:.4f} | {m_c / m_p:.0f} "
        f"| max {worst_l:.1e} | max {worst_e:.1e} | | |"
    )
    ratio = m_c / m_p
    print(
        f"\nslowest case {max(ours) * 1e3:.3f} ms; two-point median {m_c * 1e3:.3f} ms = {ratio:.0f} x "
        f"pyclothoids' {m_p * 1e3:.4f} ms; target <= {TWO_POINT_RATIO:g} x: "
        f"{'met' if ratio <= TWO_POINT_RATIO else 'MISSED'}\n"
    )


def meander(n: int) -> np.ndarray:
    t = 0.5 * np.arange(n)
    return np.column_stack([20.0 * t, 30.0 * np.sin(t)])


def g1_chain(pts: np.ndarray, h0: float, h1: float) -> list[Clothoid]:
    """Peer: pyclothoids G1 Hermite clothoid per span, tangents from the three-point circle."""
    d = np.diff(pts, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    lens = np.hypot(d[:, 0], d[:, 1])
    psi = np.angle(np.exp(1j * (ang[1:] - ang[:-1])))
    head = np.concatenate([[h0], ang[:-1] + psi * lens[:-1] / (lens[:-1] + lens[1:]), [h1]])
    return [
        Clothoid.G1Hermite(pts[i, 0], pts[i, 1], head[i], pts[i + 1, 0], pts[i + 1, 1], head[i + 1])
        for i in range(len(pts) - 1)
    ]


def bench_many_points(sizes: tuple[int, ...]) -> None:
    print("## 2. Through n real points (meander, clamped ends)\n")
    print(
        "| n | CBS ms | CBS us/point | growth x (per 10x n) | imaginary pts | output samples "
        "| G1 chain ms (pyclothoids) | ratio | E CBS (G2) / E G1 chain |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    prev = None
    ratio_1000 = None
    for n in sizes:
        pts = meander(n)
        repeat = 21 if n <= 100 else (9 if n <= 1000 else 5)
        t_c = median_time(lambda: cbs.solve(pts, start_heading=0.5, end_heading=0.3), repeat)
        t_p = median_time(lambda: g1_chain(pts, 0.5, 0.3), max(3, repeat // 3))
        r = cbs.solve(pts, start_heading=0.5, end_heading=0.3)
        e_chain = sum(clothoid_energy(c) for c in g1_chain(pts, 0.5, 0.3))
        growth = "" if prev is None else f"{t_c / prev:.1f}"
        prev = t_c
        if n == 1000:
            ratio_1000 = t_c / t_p
        print(
            f"| {n} | {t_c * 1e3:.2f} | {t_c / n * 1e6:.1f} | {growth} | {r.imaginary_points} | {len(r.s)} "
            f"| {t_p * 1e3:.2f} | {t_c / t_p:.2f} | {r.bending_energy / e_chain:.3f} |"
        )
    if ratio_1000 is not None:
        print(
            f"\n1000 points: {ratio_1000:.2f} x the G1 chain; target <= {THOUSAND_POINT_RATIO:g} x: "
            f"{'met' if ratio_1000 <= THOUSAND_POINT_RATIO else 'MISSED'}\n"
        )


def bench_seed_scheme(Ns: tuple[int, ...]) -> None:
    print("## 3. The seed's scheme (finish='cbs'), N imaginary points, Task 3, vs pyclothoids\n")
    a = -math.pi / 3
    ref = Clothoid.G1Hermite(0, 0, a, 150, 150, a)
    L_ref, E_ref = ref.length, clothoid_energy(ref)
    kmax = max(abs(ref.KappaStart), abs(ref.KappaEnd))
    ends = EndSpec("clamped", "clamped", a, a)
    rows = []
    for N in Ns:
        r = cbs.solve([Pose(0, 0, a), Pose(150, 150, a)], finish="cbs", imaginary_per_span=N, theta_max=math.pi / 2)
        xy = np.column_stack([r.x, r.y])
        real = np.zeros(len(xy), bool)
        real[r.real_indices] = True
        step = linear_step(Polygon(xy, real, False), ends, np.full(2, np.inf), np.zeros(2))
        s_ref = np.array([ref.ClosestPointArcLength(x, y) for x, y in zip(r.x, r.y)])
        k_exact = ref.KappaStart + ref.dk * s_ref
        M = step.M
        graph = 0.5 * (M / (1 + step.theta_in**2) ** 1.5 + M / (1 + step.theta_out**2) ** 1.5)
        p0, p1, p2 = xy[:-2], xy[1:-1], xy[2:]
        cross = (p1 - p0)[:, 0] * (p2 - p0)[:, 1] - (p1 - p0)[:, 1] * (p2 - p0)[:, 0]
        circle = np.concatenate(
            [
                [r.curvature[0]],
                2 * cross / (np.hypot(*(p1 - p0).T) * np.hypot(*(p2 - p1).T) * np.hypot(*(p2 - p0).T)),
                [r.curvature[-1]],
            ]
        )

        def energy(k: np.ndarray) -> float:
            return float(np.sum(np.diff(r.s) * (k[:-1] ** 2 + k[:-1] * k[1:] + k[1:] ** 2)) / 3)

        rows.append(
            (
                N,
                r.length / L_ref - 1,
                r.bending_energy / E_ref - 1,
                np.max(np.abs(r.curvature - k_exact)) / kmax,
                {
                    "raw M": energy(M) / E_ref - 1,
                    "graph W''/(1+W'^2)^1.5": energy(graph) / E_ref - 1,
                    "M l/l_arc (used)": energy(r.curvature) / E_ref - 1,
                    "3-point circle": energy(circle) / E_ref - 1,
                },
                {
                    "raw M": np.max(np.abs(M - k_exact)) / kmax,
                    "graph W''/(1+W'^2)^1.5": np.max(np.abs(graph - k_exact)) / kmax,
                    "M l/l_arc (used)": np.max(np.abs(r.curvature - k_exact)) / kmax,
                    "3-point circle": np.max(np.abs(circle - k_exact)[1:-1]) / kmax,
                },
            )
        )
    print("| N | dL/L | order | dE/E | order | max dkappa / max kappa | order |")
    print("|---|---|---|---|---|---|---|")
    for i, (N, dl, de, dk, _, _) in enumerate(rows):
        o = (
            ["", "", ""]
            if i == 0
            else [f"{math.log2(abs(rows[i - 1][j] / v)):.2f}" for j, v in ((1, dl), (2, de), (3, dk))]
        )
        print(f"| {N} | {dl:+.2e} | {o[0]} | {de:+.2e} | {o[1]} | {dk:.2e} | {o[2]} |")
    names = list(rows[0][4])
    print(
        "\nCurvature formula on the same converged polygons: bending-energy error dE/E "
        "(pointwise max dkappa / max kappa in brackets)\n"
    )
    print("| N | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for N, *_, es, ks in rows:
        print(f"| {N} | " + " | ".join(f"{es[k]:+.2e} ({ks[k]:.1e})" for k in names) + " |")
    r = cbs.solve([Pose(0, 0, a), Pose(150, 150, a)], finish="cbs")
    print(
        f"\nSeed settings (theta_max = pi/30, insertion on): {r.imaginary_points} imaginary points, "
        f"dL/L = {r.length / L_ref - 1:+.2e}, dE/E = {r.bending_energy / E_ref - 1:+.2e} "
        f"(the seed's own Table 3 CBS energy 0.1286 is {0.1286 / E_ref - 1:+.2%} off).\n"
    )


def main() -> None:
    quick = "--quick" in sys.argv
    bench_two_points(repeat=15 if quick else 51)
    bench_many_points((10, 100, 1000) if quick else (10, 100, 1000, 10000))
    bench_seed_scheme((16, 32, 64, 128) if quick else (16, 32, 64, 128, 256))


if __name__ == "__main__":
    main()
