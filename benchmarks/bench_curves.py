"""Curve families and bending energy: wireplan beside scipy on the same run.

Run: python benchmarks/bench_curves.py
Prints a markdown table of median wall times (and the largest difference between the two
results, as an accuracy check).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.interpolate as si
from benchtools import median_time, print_side_by_side  # run as a script, benchmarks/ is on sys.path
from scipy.integrate import quad

from planner.curves import fairness
from planner.curves.bezier import Bezier, cubic_between
from planner.curves.bspline import BSpline
from planner.curves.spline import cubic_spline
from planner.geometry import Pose


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []

    # 1. cubic Bézier evaluation (de Casteljau) vs scipy BSpline on Bézier knots
    pts = rng.normal(size=(4, 2))
    u = np.linspace(0, 1, 10_000)
    b = Bezier(pts)
    ref = si.BSpline(np.repeat([0.0, 1.0], 4), pts, 3)
    diff = np.abs(b.evaluate(u) - ref(u)).max()
    rows.append(
        (
            "cubic Bézier, 10k points",
            median_time(lambda: b.evaluate(u)),
            "scipy BSpline",
            median_time(lambda: ref(u)),
            diff,
        )
    )

    # 2. cubic B-spline, 50 control points, 10k points, value + 2nd derivative
    cp = rng.normal(size=(50, 2))
    s = BSpline(cp, order=4)
    refs = si.BSpline(s.knots, cp, 3)
    uu = np.linspace(*s.domain, 10_000)
    diff = max(np.abs(s.derivative(uu, k) - refs(uu, nu=k)).max() for k in (0, 2))
    rows.append(
        (
            "B-spline k=4, 50 ctrl, 10k pts, x and x''",
            median_time(lambda: (s.evaluate(uu), s.derivative(uu, 2))),
            "scipy BSpline",
            median_time(lambda: (refs(uu), refs(uu, nu=2))),
            diff,
        )
    )

    # 3. natural cubic spline through 1000 points (build + evaluate 10k)
    data = np.cumsum(rng.uniform(0.1, 1.0, (1000, 2)), axis=0)
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(data, axis=0).T))])
    tq = np.linspace(0, t[-1], 10_000)

    def ours() -> np.ndarray:
        return cubic_spline(data).evaluate(tq)

    def theirs() -> np.ndarray:
        return si.CubicSpline(t, data, bc_type="natural")(tq)

    rows.append(
        (
            "natural spline, 1000 pts, build + 10k evals",
            median_time(ours),
            "scipy CubicSpline",
            median_time(theirs),
            np.abs(ours() - theirs()).max(),
        )
    )

    # 4. bending energy of the seed's BZ 110 to 1e-10 vs scipy quad on the closed form
    bz = cubic_between(Pose(0, 0, math.pi / 2), Pose(150, 0, -math.pi / 2), 110, 110)
    p = bz.control_points

    def integrand(x: float) -> float:
        d1 = 3 * ((1 - x) ** 2 * (p[1] - p[0]) + 2 * x * (1 - x) * (p[2] - p[1]) + x**2 * (p[3] - p[2]))
        d2 = 6 * ((1 - x) * (p[2] - 2 * p[1] + p[0]) + x * (p[3] - 2 * p[2] + p[1]))
        return (d1[0] * d2[1] - d1[1] * d2[0]) ** 2 / math.hypot(*d1) ** 5

    def quad_energy() -> float:
        return quad(integrand, 0, 1, epsabs=0, epsrel=1e-10)[0]

    rows.append(
        (
            "bending energy of BZ 110 (rtol 1e-10)",
            median_time(lambda: fairness.bending_energy(bz), 50),
            "scipy quad",
            median_time(quad_energy, 50),
            abs(fairness.bending_energy(bz) - quad_energy()),
        )
    )

    print_side_by_side(rows, "case")


if __name__ == "__main__":
    main()
