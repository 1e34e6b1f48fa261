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

from planner import ties
from planner.gnb import _jacobi, _twins
from planner.types import FloatArray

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
#: Ritz minima whose potentials (nondimensional, EI_mean/L) differ by less than this times
#: max(1, |least potential|) tie, and the earlier start wins. Rounding moves a potential by
#: ~1e-15 relative (a Newton stopping test that flips between machines by the square of the
#: 1e-9 KKT residual), so twins of a symmetric configuration always tie; which twin the
#: solver returns is then decided by :mod:`planner.gnb._twins`.
ENERGY_TIE = 1e-9


@numba.njit(cache=True, inline="always")
def _shape_at(
    q: int, c: FloatArray, theta0: float, lin: float, phi: FloatArray, dphi: FloatArray
) -> tuple[float, float]:
    """Ritz heading θ and its slope θ' at quadrature point q."""
    th = theta0 + lin * _QX[q]
    dth = lin
    for k in range(MODES):
        th += phi[q, k] * c[k]
        dth += dphi[q, k] * c[k]
    return th, dth


@numba.njit(cache=True)
def _kkt(
    c: FloatArray,
    lam: FloatArray,
    theta0: float,
    lin: float,
    dr: FloatArray,
    held: bool,
    EI_q: FloatArray,
    f: FloatArray,
    H0: FloatArray,
    phi: FloatArray,
    dphi: FloatArray,
    F: FloatArray,
    K: FloatArray,
    A: FloatArray,
) -> None:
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
        th, dth = _shape_at(q, c, theta0, lin, phi, dphi)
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


@numba.njit(cache=True)
def _potential(
    c: FloatArray, theta0: float, lin: float, EI_q: FloatArray, f: FloatArray, phi: FloatArray, dphi: FloatArray
) -> float:
    """Total potential ½∫EI θ'² − ∫ f·r (dead load, r(0) = 0) of the Ritz shape."""
    total = 0.0
    for q in range(len(_QX)):
        th, dth = _shape_at(q, c, theta0, lin, phi, dphi)
        total += _QW[q] * (0.5 * EI_q[q] * dth * dth - _W1[q] * (f[0] * math.cos(th) + f[1] * math.sin(th)))
    return total


@numba.njit(cache=True)
def _restore(
    c0: FloatArray,
    theta0: float,
    lin: float,
    dr: FloatArray,
    EI_q: FloatArray,
    f: FloatArray,
    H0: FloatArray,
    H0_inv: FloatArray,
    phi: FloatArray,
    dphi: FloatArray,
) -> FloatArray:
    """Gauss–Newton restoration of the closure ∫t = Δr with the least energy change:
    c ← H0⁻¹A μ with Aᵀ H0⁻¹ A μ = Aᵀ c − g (g = ∫t − Δr), the minimum of cᵀH0c on the
    linearised closure."""
    c = c0.copy()
    F, K, A = np.empty(MODES + 2), np.empty((MODES + 2, MODES + 2)), np.empty((MODES, 2))
    HA = np.empty((MODES, 2))
    M, rhs = np.empty((2, 2)), np.empty((2, 1))
    for _ in range(8):
        _kkt(c, np.zeros(2), theta0, lin, dr, True, EI_q, f, H0, phi, dphi, F, K, A)
        if max(abs(F[MODES]), abs(F[MODES + 1])) < 1e-3:
            break
        for i in range(MODES):  # H0⁻¹ A
            for col in range(2):
                acc = 0.0
                for j in range(MODES):
                    acc += H0_inv[i, j] * A[j, col]
                HA[i, col] = acc
        for a in range(2):  # Aᵀ H0⁻¹ A and Aᵀ c − g (−g = F[MODES:])
            rhs[a, 0] = F[MODES + a]
            for i in range(MODES):
                rhs[a, 0] += A[i, a] * c[i]
            for b in range(2):
                acc = 0.0
                for i in range(MODES):
                    acc += A[i, a] * HA[i, b]
                M[a, b] = acc
        mu = _jacobi.lstsq(M, rhs, 1e-12)
        for i in range(MODES):
            c[i] = HA[i, 0] * mu[0, 0] + HA[i, 1] * mu[1, 0]
    return c


@numba.njit(cache=True)
def _max_abs(F: FloatArray, size: int) -> float:
    """max |F[:size]| (nan if any is nan)."""
    out = 0.0
    for i in range(size):
        v = abs(F[i])
        if not v <= out:
            out = v
    return out


