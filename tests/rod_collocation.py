"""Independent reference for taut wires: the rod equations by collocation (scipy solve_bvp).

Single shooting (tests/rod_shooting.py) cannot follow a taut wire: its sensitivities grow
like exp(L √(N/EI)) (≈ e⁴⁴ for a tight loop in a wire 10 % longer than the gripper
distance). ``scipy.integrate.solve_bvp`` (4th-order collocation with mesh refinement) solves
the same boundary-value problem globally. This module does not import :mod:`planner`.

Nondimensional unknowns on s ∈ [0, 1] (length 1, EI = 1): x, y, θ, m, n_x, n_y with

    x' = cos θ,  y' = sin θ,  θ' = m,  m' = n_x sin θ − n_y cos θ,  n' = 0  (and E' = m², ∫κ²),

clamped ends holding (x, y, θ), pinned ones (x, y) and m = 0. The caller's initial guess
(samples of any nearby shape and its forces) only selects the equilibrium; the result is
the collocation solution to ``TOL``.
"""

from __future__ import annotations

import numpy as np
from rod_shooting import RodSolution
from scipy.integrate import solve_bvp

#: Relative collocation residual (1e-9 already needs more than 200,000 nodes on a tight loop:
#: roundoff in the exponentially growing modes of a taut wire).
TOL = 1e-8


def _rhs(_s: np.ndarray, z: np.ndarray) -> np.ndarray:
    x, y, th, m, nx, ny, _ = z
    zero = np.zeros_like(x)
    return np.vstack([np.cos(th), np.sin(th), m, nx * np.sin(th) - ny * np.cos(th), zero, zero, m * m])


def solve(
    start: tuple[float, float, float],
    end: tuple[float, float, float],
    length: float,
    guess_s: np.ndarray,
    guess: np.ndarray,
    start_pinned: bool = False,
    end_pinned: bool = False,
    samples: int = 4097,
) -> RodSolution:
    """Equilibrium of a wire of ``length`` (EI = 1) from ``start`` to ``end`` = (x, y,
    heading; a pinned end's heading is not used), from the initial guess ``guess`` (6, k):
    x, y, θ, m, n_x, n_y at the arc lengths ``guess_s`` (dimensional, 0 … length), sampled
    at ``samples`` equally spaced arc lengths (no conjugate-point test: ``det_j`` is nan;
    ``residual``: the largest relative collocation residual). Raises ``RuntimeError`` if
    the collocation does not converge."""
    L = float(length)
    dx, dy = (end[0] - start[0]) / L, (end[1] - start[1]) / L
    z0 = np.vstack([np.array(guess, float), np.zeros(len(guess_s))])  # and ∫κ² from 0
    z0[0] = (z0[0] - start[0]) / L
    z0[1] = (z0[1] - start[1]) / L
    z0[3] *= L
    z0[4:] *= L * L

    def bc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.array(
            [
                a[0],
                a[1],
                a[3] if start_pinned else a[2] - start[2],
                a[6],
                b[0] - dx,
                b[1] - dy,
                b[3] if end_pinned else b[2] - end[2],
            ]
        )

    sol = solve_bvp(_rhs, bc, np.asarray(guess_s, float) / L, z0, tol=TOL, bc_tol=TOL, max_nodes=200_000)
    if sol.status != 0:
        raise RuntimeError(f"solve_bvp failed: {sol.message}")
    u = np.linspace(0.0, 1.0, samples)
    z = sol.sol(u)
    return RodSolution(
        s=u * L,
        x=start[0] + L * z[0],
        y=start[1] + L * z[1],
        theta=z[2],
        m=z[3] / L,
        nx=z[4] / L**2,
        ny=z[5] / L**2,
        quality=float(z[6, -1]) / L,
        det_j=np.full(samples, np.nan),
        residual=float(np.max(sol.rms_residuals)),
    )
