"""Curvature sensitivities, Newton synthesis and weight design beside scipy on the same run.

Run: python benchmarks/bench_synthesis.py
Prints a markdown table of median wall times, their ratio (wireplan / peer, below 1 means
wireplan is faster; the same direction as bench_curves.py), and the largest difference
between the two results (an accuracy check).

Peers: scipy.interpolate.CubicSpline(bc_type="periodic") on the chord-length parameter
with central finite differences for the Jacobian; scipy.optimize.root (MINPACK hybrd,
finite-difference Jacobian) for the synthesis; scipy.optimize.minimize (Nelder-Mead)
on scipy.integrate.quad for the weight design.
"""

from __future__ import annotations

import math

import numpy as np
from benchtools import median_time, print_side_by_side  # run as a script, benchmarks/ is on sys.path
from scipy.integrate import quad
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize, root

from planner.curves import synthesis as S
from planner.curves import weight_design as W
from planner.curves.rational import RationalBezier


def scipy_kappa(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    pts = np.column_stack([x, y])
    closed = np.vstack([pts, pts[:1]])
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    cs = CubicSpline(t, closed, bc_type="periodic")
    d1, d2 = cs(t[:-1], 1), cs(t[:-1], 2)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3


def scipy_jacobian(x: np.ndarray, y: np.ndarray, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    n = len(x)
    jx, jy = np.empty((n, n)), np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        jx[:, j] = (scipy_kappa(x + e, y) - scipy_kappa(x - e, y)) / (2 * h)
        jy[:, j] = (scipy_kappa(x, y + e) - scipy_kappa(x, y - e)) / (2 * h)
    return jx, jy


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []

    for n in (8, 32, 128):
        phi = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
        r = rng.uniform(0.7, 1.3, n)
        x, y = r * np.cos(phi), r * np.sin(phi)
        _, kx, ky = S.curvature_sensitivity(x, y)
        fx, fy = scipy_jacobian(x, y)
        diff = max(np.abs(kx - fx).max(), np.abs(ky - fy).max()) / max(np.abs(fx).max(), np.abs(fy).max())
        rows.append(
            (
                f"∂κ/∂x, ∂κ/∂y, n = {n} (exact, eq. 27-42)",
                median_time(lambda: S.curvature_sensitivity(x, y)),
                "scipy periodic spline + central FD",
                median_time(lambda: scipy_jacobian(x, y), 3),
                f"{diff:.1e} rel",
            )
        )

    angles = np.radians([0.0, 22.5, 45.0, 67.5, 90.0])
    param = S.polar_parametrisation(angles, "xy")
    z0 = S.ellipse_radii(angles, 2.0, 1.0)
    ours = S.synthesize(param, 1.0, z0)

    def residual(z: np.ndarray) -> np.ndarray:
        return scipy_kappa(*param.points(z))[list(param.rows)] - 1.0

    peer = root(residual, z0, method="hybr", options={"xtol": 1e-10})
    rows.append(
        (
            f"seed Example 2 synthesis ({ours.iterations} Newton its)",
            median_time(lambda: S.synthesize(param, 1.0, z0)),
            f"scipy root hybr ({peer.nfev} κ evaluations)",
            median_time(lambda: root(residual, z0, method="hybr", options={"xtol": 1e-10})),
            f"{np.abs(ours.z - peer.x).max():.1e}",
        )
    )

    hook = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 2.0], [2.0, 1.0]])

    def quad_energy(u: np.ndarray) -> float:
        c = RationalBezier(hook, [1.0, math.exp(u[0]), math.exp(u[1]), 1.0])

        def f(t: float) -> float:
            d1, d2 = c.derivative(t, 1)[0], c.derivative(t, 2)[0]
            return (d1[0] * d2[1] - d1[1] * d2[0]) ** 2 / np.dot(d1, d1) ** 2.5

        return quad(f, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    design = W.optimise_weights(hook, "energy")
    nm = minimize(quad_energy, [0.0, 0.0], method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-14})
    rows.append(
        (
            "weight design, bending energy (seed 003)",
            median_time(lambda: W.optimise_weights(hook, "energy"), 5),
            "Nelder-Mead on scipy quad",
            median_time(
                lambda: minimize(
                    quad_energy, [0.0, 0.0], method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-14}
                ),
                3,
            ),
            f"{np.abs(design.weights[1:3] - np.exp(nm.x)).max():.1e}",
        )
    )

    print_side_by_side(rows, "task")


if __name__ == "__main__":
    main()
