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

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from planner.types import FloatArray

NSTATE = 6


@dataclass(frozen=True)
class ElementData:
    """Per-element constants (arrays of length n) and global loads (nondimensional)."""

    h: FloatArray  # reference lengths
    EI: FloatArray  # bending stiffness
    compliance: float  # 1/EF (0: inextensible)
    f: FloatArray  # dead load per length, shape (2,)
    P: float  # normal pressure (pushes towards the right-hand side of travel)
    h2_12EI: FloatArray = field(init=False)  # h² / (12 EI)
    loaded: bool = field(init=False)  # any dead load

    def __post_init__(self) -> None:
        object.__setattr__(self, "h2_12EI", self.h * self.h / (12.0 * self.EI))
        object.__setattr__(self, "loaded", bool(self.f.any()))


@numba.njit(cache=True, inline="always")
def _sinc(u: float) -> tuple[float, float]:
    """S(u) = sin(u)/u and S'(u); Taylor series (error < 1e-17) for |u| < 0.05."""
    if abs(u) < 0.05:
        u2 = u * u
        return (
            1.0 + u2 * (-1.0 / 6.0 + u2 * (1.0 / 120.0 - u2 / 5040.0)),
            -u * (1.0 / 3.0 - u2 * (1.0 / 30.0 - u2 / 840.0)),
        )
    S = math.sin(u) / u
    return S, (math.cos(u) - S) / u


@numba.njit(cache=True)
def element_equations(
    X: FloatArray,
    h: FloatArray,
    EI: FloatArray,
    c: float,
    f: FloatArray,
    P: float,
    R: FloatArray,
    offset: int,
    J: FloatArray,
    jacobian: bool,
) -> None:
    """R[offset + 6 i + r] = residual r of element i (R flat); J[i] = the derivatives (6, 12)
    of element i's residuals w.r.t. (X_i, X_{i+1}) if ``jacobian``. The formulas of the
    module docstring, element by element; X (n + 1, 6) C-contiguous."""
    f0, f1 = f[0], f[1]
    for i in range(len(h)):
        hi, EIi = h[i], EI[i]
        o = offset + NSTATE * i
        xa, ya, tha, ma, nxa, nya = X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5]
        xb, yb, thb, mb, nxb, nyb = X[i + 1, 0], X[i + 1, 1], X[i + 1, 2], X[i + 1, 3], X[i + 1, 4], X[i + 1, 5]
        dx, dy, dth, dm = xb - xa, yb - ya, thb - tha, mb - ma
        thm, mm = 0.5 * (tha + thb), 0.5 * (ma + mb)
        nxm, nym = 0.5 * (nxa + nxb), 0.5 * (nya + nyb)
        ct, st = math.cos(thm), math.sin(thm)
        sa, ca, sb, cb = math.sin(tha), math.cos(tha), math.sin(thb), math.cos(thb)
        ell = hi * (1.0 + c * (nxm * ct + nym * st)) if c else hi  # ℓ = h (1 + c n̄·t̄)
        l_EI = ell / EIi
        e12 = ell * l_EI / 12.0
        D = (nxa * sa - nya * ca) - (nxb * sb - nyb * cb)  # m'_a − m'_b
        S, dS = _sinc(0.5 * dth)
        C = ell * S
        W = e12 * dm
        g12 = hi * hi / 12.0
        ft = f0 * ct + f1 * st  # f·t̄
        R[o + 0] = dth - (l_EI * mm + e12 * D)
        R[o + 1] = dx - (C * ct + W * st)  # chord V = C t̄ − W ν̄, −ν̄ = (sin, −cos)
        R[o + 2] = dy - (C * st - W * ct)
        R[o + 3] = dm - (nxm * dy - nym * dx) + g12 * dth * ft
        R[o + 4] = nxb - nxa + f0 * hi + P * dy
        R[o + 5] = nyb - nya + f1 * hi - P * dx
        if not jacobian:
            continue
        Ji = J[i]
        Ji[:, :] = 0.0
        Na = nxa * ca + nya * sa
        Nb = nxb * cb + nyb * sb
        # R0 = Δθ − φ
        Ji[0, 2] = -1.0 - e12 * Na
        Ji[0, 8] = 1.0 + e12 * Nb
        Ji[0, 3] = Ji[0, 9] = -0.5 * l_EI
        Ji[0, 4] = -e12 * sa
        Ji[0, 5] = e12 * ca
        Ji[0, 10] = e12 * sb
        Ji[0, 11] = -e12 * cb
        # R1, R2 = Δr − V
        hdS = 0.5 * ell * dS
        vx = 0.5 * (-C * st + W * ct)  # ∂V/∂θ̄ · ½
        vy = 0.5 * (C * ct + W * st)
        Ji[1, 0], Ji[1, 6] = -1.0, 1.0
        Ji[2, 1], Ji[2, 7] = -1.0, 1.0
        Ji[1, 2] = hdS * ct - vx
        Ji[1, 8] = -hdS * ct - vx
        Ji[2, 2] = hdS * st - vy
        Ji[2, 8] = -hdS * st - vy
        Ji[1, 3] = e12 * st
        Ji[1, 9] = -e12 * st
        Ji[2, 3] = -e12 * ct
        Ji[2, 9] = e12 * ct
        # R3 = Δm − n̄ × Δr + (h²Δθ/12) f·t̄
        fn = -f0 * st + f1 * ct
        Ji[3, 3], Ji[3, 9] = -1.0, 1.0
        Ji[3, 0], Ji[3, 6] = -nym, nym
        Ji[3, 1], Ji[3, 7] = nxm, -nxm
        Ji[3, 4] = Ji[3, 10] = -0.5 * dy
        Ji[3, 5] = Ji[3, 11] = 0.5 * dx
        Ji[3, 2] = g12 * (-ft + 0.5 * dth * fn)
        Ji[3, 8] = g12 * (ft + 0.5 * dth * fn)
        # R4, R5 = Δn + f h − P R90(Δr)
        Ji[4, 4], Ji[4, 10] = -1.0, 1.0
        Ji[5, 5], Ji[5, 11] = -1.0, 1.0
        Ji[4, 1], Ji[4, 7] = -P, P
        Ji[5, 0], Ji[5, 6] = P, -P
        if c:
            # extensibility: ℓ depends on θ̄ and n̄ through N̄ = n̄·t̄ (∂ℓ/∂ of θ·, nx·, ny·)
            half = 0.5 * hi * c
            p_l = mm / EIi + ell * D / (6.0 * EIi)
            w_l = ell * dm / (6.0 * EIi)
            r1, r2 = S * ct + w_l * st, S * st - w_l * ct
            for k in range(3):
                dl = half * (-nxm * st + nym * ct if k == 0 else (ct if k == 1 else st))
                for col in ((2, 8), (4, 10), (5, 11))[k]:
                    Ji[0, col] -= p_l * dl
                    Ji[1, col] -= r1 * dl
                    Ji[2, col] -= r2 * dl


