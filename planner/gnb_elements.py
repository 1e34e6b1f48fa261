"""GNB element equations: basic circular arc + linear smoothing correction (vectorised).

Everything here is **nondimensional** (length unit = wire length L, stiffness unit = a
reference EI); :mod:`planner.gnb` does the scaling. See ``docs/gnb.md`` for the derivation.

State at node j (the six TMM parameters, in global components)::

    X_j = (x, y, θ, m, n_x, n_y)

position, heading (CCW), bending moment, and internal force n = force that the part of
the wire beyond the node exerts on the part before it (tension: n·t > 0).

Element i (nodes a = i, b = i + 1, reference length h, stiffness EI, compliance c = 1/EF,
dead load f per length, normal pressure P) is a circular arc turning Δθ = θ_b − θ_a
(the *basic* solution), plus the *smoothing* solution of the linearised equations about
it: a moment varying linearly along the element, which bends the arc by the deflection
``−ℓ² Δm / (12 EI) ν̄`` at the far end and adds ``ℓ² (m'_a − m'_b) / (12 EI)`` to its
turning (Hermite-corrected trapezoidal rule). The six residuals are::

    R0     = Δθ − [ℓ m̄/EI + ℓ² (m'_a − m'_b)/(12 EI)]
    R1, R2 = Δr − [ℓ sinc(Δθ/2) t̄ − ℓ² Δm/(12 EI) ν̄]
    R3     = Δm − [n̄ × Δr − (h² Δθ / 12) f·t̄]   (i.e. Δm − n̄×Δr + (h²Δθ/12) f·t̄)
    R4, R5 = Δn − [−f h + P (−Δy, Δx)]

with ℓ = h (1 + c n̄·t̄), bars = means of the two nodes, t̄ = t(θ̄), ν̄ = ν(θ̄),
m'_j = n_x sin θ_j − n_y cos θ_j and a × b = a_x b_y − a_y b_x. R3 and R4/R5 are exact
balances (the moment balance m' = −t × n integrated exactly for piecewise-constant or
pressure-driven n, to O(h⁵) for a dead load). The local truncation error is O(h⁵), so the
scheme is fourth order; it is symmetric (time-reversible), so its error expands in even
powers of h (Richardson extrapolation removes h⁴).

The linearisation ``dR = A dX_a + B dX_b`` of these residuals is the field transfer
relation of the element (``dX_b = −B⁻¹ A dX_a − B⁻¹ R``: field matrix −B⁻¹A, gap
vector −B⁻¹R); the point matrices between elements are the identity because the state
is kept in global components (in the seed's local bases they are the frame rotations).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

NSTATE = 6


@dataclass(frozen=True)
class ElementData:
    """Per-element constants (arrays of length n) and global loads (nondimensional)."""

    h: FloatArray          # reference lengths
    EI: FloatArray         # bending stiffness
    compliance: float      # 1/EF (0: inextensible)
    f: FloatArray          # dead load per length, shape (2,)
    P: float               # normal pressure (pushes towards the right-hand side of travel)
    h_EI: FloatArray = field(init=False)       # h / EI
    h2_12EI: FloatArray = field(init=False)    # h² / (12 EI)
    loaded: bool = field(init=False)           # any dead load

    def __post_init__(self) -> None:
        object.__setattr__(self, "h_EI", self.h / self.EI)
        object.__setattr__(self, "h2_12EI", self.h * self.h_EI / 12.0)
        object.__setattr__(self, "loaded", bool(self.f.any()))


def _sinc(u: FloatArray, derivative: bool = True) -> tuple[FloatArray, FloatArray | None]:
    """S(u) = sin(u)/u and (if asked) S'(u); Taylor series (error < 1e-17) when all |u| < 0.05."""
    if float(np.abs(u).max()) < 0.05:
        u2 = u * u
        S = u2 * (-1.0 / 5040.0)
        S += 1.0 / 120.0
        S *= u2
        S -= 1.0 / 6.0
        S *= u2
        S += 1.0
        return S, (-u * (1.0 / 3.0 - u2 * (1.0 / 30.0 - u2 / 840.0)) if derivative else None)
    us = np.where(u == 0.0, 1.0, u)
    S = np.where(u == 0.0, 1.0, np.sin(us) / us)
    return S, (np.where(u == 0.0, 0.0, (np.cos(us) - S) / us) if derivative else None)


