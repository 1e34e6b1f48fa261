"""Exact limit of the corotational beam spline: the G2 piecewise-clothoid spline.

Between two real points the converged CBS carries a constant transverse force Q (eq. 6,
Q is continuous through imaginary points), so its moment - the curvature - is linear in
arc length: in the limit of infinitely many imaginary points each span is a clothoid
(Cornu spiral) and the spline is G2 (heading and curvature continuous at the real
points, eqs. 9-10). This module solves that limit exactly, starting from a converged
CBS, by Newton's method on

    per span j (P_j -> P_{j+1}, start heading phi_j, curvatures kappa_j -> kappa_{j+1}, length L_j):
        L_j * int_0^1 cos(phi_j(t)) dt = x_{j+1} - x_j
        L_j * int_0^1 sin(phi_j(t)) dt = y_{j+1} - y_j
        phi_j + L_j (kappa_j + kappa_{j+1}) / 2 = phi_{j+1}
    with phi_j(t) = phi_j + L_j kappa_j t + L_j (kappa_{j+1} - kappa_j) t^2 / 2,

plus one condition per open end (clamped: phi = heading; natural: kappa = 0; zero shear:
d kappa/ds = 0) or, for a closed contour, periodicity with heading advancing by
2 pi * (turning number). With elastic supports (approximation mode) each real point also
has an unknown normal offset u_i from its measured position, P_i = measured_i + u_i n_i,
and one more equation, the jump of the transverse force d kappa/ds = -k_i u_i (seed eq. 11
with P = -k W).

The integrals are composite 8-point Gauss-Legendre (panels are chosen so the phase
changes by at most 1.5 rad per panel: error < 1e-14). Unknowns are ordered per point
(phi_i, kappa_i, [u_i,] L_i): the Jacobian is banded (at most 3 sub- and 4 super-diagonals, 5 and 5
with supports) and is solved by LAPACK ``gbsv`` (sparse LU for the periodic corner of a
closed contour), so each Newton step is O(n).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
import scipy.sparse
import scipy.sparse.linalg

from .errors import ConvergenceError
from .geometry import FloatArray

_GX, _GW = np.polynomial.legendre.leggauss(8)
_GX, _GW = 0.5 * (_GX + 1.0), 0.5 * _GW
_SX, _SW = np.polynomial.legendre.leggauss(3)
_SX, _SW = 0.5 * (_SX + 1.0), 0.5 * _SW
_PANEL_PHASE = 1.5
#: A span whose heading would sweep more than this (rad) means Newton is running away.
_MAX_SPAN_PHASE = 100.0


@dataclass(frozen=True)
class ClothoidSpline:
    """Piecewise clothoid through ``points``: headings/curvatures at points, span lengths.

    With elastic supports ``points`` are the fitted positions and ``offsets`` their normal
    offsets u from the measured ones (``None`` when interpolating).
    """

    points: FloatArray
    phi: FloatArray
    kappa: FloatArray
    lengths: FloatArray
    closed: bool
    iterations: int
    residual: float
    offsets: FloatArray | None = None

    @property
    def bending_energy(self) -> float:
        """Exact int kappa^2 ds = sum L (k0^2 + k0 k1 + k1^2) / 3."""
        k0 = self.kappa[: len(self.lengths)]
        k1 = np.concatenate((self.kappa[1:], self.kappa[:1])) if self.closed else self.kappa[1:]
        return float(np.sum(self.lengths * (k0 * k0 + k0 * k1 + k1 * k1)) / 3.0)


@functools.lru_cache(maxsize=64)
def _quadrature(panels: int) -> tuple[FloatArray, FloatArray]:
    """Composite 8-point Gauss-Legendre on [0, 1]: nodes t and the weight columns w, w t, w t^2."""
    edges = np.arange(panels)[:, None] / panels
    t = (edges + _GX[None, :] / panels).ravel()
    w = np.tile(_GW / panels, panels)
    return t, np.column_stack([w, w * t, w * t * t])


def _span_terms(phi: FloatArray, k0: FloatArray, k1: FloatArray, L: FloatArray):
    """Moments int cos/sin(phi(t)) t^p dt, p = 0, 1, 2, for every span (None when some
    span's phase exceeds ``_MAX_SPAN_PHASE`` or is not finite)."""
    dk = k1 - k0
    max_phase = float((np.abs(k0) * L + np.abs(dk) * L).max())
    if not max_phase <= _MAX_SPAN_PHASE:
        return None
    t, weights = _quadrature(max(1, int(math.ceil(max_phase / _PANEL_PHASE))))
    ph = phi[:, None] + (L * k0)[:, None] * t + (L * dk / 2)[:, None] * (t * t)
    cw, sw = np.cos(ph) @ weights, np.sin(ph) @ weights
    return cw[:, 0], sw[:, 0], cw[:, 1], sw[:, 1], cw[:, 2], sw[:, 2]


def fit(points: FloatArray, phi0: FloatArray, kappa0: FloatArray, lengths0: FloatArray, *,
        closed: bool, start: str = "clamped", end: str = "clamped",
        turning: int = 0, stiffness: FloatArray | None = None, offsets0: FloatArray | None = None,
        tol: float = 1e-11, max_iter: int = 30) -> ClothoidSpline:
    """Newton solve of the G2 clothoid spline from an initial guess (a converged CBS).

    ``phi0`` (n,) unwrapped headings at the points (for clamped ends ``phi0[0]`` and
    ``phi0[-1]`` are the prescribed headings, kept fixed), ``kappa0`` (n,) curvatures,
    ``lengths0`` (spans,) span arc lengths. ``turning``: for a closed contour, the heading
    gain over the loop in units of 2 pi. ``tol`` bounds the final residual (positions
    relative to the longest chord, headings in rad). Raises :class:`ConvergenceError`
    when Newton stalls.

    Elastic supports (``stiffness`` (n,), ``inf`` = fixed; ``offsets0`` (n,) starting
    offsets): ``points`` are the measured positions; the curve passes through
    ``points + u n(phi)`` (n the CCW normal) and at each point the transverse force
    d kappa/ds jumps by the support force, ``kappa'(s+) - kappa'(s-) = -k u`` (zero outside
    an open end) - the limit of the CBS spring support (seed eq. 11 with P = -k W).
    """
    springs = stiffness is not None
    q = 4 if springs else 3                       # unknowns per point: phi, kappa, [u], L
    n = len(points)
    nspan = n if closed else n - 1
    nxt = (np.arange(nspan) + 1) % n
    d0 = points[nxt] - points[:nspan]
    scale = float(np.max(np.hypot(d0[:, 0], d0[:, 1])))
    size = q * n if closed else q * n - 1
    x = np.empty(size)
    x[0::q], x[1::q] = phi0, kappa0
    x[q - 1::q] = lengths0
    if springs:
        x[2::q] = 0.0 if offsets0 is None else offsets0
        khat = np.asarray(stiffness, dtype=float) * scale**3
        fixed = ~np.isfinite(khat)
        kf = np.where(fixed, 0.0, khat)
        # support row a (jump of kappa') scale^2 + b u / scale: a = 1/(1 + k scale^3), b = 1 - a
        a_sp = np.where(fixed, 0.0, 1.0 / (1.0 + kf))
        b_sp = np.where(fixed, 1.0, kf * a_sp) / scale
    lift = np.zeros(nspan)
    if closed:
        lift[-1] = 2.0 * math.pi * turning
    pat = _pattern(n, closed, start, end, springs)
    r1, r2, r3, rs, j = pat.r1, pat.r2, pat.r3, pat.rs, pat.j
    ones = np.ones(nspan)
    if not closed:
        end_target = np.zeros(size)
        if start == "clamped":
            end_target[0] = phi0[0]
        if end == "clamped":
            end_target[-1] = phi0[-1]
    residual = math.inf
    for it in range(1, max_iter + 1):
        phi, kap, L = x[0::q], x[1::q], x[q - 1::q]
        k0, k1 = kap[:nspan], kap[nxt]
        if springs:
            u = x[2::q]
            sn, cn = np.sin(phi), np.cos(phi)
            pts = points + u[:, None] * np.column_stack([-sn, cn])
            d = pts[nxt] - pts[:nspan]
        else:
            d = d0
        terms = _span_terms(phi[:nspan], k0, k1, L)
        if terms is None:
            raise ConvergenceError(f"clothoid-spline Newton diverged (a span would turn by more than "
                                   f"{_MAX_SPAN_PHASE:g} rad)", iterations=it - 1, residual=residual)
        C0, S0, C1, S1, C2, S2 = terms
        dk = k1 - k0
        F = np.empty(size)
        F[r1] = (L * C0 - d[:, 0]) / scale
        F[r2] = (L * S0 - d[:, 1]) / scale
        F[r3] = phi[:nspan] + L * (k0 + k1) / 2 - phi[nxt] - lift
        if springs:
            Q = dk / L
            jump = np.zeros(n)
            jump[:nspan] += Q
            jump[nxt] -= Q
            F[rs] = a_sp * scale**2 * jump + b_sp * u
        if not closed:
            # boundary rows: x[col] - target (clamped, natural) or kappa difference (zero shear)
            F[pat.bc_rows] = x[pat.bc_cols] - end_target[pat.bc_rows]
            if start == "zero_shear":
                F[0] = x[1] - x[1 + q]
            if end == "zero_shear":
                F[-1] = x[q * (n - 1) + 1] - x[q * (n - 2) + 1]
        residual = float(np.abs(F).max())
        if residual < tol:
            return ClothoidSpline(pts.copy() if springs else points, x[0::q].copy(), x[1::q].copy(),
                                  x[q - 1::q].copy(), closed, it - 1, residual,
                                  x[2::q].copy() if springs else None)
        Ls = L / scale
        vals = [-Ls * S0, -Ls * L * (S1 - S2 / 2), -Ls * L * S2 / 2,
                (C0 - L * (k0 * S1 + dk * S2 / 2)) / scale,
                Ls * C0, Ls * L * (C1 - C2 / 2), Ls * L * C2 / 2,
                (S0 + L * (k0 * C1 + dk * C2 / 2)) / scale,
                ones, L / 2, L / 2, (k0 + k1) / 2, -ones]
        if springs:
            ui, un = u[:nspan], u[nxt]
            si, ci, sx, cx = sn[:nspan], cn[:nspan], sn[nxt], cn[nxt]
            vals[0] = vals[0] - ui * ci / scale     # d P_j / d phi_j
            vals[4] = vals[4] - ui * si / scale
            g0, g1 = a_sp[j] * scale**2 / L, a_sp[nxt] * scale**2 / L
            vals += [-si / scale, un * cx / scale, sx / scale,
                     ci / scale, un * sx / scale, -cx / scale,
                     g0, -g0, -g0 * Q, -g1, g1, g1 * Q, b_sp]
        v = np.concatenate(vals if closed else vals + pat.end_vals)
        step = _solve(pat.rows, pat.cols, v, F, size, pat.band)
        if not np.isfinite(step).all():
            raise ConvergenceError("clothoid-spline Newton step is singular", iterations=it,
                                   residual=residual)
        # Keep span lengths positive: at most halve any length in one step.
        dl = step[q - 1::q]
        shrink = float((dl / (0.5 * L)).max(initial=0.0))
        x -= step / max(1.0, shrink)
    raise ConvergenceError("clothoid-spline Newton did not converge", iterations=max_iter,
                           residual=residual)


@dataclass(frozen=True)
class _Pattern:
    """Sparsity pattern of the Newton system (see :func:`_pattern`); arrays are read-only."""

    rows: np.ndarray
    cols: np.ndarray
    r1: np.ndarray
    r2: np.ndarray
    r3: np.ndarray
    rs: np.ndarray | None
    j: np.ndarray
    band: tuple[int, int, np.ndarray] | None
    bc_rows: np.ndarray | None
    bc_cols: np.ndarray | None
    end_vals: list[np.ndarray]


@functools.lru_cache(maxsize=32)
def _pattern(n: int, closed: bool, start: str, end: str, springs: bool) -> _Pattern:
    """Row/column indices of every Jacobian entry, in the order :func:`fit` lists the values.

    Per span j three rows (x, y closure, heading); per point a support row when there are
    springs; open ends one boundary row each. ``band`` = (kl, ku, flat index into LAPACK
    band storage) for the open (banded) case.
    """
    q = 4 if springs else 3
    nspan = n if closed else n - 1
    size = q * n if closed else q * n - 1
    nxt = (np.arange(nspan) + 1) % n
    off = 0 if closed else 1
    j = np.arange(nspan)
    r1 = off + q * j + (q - 3)
    r2, r3 = r1 + 1, r1 + 2
    cphi, ck, cL = q * j, q * j + 1, q * j + q - 1
    cphin, ckn = (q * nxt) % size, (q * nxt + 1) % size
    rows = [r1, r1, r1, r1, r2, r2, r2, r2, r3, r3, r3, r3, r3]
    cols = [cphi, ck, ckn, cL, cphi, ck, ckn, cL, cphi, ck, ckn, cL, cphin]
    rs = None
    if springs:
        i_pt = np.arange(n)
        rs = off + q * i_pt                       # support row of each point
        cu, cun = q * i_pt + 2, (q * nxt + 2) % size
        rsj, rsn = rs[j], rs[nxt]
        # x/y rows: position offsets of both ends; support rows: Q of each span, u
        rows += [r1, r1, r1, r2, r2, r2, rsj, rsj, rsj, rsn, rsn, rsn, rs]
        cols += [cu[j], cphin, cun, cu[j], cphin, cun, ckn, ck, cL, ckn, ck, cL, cu]
    bc_rows = bc_cols = None
    end_vals: list[np.ndarray] = []
    if not closed:
        cs, vs = _end_row(start, 0, 1, 1 + q)
        ce, ve = _end_row(end, q * (n - 1), q * (n - 1) + 1, q * (n - 2) + 1)
        rows += [np.zeros(len(cs), dtype=int), np.full(len(ce), size - 1)]
        cols += [np.array(cs), np.array(ce)]
        end_vals = [np.array(vs, dtype=float), np.array(ve, dtype=float)]
        bc_rows = np.array([0, size - 1])
        bc_cols = np.array([cs[0], ce[0]])
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    band = None
    if not closed:
        kl, ku = int((r - c).max()), int((c - r).max())
        band = (kl, ku, (kl + ku + r - c) * size + c)
    arrays = [r, c, r1, r2, r3, j, *end_vals] + ([rs] if rs is not None else []) + \
        ([bc_rows, bc_cols, band[2]] if band is not None else [])
    for a in arrays:
        a.setflags(write=False)
    return _Pattern(r, c, r1, r2, r3, rs, j, band, bc_rows, bc_cols, end_vals)


def _solve(r, c, v, F, size, band):
    """Newton system: LAPACK banded gbsv when open (``band`` = (kl, ku, flat index)), sparse
    LU when periodic. Repeated (row, col) entries are summed."""
    if band is None:
        A = scipy.sparse.csc_matrix((v, (r, c)), shape=(size, size))
        return scipy.sparse.linalg.spsolve(A, F)
    kl, ku, flat = band
    ab = np.bincount(flat, weights=v, minlength=(2 * kl + ku + 1) * size).reshape(2 * kl + ku + 1, size)
    _, _, step, info = scipy.linalg.lapack.dgbsv(kl, ku, ab, F)
    return step if info == 0 else np.full(size, np.nan)


def _end_row(cond: str, phi_c: int, k_c: int, k_other: int) -> tuple[list[int], list[float]]:
    """Boundary row (columns, values): clamped phi, natural kappa, zero shear kappa - kappa'."""
    if cond == "clamped":
        return [phi_c], [1.0]
    if cond == "natural":
        return [k_c], [1.0]
    return [k_c, k_other], [1.0, -1.0]


def sample(spline: ClothoidSpline, max_turn: float = math.pi / 90) -> tuple[FloatArray, ...]:
    """Sample the spline: returns s, x, y, heading, curvature, real-point sample indices.

    Each span is cut into equal arc-length steps turning at most ``max_turn`` rad; the
    real points are samples, so curvature is linear between consecutive samples and the
    piecewise-linear energy rule is exact on them. Positions are integrated per step with
    3-point Gauss-Legendre: the heading changes by at most ``max_turn`` = d within a step,
    so the rule's error is about d^6 / 2e6 of the step (1e-15 at the default 2 deg); each
    span restarts from its exact real point.
    """
    n = len(spline.points)
    nspan = len(spline.lengths)
    nxt = (np.arange(nspan) + 1) % n
    phi, kap, L = spline.phi, spline.kappa, spline.lengths
    k0, k1 = kap[:nspan], kap[nxt]
    m = np.maximum(1, np.ceil(np.maximum(np.abs(k0), np.abs(k1)) * L / max_turn)).astype(int)
    total = int(m.sum())
    span = np.repeat(np.arange(nspan), m)
    first = np.concatenate(([0], m.cumsum()))
    k_in = np.arange(total) - first[span]
    h = (L / m)[span]
    sa = k_in * h
    dk_ds = ((k1 - k0) / L)[span]
    q = sa[:, None] + h[:, None] * _SX[None, :]
    ph = phi[span][:, None] + k0[span][:, None] * q + dk_ds[:, None] * q * q / 2
    # positions as complex numbers (the matrix products stay real: complex gemv is slow here)
    cz = (((np.cos(ph) @ _SW) + 1j * (np.sin(ph) @ _SW)) * h).cumsum()
    # Restart the running sum at each span's real point so errors never accumulate.
    pc = spline.points[:, 0] + 1j * spline.points[:, 1]
    pz = pc[span] + cz - np.concatenate(([0.0], cz))[first[span]]
    pz[first[1:] - 1] = pc[nxt]
    sb = sa + h
    x = np.concatenate(([pc[0].real], pz.real))
    y = np.concatenate(([pc[0].imag], pz.imag))
    S = np.concatenate(([0.0], L.cumsum()))
    s = np.concatenate(([0.0], S[span] + sb))
    s[first[1:]] = S[1:]
    heading = np.concatenate(([phi[0]], phi[span] + k0[span] * sb + dk_ds * sb * sb / 2))
    curvature = np.concatenate(([k0[0]], k0[span] + dk_ds * sb))
    heading[first[1:]] = phi[:nspan] + L * (k0 + k1) / 2
    curvature[first[1:]] = k1
    return s, x, y, heading, curvature, first