def residuals(X: FloatArray, el: ElementData) -> FloatArray:
    """Element residuals R (n, 6): row i holds the six residuals of element i (X (n + 1, 6))."""
    R = np.empty((len(el.h), NSTATE))
    element_equations(
        np.ascontiguousarray(X), el.h, el.EI, el.compliance, el.f, el.P, R.reshape(-1), 0, _NO_JACOBIAN, False
    )
    return R


def jacobian(X: FloatArray, el: ElementData) -> FloatArray:
    """Jacobian blocks J (n, 6, 12): J[i, r, k] = ∂R_r(element i)/∂(X_i, X_{i+1})_k, i.e. the
    element's linearisation A (columns :6) and B (columns 6:) of the module docstring."""
    n = len(el.h)
    J = np.empty((n, NSTATE, 2 * NSTATE))
    element_equations(np.ascontiguousarray(X), el.h, el.EI, el.compliance, el.f, el.P, np.empty(NSTATE * n), 0, J, True)
    return J


_NO_JACOBIAN = np.empty((0, NSTATE, 2 * NSTATE))


def chord_positions(theta: FloatArray, m: FloatArray, el: ElementData) -> FloatArray:
    """Node positions (2, n + 1) from the origin, from node headings and moments (the R1, R2
    relations, inextensible)."""
    S = np.sinc((0.5 / np.pi) * (theta[1:] - theta[:-1]))  # numpy's sinc is sin(πx)/(πx)
    thm = 0.5 * (theta[1:] + theta[:-1])
    W = el.h2_12EI * (m[1:] - m[:-1])
    C = el.h * S
    ct, st = np.cos(thm), np.sin(thm)
    pos = np.empty((2, len(theta)))
    pos[:, 0] = 0.0
    np.cumsum(C * ct + W * st, out=pos[0, 1:])
    np.cumsum(C * st - W * ct, out=pos[1, 1:])
    return pos