def residuals(X: FloatArray, el: ElementData, jacobian: bool = True, out: FloatArray | None = None
              ) -> tuple[FloatArray, FloatArray | None]:
    """Element residuals R (6, n) and Jacobian blocks J (6, 12, n) w.r.t. (X_a, X_b).

    ``X`` has shape (n + 1, 6); J[r, k, i] = ∂R_r(element i)/∂(X_i, X_{i+1})_k. R is
    written into ``out`` (shape (6, n)) if given.
    """
    h, EI, c, f, P = el.h, el.EI, el.compliance, el.f, el.P
    Xt = X.T
    dX = Xt[:, 1:] - Xt[:, :-1]
    mean = 0.5 * (Xt[:, 1:] + Xt[:, :-1])
    dx, dy, dth, dm = dX[0], dX[1], dX[2], dX[3]
    thm, mm, nxm, nym = mean[2], mean[3], mean[4], mean[5]
    ct, st = np.cos(thm), np.sin(thm)
    sn, cs = np.sin(Xt[2]), np.cos(Xt[2])
    mp = Xt[4] * sn - Xt[5] * cs                        # m'_j = n_x sin θ_j − n_y cos θ_j
    if c:
        Nm = nxm * ct + nym * st                  # mean axial force n̄·t̄
        ell = h * (1.0 + c * Nm)
        l_EI = ell / EI
        e12 = ell * l_EI / 12.0
    else:
        ell, l_EI, e12 = h, el.h_EI, el.h2_12EI
    D = mp[:-1] - mp[1:]                                # m'_a − m'_b
    S, dS = _sinc(0.5 * dth, jacobian)
    C = ell * S
    W = e12 * dm

    R = np.empty((NSTATE, len(h))) if out is None else out
    R[0] = dth - (l_EI * mm + e12 * D)
    R[1] = dx - (C * ct + W * st)                # chord V = C t̄ − W ν̄, −ν̄ = (sin, −cos)
    R[2] = dy - (C * st - W * ct)
    R[3] = dm - (nxm * dy - nym * dx)
    R[4] = dX[4]
    R[5] = dX[5]
    g12 = h * h / 12.0 if jacobian or el.loaded else 0.0
    ft = f[0] * ct + f[1] * st if jacobian or el.loaded else 0.0   # f·t̄
    if el.loaded:
        R[3] += g12 * dth * ft
        R[4] += f[0] * h
        R[5] += f[1] * h
    if P:
        R[4] += P * dy
        R[5] -= P * dx
    if not jacobian:
        return R, None

    nxa, nya, nxb, nyb = Xt[4, :-1], Xt[5, :-1], Xt[4, 1:], Xt[5, 1:]
    sa, ca, sb, cb = sn[:-1], cs[:-1], sn[1:], cs[1:]
    J = np.zeros((NSTATE, 2 * NSTATE, len(h)))
    Na = nxa * ca + nya * sa
    Nb = nxb * cb + nyb * sb
    # R0 = Δθ − φ
    J[0, 2] = -1.0 - e12 * Na
    J[0, 8] = 1.0 + e12 * Nb
    J[0, 3] = J[0, 9] = -0.5 * l_EI
    J[0, 4] = -e12 * sa
    J[0, 5] = e12 * ca
    J[0, 10] = e12 * sb
    J[0, 11] = -e12 * cb
    # R1, R2 = Δr − V
    hdS = 0.5 * ell * dS
    vx = 0.5 * (-C * st + W * ct)                 # ∂V/∂θ̄ · ½
    vy = 0.5 * (C * ct + W * st)
    J[1, 0], J[1, 6] = -1.0, 1.0
    J[2, 1], J[2, 7] = -1.0, 1.0
    J[1, 2] = hdS * ct - vx
    J[1, 8] = -hdS * ct - vx
    J[2, 2] = hdS * st - vy
    J[2, 8] = -hdS * st - vy
    J[1, 3] = e12 * st
    J[1, 9] = -e12 * st
    J[2, 3] = -e12 * ct
    J[2, 9] = e12 * ct
    # R3 = Δm − n̄ × Δr + (h²Δθ/12) f·t̄
    fn = -f[0] * st + f[1] * ct
    J[3, 3], J[3, 9] = -1.0, 1.0
    J[3, 0], J[3, 6] = -nym, nym
    J[3, 1], J[3, 7] = nxm, -nxm
    J[3, 4] = J[3, 10] = -0.5 * dy
    J[3, 5] = J[3, 11] = 0.5 * dx
    J[3, 2] = g12 * (-ft + 0.5 * dth * fn)
    J[3, 8] = g12 * (ft + 0.5 * dth * fn)
    # R4, R5 = Δn + f h − P R90(Δr)
    J[4, 4], J[4, 10] = -1.0, 1.0
    J[5, 5], J[5, 11] = -1.0, 1.0
    if P:
        J[4, 1], J[4, 7] = -P, P
        J[5, 0], J[5, 6] = P, -P
    if c:
        # extensibility: ℓ depends on θ̄ and n̄ through N̄ = n̄·t̄
        Qm = -nxm * st + nym * ct
        dl = 0.5 * h * c * np.stack([Qm, ct, st])          # ∂ℓ/∂(θ·, nx·, ny·)
        p_l = mm / EI + ell * D / (6.0 * EI)
        w_l = ell * dm / (6.0 * EI)
        for k, cols in enumerate(((2, 8), (4, 10), (5, 11))):
            for col in cols:
                J[0, col] -= p_l * dl[k]
                J[1, col] -= (S * ct + w_l * st) * dl[k]
                J[2, col] -= (S * st - w_l * ct) * dl[k]
    return R, J


