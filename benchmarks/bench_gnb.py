"""Clamped–clamped wire equilibrium: GNB beside scipy solve_bvp and single shooting, same run.

Run: python benchmarks/bench_gnb.py
Every solver is asked for a 1e-9 relative end residual (GNB: tol = 1e-9 on its discrete
equations; solve_bvp: tol = bc_tol = 1e-9; shooting: the end conditions to 1e-10 with
DOP853 at rtol 1e-10). Cold: from each solver's own start (GNB: Ritz guess; solve_bvp:
the circular arc with the right turning on 64 intervals, scaled variables; shooting: its discrete-elastica
guess); "fail" where solve_bvp does not converge from the arc (a straight line when the
turning is zero). Warm: from the solution at L − 1 (the neighbouring length; for
solve_bvp its own solution there, on its own mesh, rescaled). Accuracy: relative
energy error against the shooting reference at rtol 1e-12. Prints medians and ratios.
Target, as a ratio in the same run: solve_bvp takes at least 10 x GNB's time on every
problem, cold (where solve_bvp converges) and warm.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from benchtools import interleaved_medians, median_time  # run as a script, benchmarks/ is on sys.path
from scipy.integrate import solve_bvp

from planner import gnb
from planner.geometry import Pose

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import rod_shooting as rs  # noqa: E402

#: Target: solve_bvp / GNB time, per problem, at least this (cold and warm).
BVP_RATIO = 10.0

PROBLEMS = [  # label, start, end, length
    ("Task 1, L=240", Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90), 240.0),
    ("Task 1, L=410", Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90), 410.0),
    ("Task 2, L=181", Pose.from_degrees(0, 0, 60), Pose.from_degrees(150, 0, -60), 181.0),
    ("Task 3, L=294", Pose.from_degrees(0, 0, 60), Pose.from_degrees(150, 150, 60), 294.0),
    ("buckled, L=1.5d", Pose(0, 0, 0), Pose(100, 0, 0), 150.0),
]
TOL = 1e-9
#: Timed calls per GNB median (a GNB solve takes about a millisecond; the medians of 101
#: calls move less with the load of a shared machine than those of 31).
GNB_REPEAT = 101


def _rhs(_s: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Nondimensional rod (length 1, EI 1): x, y, θ, m, n_x, n_y."""
    x, y, th, m, nx, ny = z
    return np.vstack([np.cos(th), np.sin(th), m, nx * np.sin(th) - ny * np.cos(th), np.zeros_like(x), np.zeros_like(x)])


def _bvp(s: Pose, e: Pose, L: float, th_end: float, mesh: np.ndarray, z0: np.ndarray, tol: float = TOL):
    """solve_bvp on the scaled problem (positions / L, m L / EI, n L² / EI)."""
    dx, dy = (e.x - s.x) / L, (e.y - s.y) / L

    def bc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.array([a[0], a[1], a[2] - s.heading, b[0] - dx, b[1] - dy, b[2] - th_end])

    sol = solve_bvp(_rhs, bc, mesh, z0, tol=tol, bc_tol=tol, max_nodes=100_000)
    if sol.status != 0:
        raise RuntimeError(f"solve_bvp failed: {sol.message}")
    return sol


def _arc_guess(s: Pose, th_end: float) -> tuple[np.ndarray, np.ndarray]:
    """Circular arc of unit length with the prescribed turning (need not close)."""
    t = np.linspace(0.0, 1.0, 65)
    k = th_end - s.heading
    th = s.heading + k * t
    if abs(k) > 1e-12:
        x = (np.sin(th) - math.sin(s.heading)) / k
        y = -(np.cos(th) - math.cos(s.heading)) / k
    else:
        x, y = t * np.cos(th), t * np.sin(th)
    return t, np.vstack([x, y, th, np.full_like(t, k), np.zeros_like(t), np.zeros_like(t)])


def _bvp_energy(sol, L: float) -> float:
    s = np.linspace(0.0, 1.0, 20001)
    m = sol.sol(s)[3]
    return float(np.sum((m[1:] ** 2 + m[:-1] ** 2) / 2 * np.diff(s))) / L