@numba.njit(cache=True)
def _ritz_from(
    c0: FloatArray,
    theta0: float,
    lin: float,
    dr: FloatArray,
    held: bool,
    EI_q: FloatArray,
    f: FloatArray,
    H0: FloatArray,
    phi: FloatArray,
    dphi: FloatArray,
    max_iterations: int,
) -> tuple[bool, FloatArray, FloatArray, float]:
    """KKT Newton from amplitudes c0 (step halving while the residual does not drop);
    return (converged, c, λ, smallest eigenvalue of the Hessian reduced to the closure's
    tangent space). ``held``: the end position is prescribed (``dr``, multipliers λ)."""
    size = MODES + 2 if held else MODES
    c, c_new = c0.copy(), np.empty(MODES)
    lam, lam_new = np.zeros(2), np.zeros(2)
    F, K, A = np.empty(MODES + 2), np.empty((MODES + 2, MODES + 2)), np.empty((MODES, 2))
    F_new, K_new, A_new = np.empty_like(F), np.empty_like(K), np.empty_like(A)
    Ks, rhs = np.empty((size, size)), np.empty((size, 1))
    _kkt(c, lam, theta0, lin, dr, held, EI_q, f, H0, phi, dphi, F, K, A)
    norm = _max_abs(F, size)
    for _ in range(max_iterations):
        if norm < 1e-9:
            break
        for i in range(size):
            rhs[i, 0] = -F[i]
            for j in range(size):
                Ks[i, j] = K[i, j]
        step = _jacobi.lstsq(Ks, rhs, 1e-12)
        g = 1.0
        while True:
            for i in range(MODES):
                c_new[i] = c[i] + g * step[i, 0]
            if held:
                lam_new[0] = lam[0] + g * step[MODES, 0]
                lam_new[1] = lam[1] + g * step[MODES + 1, 0]
            _kkt(c_new, lam_new, theta0, lin, dr, held, EI_q, f, H0, phi, dphi, F_new, K_new, A_new)
            norm_new = _max_abs(F_new, size)
            if norm_new < norm:
                break
            g *= 0.5
            if g < 1.0 / 32.0:
                return False, c, lam, 0.0
        c, c_new, lam, lam_new, norm = c_new, c, lam_new, lam, norm_new
        F, F_new, K, K_new, A, A_new = F_new, F, K_new, K, A_new, A
    if not norm < 1e-6:
        return False, c, lam, 0.0
    m = MODES - 2 if held else MODES
    Z = np.eye(MODES)
    if held:  # on the tangent space of the closure: Z ⟂ columns of A
        AAt = np.empty((MODES, MODES))
        for i in range(MODES):
            for j in range(MODES):
                AAt[i, j] = A[i, 0] * A[j, 0] + A[i, 1] * A[j, 1]
        Z = _jacobi.eigh(AAt)[1]  # ascending: the first MODES − 2 span the null space of Aᵀ
    R = np.empty((m, m))  # Zᵀ H Z
    for a in range(m):
        for b in range(m):
            acc = 0.0
            for i in range(MODES):
                for j in range(MODES):
                    acc += Z[i, a] * K[i, j] * Z[j, b]
            R[a, b] = acc
    return True, c, lam, _jacobi.eigh(R)[0][0]


def _descend(
    theta0: float,
    lin: float,
    EI_q: FloatArray,
    f: FloatArray,
    H0: FloatArray,
    phi: FloatArray,
    dphi: FloatArray,
    max_iterations: int,
) -> FloatArray:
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


def ritz_guess(
    theta0: float,
    dtheta: float,
    dr: FloatArray | None,
    EI_q: FloatArray,
    f: FloatArray,
    fixed_end_heading: bool,
    max_iterations: int = 15,
) -> tuple[FloatArray, FloatArray] | None:
    """Solve the Ritz problem; return the mode amplitudes c and multiplier λ, or None.

    ``dr`` is the chord (None: end position free); ``EI_q`` is EI at the quadrature points.
    Free end position: one start, the potential minimised by descent from the straight wire.
    Held end position: the arc whose first mode points the mean heading along the chord, restored to
    closure by Gauss–Newton steps (least energy change); then the same plus a ±buckling
    bump of the second mode sized by the slack 1 − |Δr|. Each start is followed by the KKT
    Newton iteration. Of the stationary points that are constrained minima (reduced Hessian
    positive definite) the one of least potential wins; failing that, the first stationary
    point.

    Potentials within ``ENERGY_TIE`` (relative) are equal and the earlier start wins, so
    rounding does not choose (the starts are measured from the chord, so the choice moves
    with a rotation of the grippers); :func:`planner.gnb.solve` then returns the twin
    :mod:`planner.gnb._twins` names.
    """
    phi, dphi = _BASIS[fixed_end_heading]
    lin = dtheta if fixed_end_heading else 0.0
    H0 = (dphi * (_QW * EI_q)[:, None]).T @ dphi
    closure = _NO_CHORD if dr is None else np.ascontiguousarray(dr, dtype=float)
    base = np.zeros(MODES)
    bumps: list[FloatArray] = []
    if dr is not None:
        chord = np.arctan2(dr[1], dr[0])
        mean = theta0 + 0.5 * lin
        base[0] = 0.5 * np.pi * _twins.from_chord(chord - mean)
        slack = max(0.0, 1.0 - float(np.hypot(dr[0], dr[1])))
        bump = np.zeros(MODES)
        bump[1] = 2.0 * np.sqrt(slack)
        bumps = [base + bump, base - bump]
    if dr is None:
        starts = iter([_descend(theta0, lin, EI_q, f, H0, phi, dphi, max_iterations)])
    else:
        H0_inv = _jacobi.lstsq(H0, np.eye(MODES), 1e-12)
        starts = (_restore(c, theta0, lin, closure, EI_q, f, H0, H0_inv, phi, dphi) for c in [base, *bumps])
    fallback: tuple[FloatArray, FloatArray] | None = None
    minima: list[tuple[float, FloatArray, FloatArray]] = []
    for c0 in starts:
        converged, c, lam, curvature = _ritz_from(
            c0, theta0, lin, closure, dr is not None, EI_q, f, H0, phi, dphi, max_iterations
        )
        if not converged:
            continue
        if curvature > 0.0:
            minima.append((_potential(c, theta0, lin, EI_q, f, phi, dphi), c, lam))
        elif fallback is None:
            fallback = (c, lam)
    if not minima:
        return fallback
    potentials = [m[0] for m in minima]
    best = ties.rank(potentials, ENERGY_TIE * max(1.0, min(abs(e) for e in potentials)))[0]
    return minima[best][1], minima[best][2]


def guess_states(
    theta0: float, dtheta: float, dr: FloatArray | None, EI_elem: FloatArray, f: FloatArray, fixed_end_heading: bool
) -> tuple[FloatArray, FloatArray, FloatArray]:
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
    forces = lam[None, :] + (1.0 - sigma)[:, None] * f[None, :]
    return theta, m, forces
