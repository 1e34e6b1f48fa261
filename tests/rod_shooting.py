"""Independent reference for the GNB tests: shooting on the Kirchhoff rod equations.

This module does not import :mod:`planner.gnb` (nor any of its helpers). It solves the
planar inextensible elastica by single shooting:

    x' = cos θ,  y' = sin θ,  θ' = m / EI,  m' = n_x sin θ − n_y cos θ,
    n' = −f + P ν(θ)            (f: dead load per length, P: normal pressure, ν = (−sin θ, cos θ))
    E' = κ² = (m / EI)²         (quality integrand, ∫κ² ds)

with ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-10) and
``scipy.optimize.root`` on the unknown base costates (m(0), n_x(0), n_y(0)), scaled by
EI/L and EI/L² — or, for a pinned start (m(0) = 0), on (θ(0), n_x(0), n_y(0)). EI is a
number or one value per equal segment (a stiffness profile; the integration restarts at
every change of EI). The variational equations (the 6×3 sensitivity of the state with respect
to the costates) are integrated alongside, giving the exact root Jacobian and the
conjugate-point test of Bretl & McCarthy for clamped–clamped rods: the equilibrium is
stable iff det ∂(x, y, θ)/∂(m0, n_x, n_y) does not vanish on (0, L].

Initial guess: a discrete elastica (θ at ``nodes`` points, piecewise-constant curvature)
minimised by SLSQP (analytic gradients) under the closure constraints, from a cubic
heading profile (a clothoid-like curve) plus bulges of the first two sine modes; the lowest
minimum wins — or a caller-supplied costate guess.

Force convention: n(s) is the force the part beyond s exerts on the part before s; so the
wire pulls the start gripper with n(0) and the end gripper with −n(L).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize, root

RTOL = 1e-10
ATOL = 1e-10


@dataclass(frozen=True)
class RodSolution:
    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    m: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    quality: float  # ∫ κ² ds
    det_j: np.ndarray  # conjugate-point determinant along s (clamped-clamped)
    residual: float

    @property
    def stable(self) -> bool:
        d = self.det_j[1:]
        return bool(np.all(d > 0) or np.all(d < 0))

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.interp(s, self.s, self.x), np.interp(s, self.s, self.y)


def _rhs(EI: float, f: np.ndarray, P: float):
    def rhs(_s, z):
        x, y, th, m, nx, ny, _e = z[:7]
        c, sn = math.cos(th), math.sin(th)
        out = np.empty_like(z)
        out[0] = c
        out[1] = sn
        out[2] = m / EI
        out[3] = nx * sn - ny * c
        out[4] = -f[0] - P * sn
        out[5] = -f[1] + P * c
        out[6] = (m / EI) ** 2
        # variational equations, 6 states x 3 parameter columns
        V = z[7:].reshape(6, 3)
        dth = V[2]
        dV = np.empty_like(V)
        dV[0] = -sn * dth
        dV[1] = c * dth
        dV[2] = V[3] / EI
        dV[3] = V[4] * sn - V[5] * c + (nx * c + ny * sn) * dth
        dV[4] = -P * c * dth
        dV[5] = -P * sn * dth
        out[7:] = dV.ravel()
        return out

    return rhs


@dataclass(frozen=True)
class _Path:
    y: np.ndarray  # states (25, samples): at dense_s, or at the end only


def integrate(start, costates, length, EI=1.0, f=(0.0, 0.0), P=0.0, dense_s=None, pinned_start=False):
    """Integrate from the start pose (x, y, θ) with costates (m0, nx0, ny0) — or, with
    ``pinned_start``, from (x, y) with (θ0, nx0, ny0) and m0 = 0. ``EI``: a number or one
    value per equal segment."""
    z0 = np.zeros(7 + 18)
    z0[:3] = start[:3] if len(start) >= 3 else (*start, 0.0)
    V0 = np.zeros((6, 3))
    if pinned_start:
        z0[2], z0[4:6] = costates[0], costates[1:]
        V0[2, 0] = V0[4, 1] = V0[5, 2] = 1.0
    else:
        z0[3:6] = costates
        V0[3, 0] = V0[4, 1] = V0[5, 2] = 1.0
    z0[7:] = V0.ravel()
    f = np.asarray(f, float)
    EIs = np.atleast_1d(np.asarray(EI, float))
    if len(EIs) == 1:
        return solve_ivp(
            _rhs(float(EIs[0]), f, P), (0.0, length), z0, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=dense_s
        )
    # piecewise constant: one integration per run of equal EI, restarted at each step
    knots = np.linspace(0.0, length, len(EIs) + 1)
    change = np.flatnonzero(np.diff(EIs)) + 1
    runs = zip(np.concatenate([[0], change]), np.concatenate([change, [len(EIs)]]))
    parts = []
    for first, stop in runs:
        a, b = knots[first], knots[stop]
        sol = solve_ivp(
            _rhs(float(EIs[first]), f, P),
            (a, b),
            z0,
            method="DOP853",
            rtol=RTOL,
            atol=ATOL,
            dense_output=dense_s is not None,
        )
        if dense_s is not None:
            inside = dense_s[(dense_s >= a) & ((dense_s < b) | (stop == len(EIs)))]
            parts.append(sol.sol(inside) if len(inside) else np.zeros((len(z0), 0)))
        z0 = sol.y[:, -1]
    return _Path(np.hstack(parts) if dense_s is not None else z0[:, None])


def _discrete_guess(start, end_xy, end_theta, length, EI, nodes=25):
    """SLSQP-minimised discrete elastica → (m0, nx, ny) guess (independent of planner.gnb)."""
    h = length / (nodes - 1)
    th0 = start[2]
    dth = end_theta - th0
    sig = np.linspace(0.0, 1.0, nodes)
    interior = slice(1, nodes - 1)
    d = np.asarray(end_xy) - np.asarray(start[:2])

    def full(v):
        th = th0 + dth * sig.copy()
        th[interior] = v
        return th

    def energy(v):
        th = full(v)
        return float(np.sum(np.diff(th) ** 2) / h)

    def energy_grad(v):
        d_th = np.diff(full(v))
        return 2.0 / h * (d_th[:-1] - d_th[1:])

    def closure(v):
        th = full(v)
        mid = 0.5 * (th[1:] + th[:-1])
        return np.array([h * np.sum(np.cos(mid)) - d[0], h * np.sum(np.sin(mid)) - d[1]])

    def closure_jac(v):
        th = full(v)
        mid = 0.5 * (th[1:] + th[:-1])
        gx, gy = -0.5 * h * np.sin(mid), 0.5 * h * np.cos(mid)
        return np.array([gx[:-1] + gx[1:], gy[:-1] + gy[1:]])

    v0 = (th0 + dth * (3 * sig**2 - 2 * sig**3))[interior]
    best = None
    modes = [(a, 1) for a in (0.0, 1.0, -1.0, 2.0, -2.0)] + [(a, 2) for a in (1.0, -1.0)]
    for bulge, k in modes:
        v_start = v0 + bulge * np.sin(k * np.pi * sig[interior])
        res = minimize(
            energy,
            v_start,
            jac=energy_grad,
            constraints=[{"type": "eq", "fun": closure, "jac": closure_jac}],
            method="SLSQP",
            options={"maxiter": 500, "ftol": 1e-12},
        )
        if res.success and np.max(np.abs(closure(res.x))) < 1e-8 * length:
            if best is None or res.fun < best.fun:
                best = res
    if best is None:
        raise RuntimeError("discrete elastica guess failed")
    th = full(best.x)
    kap = np.diff(th) / h
    m = EI * kap
    # m' = nx sin θ − ny cos θ at element joints: least squares for (nx, ny)
    dm = np.diff(m) / h
    thj = th[1:-1]
    A = np.column_stack([np.sin(thj), -np.cos(thj)])
    n = np.linalg.lstsq(A, dm, rcond=None)[0]
    m0 = m[0] - h / 2 * (n[0] * math.sin(th0) - n[1] * math.cos(th0))
    return np.array([m0, n[0], n[1]]), float(best.fun)


def solve_clamped(
    start,
    end,
    length,
    EI=1.0,
    f=(0.0, 0.0),
    P=0.0,
    end_theta=None,
    guess=None,
    samples=2001,
    pinned=False,
    pinned_start=False,
):
    """Clamped–clamped rod between poses ``start`` and ``end`` = (x, y, heading).

    ``end_theta`` is the unwrapped end heading (the branch); default: end[2] as given.
    ``guess`` = (m0, nx, ny); default from the discrete SLSQP elastica.
    ``pinned``: the end position is held but the moment there is zero (end heading free;
    ``end_theta`` then only shapes the default guess).
    ``pinned_start``: likewise at the start (m0 = 0, its heading free); ``guess`` is then
    (θ0, nx, ny) and must be given.
    """
    start = np.asarray(start, float)
    end = np.asarray(end, float)
    eth = end[2] if end_theta is None else end_theta
    EIm = float(np.mean(EI))
    if guess is None:
        if pinned_start:
            raise ValueError("a pinned start needs a guess (θ0, nx, ny)")
        guess, _ = _discrete_guess(start, end[:2], eth, length, EIm)
    rows = [0, 1, 3] if pinned else [0, 1, 2]
    target = np.array([end[0], end[1], 0.0 if pinned else eth])
    wscale = np.array([length, length, EIm / length if pinned else 1.0])
    return _shoot(start, length, EI, f, P, rows, target, wscale, guess, samples, pinned_start)


def solve_free(start, length, EI=1.0, f=(0.0, 0.0), guess=(0.0, 0.0, 0.0), samples=2001):
    """Cantilever clamped at ``start``, free end (m = 0, n = 0 at s = L) under dead load f."""
    start = np.asarray(start, float)
    wscale = np.array([EI / length, EI / length**2, EI / length**2])
    return _shoot(start, length, EI, f, 0.0, [3, 4, 5], np.zeros(3), wscale, guess, samples)


def _shoot(start, length, EI, f, P, rows, target, wscale, guess, samples, pinned_start=False):
    """Root of (z_rows(L) − target) / wscale over the costates scaled by EI/L, EI/L² (a
    pinned start: θ0 unscaled)."""
    EIm = float(np.mean(EI))
    scale = np.array([1.0 if pinned_start else EIm / length, EIm / length**2, EIm / length**2])

    def fun(u):
        sol = integrate(start, u * scale, length, EI, f, P, pinned_start=pinned_start)
        z = sol.y[:, -1]
        V = z[7:].reshape(6, 3)
        return (z[rows] - target) / wscale, V[rows] * scale[None, :] / wscale[:, None]

    res = root(fun, np.asarray(guess, float) / scale, jac=True, method="hybr", options={"xtol": 1e-14})
    r, _ = fun(res.x)
    resid = float(np.max(np.abs(r)))
    if resid > 1e-10:
        raise RuntimeError(f"shooting did not converge: residual {resid:.3e}")
    return _dense(start, res.x * scale, length, EI, f, P, samples, resid, pinned_start)


def _dense(start, costates, length, EI, f, P, samples, resid, pinned_start=False):
    s = np.linspace(0.0, length, samples)
    sol = integrate(start, costates, length, EI, f, P, dense_s=s, pinned_start=pinned_start)
    z = sol.y
    V = z[7:].reshape(6, 3, -1)
    det = np.linalg.det(np.moveaxis(V[:3], -1, 0))
    return RodSolution(
        s=s, x=z[0], y=z[1], theta=z[2], m=z[3], nx=z[4], ny=z[5], quality=float(z[6, -1]), det_j=det, residual=resid
    )
