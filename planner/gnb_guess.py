"""Cold-start initial guess for GNB: a Ritz (few-mode) approximation of the elastica.

Nondimensional (length 1). The heading is sought as

    θ(σ) = θ0 + Δθ σ + Σ_k c_k sin(kπσ)              (end heading prescribed), or
    θ(σ) = θ0 + Σ_k c_k sin((k − ½)πσ)               (end heading free),

and the total potential  ½∫EI θ'² dσ − ∫ f·r dσ  is made stationary under the closure
constraint ∫ t(θ) dσ = Δr (when the end position is prescribed) by Newton's method on the
small KKT system of (c, λ), starting from c = 0 (the circular arc with the prescribed
turning, or the straight wire). The multiplier λ is the internal force at the end, so the
guess carries moment m = EI θ' and force n(σ) = λ + (1 − σ) f as well as the shape: all
six TMM parameters. Starting from the arc with the chord-relative turning (see
``docs/gnb.md``), the iteration lands on the lowest-energy branch for the seed's tasks.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from planner import jacobi

FloatArray = NDArray[np.float64]

MODES = 8
_QX, _QW = np.polynomial.legendre.leggauss(48)
_QX = 0.5 * (_QX + 1.0)
_QW = 0.5 * _QW
_W1 = 1.0 - _QX


def _basis(sigma: FloatArray, fixed_end_heading: bool) -> tuple[FloatArray, FloatArray]:
    k = np.arange(1, MODES + 1)
    w = np.pi * k if fixed_end_heading else np.pi * (k - 0.5)
    return np.sin(np.outer(sigma, w)), np.cos(np.outer(sigma, w)) * w


_BASIS = {flag: _basis(_QX, flag) for flag in (True, False)}
_NO_CHORD = np.zeros(2)


@numba.njit(cache=True)
def _kkt(c: FloatArray, lam: FloatArray, theta0: float, lin: float, dr: FloatArray, held: bool,
         EI_q: FloatArray, f: FloatArray, H0: FloatArray, phi: FloatArray, dphi: FloatArray,
         F: FloatArray, K: FloatArray, A: FloatArray) -> None:
    """KKT residual F and matrix K of the Ritz problem, and the constraint gradient A
    (modes, 2) = ∂(∫t)/∂c; with ``held`` false (end position free) only the first MODES
    rows and columns are used."""
    for i in range(MODES + 2):
        F[i] = 0.0
        for j in range(MODES + 2):
            K[i, j] = H0[i, j] if i < MODES and j < MODES else 0.0
    for i in range(MODES):
        A[i, 0] = A[i, 1] = 0.0
    tx = ty = 0.0
    for q in range(len(_QX)):
        th = theta0 + lin * _QX[q]
        dth = lin
        for k in range(MODES):
            th += phi[q, k] * c[k]
            dth += dphi[q, k] * c[k]
        cs, sn = math.cos(th), math.sin(th)
        nx = lam[0] + _W1[q] * f[0]
        ny = lam[1] + _W1[q] * f[1]
        w = _QW[q]
        ge, gl = w * EI_q[q] * dth, w * (-nx * sn + ny * cs)
        hq = w * (nx * cs + ny * sn)
        for k in range(MODES):
            F[k] += dphi[q, k] * ge - phi[q, k] * gl
            pk = phi[q, k] * hq
            for j in range(MODES):
                K[k, j] += pk * phi[q, j]
            A[k, 0] -= w * phi[q, k] * sn
            A[k, 1] += w * phi[q, k] * cs
        tx += w * cs
        ty += w * sn
    if held:
        F[MODES] = dr[0] - tx
        F[MODES + 1] = dr[1] - ty
        for k in range(MODES):
            K[k, MODES], K[k, MODES + 1] = -A[k, 0], -A[k, 1]
            K[MODES, k], K[MODES + 1, k] = -A[k, 0], -A[k, 1]


def _solve(S: FloatArray, b: FloatArray) -> FloatArray:
    """Minimum-norm least-squares solve with a small symmetric S (b: vector or columns)."""
    x = jacobi.lstsq(S, b.reshape(len(b), -1), 1e-12)
    return x.reshape(b.shape)


def _restore(c: FloatArray, theta0: float, lin: float, dr: FloatArray, EI_q: FloatArray, f: FloatArray,
             H0: FloatArray, phi: FloatArray, dphi: FloatArray) -> FloatArray:
    """Gauss–Newton restoration of the closure ∫t = Δr with the least energy change."""
    F, K, A = np.empty(MODES + 2), np.empty((MODES + 2, MODES + 2)), np.empty((MODES, 2))
    for _ in range(8):
        _kkt(c, _NO_CHORD, theta0, lin, dr, True, EI_q, f, H0, phi, dphi, F, K, A)
        g = -F[MODES:]                                # ∫t − Δr
        if np.max(np.abs(g)) < 1e-3:
            break
        Hinv_A = _solve(H0, A)
        c = Hinv_A @ _solve(A.T @ Hinv_A, A.T @ c - g)
    return c


def _ritz_from(c: FloatArray, theta0: float, lin: float, dr: FloatArray | None, EI_q: FloatArray,
               f: FloatArray, H0: FloatArray, phi: FloatArray, dphi: FloatArray,
               max_iterations: int) -> tuple[FloatArray, FloatArray, float] | None:
    """KKT Newton from amplitudes c; return (c, λ, reduced-Hessian minimum eigenvalue) or None."""
    held = dr is not None
    size = MODES + 2 if held else MODES
    chord = dr if held else _NO_CHORD
    lam = np.zeros(2)
    F, K, A = np.empty(MODES + 2), np.empty((MODES + 2, MODES + 2)), np.empty((MODES, 2))
    F_new, K_new, A_new = np.empty_like(F), np.empty_like(K), np.empty_like(A)
    _kkt(c, lam, theta0, lin, chord, held, EI_q, f, H0, phi, dphi, F, K, A)
    norm = float(np.max(np.abs(F[:size])))
    for _ in range(max_iterations):
        if norm < 1e-9:
            break
        step = _solve(K[:size, :size], -F[:size])
        g = 1.0
        while True:
            c_new = c + g * step[:MODES]
            lam_new = lam + g * step[MODES:] if held else lam
            _kkt(c_new, lam_new, theta0, lin, chord, held, EI_q, f, H0, phi, dphi, F_new, K_new, A_new)
            norm_new = float(np.max(np.abs(F_new[:size])))
            if norm_new < norm:
                break
            g *= 0.5
            if g < 1.0 / 32.0:
                return None
        c, lam, norm = c_new, lam_new, norm_new
        F, K, A, F_new, K_new, A_new = F_new, K_new, A_new, F, K, A
    if norm >= 1e-6:
        return None
    H = K[:MODES, :MODES]
    if held:                         # on the tangent space of the closure: Z ⟂ columns of A
        Z = jacobi.eigh(A @ A.T)[1][:, :MODES - 2]
        H = Z.T @ H @ Z
    return c, lam, float(jacobi.eigh(np.ascontiguousarray(H))[0][0])


def _potential(c: FloatArray, theta0: float, lin: float, EI_q: FloatArray, f: FloatArray,
               phi: FloatArray, dphi: FloatArray) -> float:
    """Total potential ½∫EI θ'² − ∫ f·r (dead load, r(0) = 0) of the Ritz shape."""
    th = theta0 + lin * _QX + phi @ c
    dth = lin + dphi @ c
    load = _QW @ (_W1 * (f[0] * np.cos(th) + f[1] * np.sin(th)))
    return float(0.5 * _QW @ (EI_q * dth**2) - load)