def main() -> None:
    rows = []
    for label, s, e, L in PROBLEMS:
        w = gnb.solve(s, e, L, tol=TOL)
        th_end = float(w.heading[-1])
        start, end = (s.x, s.y, s.heading), (e.x, e.y, e.heading)
        rs.RTOL = rs.ATOL = 1e-12
        ref = rs.solve_clamped(start, end, L, end_theta=th_end)
        rs.RTOL = rs.ATOL = 1e-10
        neighbour = gnb.solve(s, e, L - 1.0, tol=TOL)

        t_cold, t_warm, t_cold_ns, t_warm_ns = interleaved_medians(
            [
                lambda: gnb.solve(s, e, L, tol=TOL),
                lambda: gnb.solve(s, e, L, tol=TOL, guess=neighbour),
                lambda: gnb.solve(s, e, L, tol=TOL, stability=False),
                lambda: gnb.solve(s, e, L, tol=TOL, guess=neighbour, stability=False),
            ],
            GNB_REPEAT,
        )
        err_gnb = abs(w.bending_energy - ref.quality) / ref.quality

        mesh, z0 = _arc_guess(s, th_end)
        try:
            bvp = _bvp(s, e, L, th_end, mesh, z0)
            t_bvp = median_time(lambda: _bvp(s, e, L, th_end, mesh, z0), 5)
        except RuntimeError:  # the arc (straight for zero turning) is too far off
            t_bvp = float("nan")
        # warm: from the neighbour's solution (itself reached from the GNB shape if the arc fails)
        sg = (w.s - w.s[0]) / L
        seed = np.vstack(
            [
                (w.x - s.x) / L,
                (w.y - s.y) / L,
                w.heading,
                w.curvature * L,
                np.full_like(sg, -w.force[0] * L**2),
                np.full_like(sg, -w.force[1] * L**2),
            ]
        )
        bvp_prev = _bvp(s, e, L - 1.0, th_end, sg, seed)
        warm_z = bvp_prev.y.copy()
        warm_z[:2] *= (L - 1.0) / L  # positions / L: rescale to the new length
        warm_z[3:] *= np.array([[L / (L - 1.0)], [(L / (L - 1.0)) ** 2], [(L / (L - 1.0)) ** 2]])
        bvp = _bvp(s, e, L, th_end, bvp_prev.x, warm_z)
        t_bvp_w = median_time(lambda: _bvp(s, e, L, th_end, bvp_prev.x, warm_z), 5)
        err_bvp = abs(_bvp_energy(bvp, L) - ref.quality) / ref.quality
        # solve_bvp at a looser tolerance (its own neighbour at 1e-6, so its own coarser mesh),
        # where its energy error is already at or below GNB's level
        prev6 = _bvp(s, e, L - 1.0, th_end, sg, seed, 1e-6)
        warm6 = prev6.y.copy()
        warm6[:2] *= (L - 1.0) / L
        warm6[3:] *= np.array([[L / (L - 1.0)], [(L / (L - 1.0)) ** 2], [(L / (L - 1.0)) ** 2]])
        loose = _bvp(s, e, L, th_end, prev6.x, warm6, 1e-6)
        t_loose = median_time(lambda: _bvp(s, e, L, th_end, prev6.x, warm6, 1e-6), 5)
        err_loose = abs(_bvp_energy(loose, L) - ref.quality) / ref.quality
        prev = rs.solve_clamped(start, end, L - 1.0, end_theta=th_end)
        costates = (prev.m[0], prev.nx[0], prev.ny[0])
        t_sh = median_time(lambda: rs.solve_clamped(start, end, L, end_theta=th_end, samples=2), 3)
        t_sh_w = median_time(lambda: rs.solve_clamped(start, end, L, end_theta=th_end, guess=costates, samples=2), 5)
        sh = rs.solve_clamped(start, end, L, end_theta=th_end)
        err_sh = abs(sh.quality - ref.quality) / ref.quality
        rows.append(
            (
                label,
                t_cold,
                t_warm,
                t_cold_ns,
                t_warm_ns,
                err_gnb,
                t_bvp,
                t_bvp_w,
                err_bvp,
                len(bvp.x),
                t_sh,
                t_sh_w,
                err_sh,
                t_loose,
                err_loose,
            )
        )

    print(
        "| problem | GNB cold ms | GNB warm ms | (no stability: cold / warm) | GNB energy err "
        "| solve_bvp cold ms | warm ms | nodes | energy err | shooting cold ms | warm ms | energy err "
        "| bvp/GNB cold | bvp/GNB warm | solve_bvp tol 1e-6 warm ms (err) | ratio |"
    )
    print("|" + "---|" * 16)
    for label, tc, tw, tcn, twn, eg, tb, tbw, eb, nb, ts, tsw, es, tl, el in rows:
        bvp_cold = "fail" if math.isnan(tb) else f"{tb * 1e3:.1f}"
        print(
            f"| {label} | {tc * 1e3:.2f} | {tw * 1e3:.2f} | {tcn * 1e3:.2f} / {twn * 1e3:.2f} | {eg:.1e} "
            f"| {bvp_cold} | {tbw * 1e3:.1f} | {nb} | {eb:.1e} | {ts * 1e3:.0f} | {tsw * 1e3:.0f} | {es:.1e} "
            f"| {'-' if math.isnan(tb) else f'{tb / tc:.0f}x'} | {tbw / tw:.0f}x | {tl * 1e3:.1f} ({el:.0e}) "
            f"| {tl / tw:.1f}x |"
        )
    med = np.median(np.array([r[1:5] for r in rows]), axis=0) * 1e3
    print(
        f"\nmedian over problems: GNB cold {med[0]:.2f} ms, warm {med[1]:.2f} ms "
        f"(without the stability check: {med[2]:.2f} / {med[3]:.2f} ms); elements {gnb.DEFAULT_ELEMENTS}"
    )
    cold = [r[6] / r[1] for r in rows if not math.isnan(r[6])]
    warm = [r[7] / r[2] for r in rows]
    least = min(cold + warm)
    print(
        f"smallest solve_bvp / GNB ratio: cold {min(cold, default=math.nan):.0f} x ({len(cold)} of {len(rows)} "
        f"converged), warm {min(warm):.0f} x; target >= {BVP_RATIO:g} x: {'met' if least >= BVP_RATIO else 'MISSED'}"
    )


if __name__ == "__main__":
    main()