def chord_positions(theta: FloatArray, m: FloatArray, el: ElementData) -> FloatArray:
    """Node positions (2, n + 1) from the origin, from node headings and moments (the R1, R2
    relations, inextensible)."""
    S, _ = _sinc(0.5 * (theta[1:] - theta[:-1]), False)
    thm = 0.5 * (theta[1:] + theta[:-1])
    W = el.h2_12EI * (m[1:] - m[:-1])
    C = el.h * S
    ct, st = np.cos(thm), np.sin(thm)
    pos = np.empty((2, len(theta)))
    pos[:, 0] = 0.0
    np.cumsum(C * ct + W * st, out=pos[0, 1:])
    np.cumsum(C * st - W * ct, out=pos[1, 1:])
    return pos


def quality_per_element(m: FloatArray, dm: FloatArray, ell: FloatArray, EI: FloatArray) -> FloatArray:
    """∫ κ² ds per element, κ = M/EI, from the node moments ``m``, their slopes ``dm``
    (m' = n_x sin θ − n_y cos θ) and the element lengths (Hermite-corrected trapezoid,
    fourth order)."""
    p = m * dm
    per = ell * (m[:-1] ** 2 + m[1:] ** 2) / 2.0 + ell**2 * (p[:-1] - p[1:]) / 6.0
    return per / EI**2


def _mean_axial(X: FloatArray) -> FloatArray:
    thm = 0.5 * (X[1:, 2] + X[:-1, 2])
    nxm = 0.5 * (X[1:, 4] + X[:-1, 4])
    nym = 0.5 * (X[1:, 5] + X[:-1, 5])
    return nxm * np.cos(thm) + nym * np.sin(thm)


def element_lengths(X: FloatArray, el: ElementData) -> FloatArray:
    """Deformed element lengths ℓ = h (1 + n̄·t̄ / EF)."""
    if not el.compliance:
        return el.h.copy()
    return el.h * (1.0 + el.compliance * _mean_axial(X))