def _descend(theta0: float, lin: float, EI_q: FloatArray, f: FloatArray, H0: FloatArray,
             phi: FloatArray, dphi: FloatArray, max_iterations: int) -> FloatArray:
    """Free end position: minimise the potential from the straight wire by Newton steps on a
    Hessian shifted to be positive definite, at most 0.5 rad per mode and step, with
    backtracking — so the iteration descends into the nearest minimum (a cantilever droops
    rather than jumping to a curled-over equilibrium)."""
    c = np.zeros(MODES)
    lam = np.zeros(2)
    F, K, A = np.empty(MODES + 2), np.empty((MODES + 2, MODES + 2)), np.empty((MODES, 2))
    energy = _potential(c, theta0, lin, EI_q, f, phi, dphi)
    for _ in range(max_iterations):
        _kkt(c, lam, theta0, lin, _NO_CHORD, False, EI_q, f, H0, phi, dphi, F, K, A)
        grad, H = F[:MODES], K[:MODES, :MODES]
        if np.max(np.abs(grad)) < 1e-9:
            break
        low = float(np.linalg.eigvalsh(H)[0])
        shift = max(0.0, 1e-3 * float(np.trace(H0)) / MODES - low)
        step = -np.linalg.solve(H + shift * np.eye(MODES), grad)
        step *= min(1.0, 0.5 / float(np.max(np.abs(step))))
        for _ in range(30):
            trial = _potential(c + step, theta0, lin, EI_q, f, phi, dphi)
            if trial <= energy:
                break
            step *= 0.5
        else:
            break
        c, energy = c + step, trial
    return c


