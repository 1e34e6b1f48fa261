"""Clamped–clamped 3D rod equilibria: rod3d beside scipy solve_bvp, same problems, same run.

Run: python benchmarks/bench_rod3d.py
Each problem is a shape of the costate chart (rod3d.from_costates from a base pose), its end
pose the end gripper's. Both solvers are asked for a 1e-9 end residual (rod3d: tol = 1e-9
on its nondimensional equations; solve_bvp: tol = bc_tol = 1e-9 on the same equations in
world components, positions over L, forces and moments over EI_z). Cold: rod3d from its own
cold start; solve_bvp from the lifted planar equilibrium rod3d's cold start begins with (on
64 intervals), so both start from the same shape. Warm (a continuation step): from the
solution at a neighbouring end pose (moved by 1 % of L and turned by 0.02 rad; solve_bvp from
its own solution there). rod3d's times are medians of 51 calls, cold and warm called in turn
(so that a spell of load on the shared machine falls on both alike); solve_bvp's of 5.
Accuracy: relative energy error against the shooting reference (tests/rod3d_shooting.py,
DOP853 at 1e-12, root from rod3d's reactions). Targets: rod3d cold ≤ 5 ms, warm ≤ 1 ms, and
solve_bvp at least 10 × slower on the same problem from the same start: warm, and cold from
the lifted planar equilibrium (rod3d: one Newton solve from that shape, ``guess=``, the same
job as solve_bvp's). rod3d's own cold start does more where its first lift is not verified
stable: it searches fixed starts for the least-potential stable equilibrium (docs/rod3d.md §4;
the out-of-plane loop), while solve_bvp converges to whatever equilibrium is nearest its start;
that column's ratio is printed too but it compares different jobs.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from benchtools import interleaved_medians, median_time  # run as a script, benchmarks/ is on sys.path
from scipy.integrate import solve_bvp
from scipy.spatial.transform import Rotation

from planner import rod3d
from planner.rod3d import Pose3, _guess  # _guess: the planar lift, solve_bvp's cold start
from planner.rod3d._model import rod_of

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import rod3d_shooting as rs  # noqa: E402

TOL = 1e-9
REPEAT = 51
COLD_MS, WARM_MS, BVP_RATIO = 5.0, 1.0, 10.0

GRAVITY = (0.0, 0.0, -0.005)
# label, base rotation vector, costates, length, (EI_y, EI_z, GJ), gravity
PROBLEMS = [
    ("round wire, twisted arc", (0.0, 0.0, 0.3), (0.5, 1.0, 3.0, 2.0, -1.0, 0.5), 100.0, (1e3, 1e3, 0.77e3), None),
    ("strip, EI_y = 4 EI_z", (0.2, -0.1, 0.0), (1.0, -2.0, 3.0, 4.0, -1.0, 2.0), 120.0, (4e3, 1e3, 1.2e3), None),
    (
        "round wire under gravity",
        (0.0, 0.5, 0.0),
        (-0.5, 1.5, -2.0, -3.0, 5.0, 0.5),
        150.0,
        (2e3, 2e3, 1.5e3),
        (0, 0, -0.005),
    ),
    ("near-planar", (0.0, 0.0, 0.0), (0.1, -0.2, 4.0, 3.0, 2.0, 0.3), 100.0, (1e3, 1e3, 0.77e3), None),
    ("out-of-plane loop", (0.3, 0.3, 0.3), (2.0, 0.3, 6.0, 1.0, 1.0, -6.0), 100.0, (1e3, 1e3, 0.7e3), None),
]


def _matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (3, 3, m) of quaternions q (4, m) (normalised)."""
    w, x, y, z = q / np.linalg.norm(q, axis=0)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _bvp(rod, start: Pose3, end: Pose3, mesh: np.ndarray, y0: np.ndarray):
    """solve_bvp on the nondimensional Kirchhoff equations in world components:
    y = (r (3), q (4), n (3), m (3))."""
    kinv = rod.EI_ref / rod.stiffness
    f = rod.gravity * rod.length**3 / rod.EI_ref
    r_end = (end.position - start.position) / rod.length
    qa, qb = start.quaternion, end.quaternion
    qb_conj = qb * np.array([1.0, -1.0, -1.0, -1.0])

    def rhs(_s, y):
        q, n, m = y[3:7], y[7:10], y[10:13]
        R = _matrices(q)
        u = np.einsum("bam,bm->am", R, m) * kinv[:, None]
        w, v = q[0], q[1:]
        dq = 0.5 * np.vstack([-(v * u).sum(axis=0), w * u + np.cross(v, u, axis=0)])
        d1 = R[:, 0]
        return np.vstack([d1, dq, -np.repeat(f[:, None], y.shape[1], axis=1), np.cross(n, d1, axis=0)])

    def bc(ya, yb):
        q1 = yb[3:7]
        w1, v1 = qb_conj[0], qb_conj[1:]
        rel_v = w1 * q1[1:] + q1[0] * v1 + np.cross(v1, q1[1:])  # vector part of qb* ⊗ q(1)
        return np.concatenate([ya[0:3], ya[3:7] - qa, yb[0:3] - r_end, rel_v])

    sol = solve_bvp(rhs, bc, mesh, y0, tol=TOL, bc_tol=TOL, max_nodes=100_000)
    if sol.status != 0:
        raise RuntimeError(f"solve_bvp failed: {sol.message}")
    return sol