def ritz_guess(theta0: float, dtheta: float, dr: FloatArray | None, EI_q: FloatArray,
               f: FloatArray, fixed_end_heading: bool, max_iterations: int = 15
               ) -> tuple[FloatArray, FloatArray] | None:
    """Solve the Ritz problem; return the mode amplitudes c and multiplier λ, or None.

    ``dr`` is the chord (None: end position free); ``EI_q`` is EI at the quadrature points.
    Free end position: one start, the potential minimised by descent from the straight wire.
    Held end position: the arc whose first mode points the mean heading along the chord, restored to
    closure by Gauss–Newton steps (least energy change); then the same plus a ±buckling
    bump of the second mode sized by the slack 1 − |Δr|. Each start is followed by the KKT
    Newton iteration. The first start whose stationary point is a constrained minimum
    (reduced Hessian positive definite) wins; failing that, the first stationary point.
    """
    phi, dphi = _BASIS[fixed_end_heading]
    lin = dtheta if fixed_end_heading else 0.0
    H0 = (dphi * (_QW * EI_q)[:, None]).T @ dphi
    base = np.zeros(MODES)
    bumps: list[FloatArray] = []
    if dr is not None:
        chord = np.arctan2(dr[1], dr[0])
        mean = theta0 + 0.5 * lin
        base[0] = 0.5 * np.pi * (np.pi - np.mod(np.pi - (chord - mean), 2.0 * np.pi))
        slack = max(0.0, 1.0 - float(np.hypot(dr[0], dr[1])))
        bump = np.zeros(MODES)
        bump[1] = 2.0 * np.sqrt(slack)
        bumps = [base + bump, base - bump]
    if dr is None:
        starts = iter([_descend(theta0, lin, EI_q, f, H0, phi, dphi, max_iterations)])
    else:
        starts = (_restore(c, theta0, lin, dr, EI_q, f, H0, phi, dphi) for c in [base, *bumps])
    fallback: tuple[FloatArray, FloatArray] | None = None
    for c0 in starts:
        sol = _ritz_from(c0, theta0, lin, dr, EI_q, f, H0, phi, dphi, max_iterations)
        if sol is None:
            continue
        c, lam, curvature = sol
        if curvature > 0.0:
            return c, lam
        if fallback is None:
            fallback = (c, lam)
    return fallback


def guess_states(theta0: float, dtheta: float, dr: FloatArray | None, EI_elem: FloatArray,
                 f: FloatArray, fixed_end_heading: bool) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Node headings, moments and forces (n+1,), (n+1,), (n+1, 2) of the Ritz guess.

    ``EI_elem`` has one value per (equal-length) element. Falls back to the plain arc /
    straight wire (c = 0, λ = 0) if the Ritz iteration fails.
    """
    n = len(EI_elem)
    sigma = np.linspace(0.0, 1.0, n + 1)
    EI_q = EI_elem[np.minimum((_QX * n).astype(int), n - 1)]
    EI_nodes = np.concatenate([EI_elem, EI_elem[-1:]])
    sol = ritz_guess(theta0, dtheta, dr, EI_q, f, fixed_end_heading)
    c, lam = (np.zeros(MODES), np.zeros(2)) if sol is None else sol
    phi, dphi = _basis(sigma, fixed_end_heading)
    lin = dtheta if fixed_end_heading else 0.0
    theta = theta0 + lin * sigma + phi @ c
    m = EI_nodes * (lin + dphi @ c)
    n = lam[None, :] + (1.0 - sigma)[:, None] * f[None, :]
    return theta, m, n