def _lift_guess(rod, start: Pose3, end: Pose3) -> tuple[np.ndarray, np.ndarray]:
    """The lifted planar equilibrium rod3d's cold start begins with, on 64 intervals."""
    planar = _guess.planar_start(start, end, rod, 128)
    X = _guess.lift(planar, rod, 64, planar.rolls[0], _guess.twist_between(planar), True, True)
    X[0, 3:7] = start.quaternion
    for i in range(1, len(X)):  # one sign along the wire (q and −q are one rotation)
        if X[i, 3:7] @ X[i - 1, 3:7] < 0.0:
            X[i, 3:7] *= -1.0
    return np.linspace(0.0, 1.0, 65), X.T.copy()


def _neighbour(end: Pose3, L: float) -> Pose3:
    turn = Rotation.from_rotvec([0.02, -0.01, 0.01]).as_matrix()
    return Pose3(end.position + 0.01 * L * np.array([0.6, -0.8, 0.0]), turn @ end.rotation)


def main() -> None:
    rows = []
    for label, rotvec, a, L, (EI_y, EI_z, GJ), gravity in PROBLEMS:
        stiff = dict(EI_y=EI_y, EI_z=EI_z, GJ=GJ, gravity=gravity)
        start = Pose3(np.array([10.0, -5.0, 2.0]), Rotation.from_rotvec(rotvec).as_matrix())
        end = rod3d.from_costates(start, a, L, **stiff).end
        near = _neighbour(end, L)
        prev = rod3d.solve(start, near, L, tol=TOL, **stiff)
        t_cold, t_warm = interleaved_medians(
            [
                lambda: rod3d.solve(start, end, L, tol=TOL, **stiff),
                lambda: rod3d.solve(start, end, L, tol=TOL, guess=prev, **stiff),
            ],
            REPEAT,
        )
        r = rod3d.solve(start, end, L, tol=TOL, **stiff)
        ref = rs.Rod(L, np.array([GJ, EI_y, EI_z]), np.zeros(3) if gravity is None else np.array(gravity, float))
        R0 = start.rotation
        a_mine = np.concatenate([R0.T @ -r.start_moment * L / EI_z, R0.T @ -r.start_force * L**2 / EI_z])
        shot = ref.solve(start.position, R0, end.position, end.rotation, a_mine)
        err = abs(r.elastic_energy - shot.energy) / shot.energy

        rod = rod_of(L, EI_y, EI_z, GJ, gravity, None)
        mesh, y0 = _lift_guess(rod, start, end)
        lifted = SimpleNamespace(states=y0.T.copy(), start=start)  # rod3d's guess: solve_bvp's start
        t_lift = median_time(lambda: rod3d.solve(start, end, L, tol=TOL, guess=lifted, **stiff), REPEAT)
        try:
            _bvp(rod, start, end, mesh, y0)
            t_bvp = median_time(lambda: _bvp(rod, start, end, mesh, y0), 5)
        except RuntimeError:
            t_bvp = float("nan")
        # warm: from its own solution at the neighbouring pose (itself started from rod3d's there)
        prev_bvp = _bvp(rod, start, near, np.linspace(0, 1, len(prev.s)), prev.states.T.copy())
        t_bvp_w = median_time(lambda: _bvp(rod, start, end, prev_bvp.x, prev_bvp.y), 5)
        warm_bvp = _bvp(rod, start, end, prev_bvp.x, prev_bvp.y)
        rows.append(
            (label, t_cold, t_warm, err, r.iterations, r.stability_verdict, t_bvp, t_bvp_w, len(warm_bvp.x), t_lift)
        )

    print(
        "| problem | rod3d cold ms | rod3d warm ms | rod3d from the lift ms | energy err | cold iterations | verdict "
        "| solve_bvp cold ms | solve_bvp warm ms | bvp nodes | bvp/rod3d from the lift | bvp/rod3d warm "
        "| bvp/rod3d cold (different jobs where rod3d searches) |"
    )
    print("|" + "---|" * 13)
    for label, tc, tw, err, it, verdict, tb, tbw, nodes, tl in rows:
        cold = "fail" if np.isnan(tb) else f"{tb * 1e3:.1f}"
        same, ratio = ("-", "-") if np.isnan(tb) else (f"{tb / tl:.0f}x", f"{tb / tc:.0f}x")
        print(
            f"| {label} | {tc * 1e3:.2f} | {tw * 1e3:.2f} | {tl * 1e3:.2f} | {err:.1e} | {it} | {verdict} | {cold} "
            f"| {tbw * 1e3:.1f} | {nodes} | {same} | {tbw / tw:.0f}x | {ratio} |"
        )
    cold_ms = statistics.median(r[1] for r in rows) * 1e3
    warm_ms = statistics.median(r[2] for r in rows) * 1e3
    ratios = [r[6] / r[9] for r in rows if not np.isnan(r[6])] + [r[7] / r[2] for r in rows]
    print(
        f"\nmedian over problems: rod3d cold {cold_ms:.2f} ms (target <= {COLD_MS:g}), warm {warm_ms:.2f} ms "
        f"(target <= {WARM_MS:g}); segments x steps {rod3d.DEFAULT_SEGMENTS} x {rod3d.DEFAULT_STEPS}"
    )
    print(
        f"smallest solve_bvp / rod3d ratio from the same start {min(ratios):.0f} x (target >= {BVP_RATIO:g} x): "
        f"{'met' if min(ratios) >= BVP_RATIO and cold_ms <= COLD_MS and warm_ms <= WARM_MS else 'MISSED'}"
    )


if __name__ == "__main__":
    main()
