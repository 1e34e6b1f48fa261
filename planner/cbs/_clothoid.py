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
with supports) and is solved by the compiled band LU of :mod:`planner.banded` (sparse LU for
the periodic corner of a closed contour), so each Newton step is O(n). The residual, the
Jacobian and the sampling are compiled loops (numba): at a few points numpy's set-up cost,
not the arithmetic, was the time.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from planner import banded
from planner.cbs._tmm import chord_extent
from planner.errors import ConvergenceError
from planner.types import FloatArray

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
        return _energy(self.kappa, self.lengths)


@numba.njit(cache=True)
def _energy(kappa: FloatArray, lengths: FloatArray) -> float:
    """sum over spans of L (k0^2 + k0 k1 + k1^2) / 3 (span j from point j to point j + 1, cyclic)."""
    n = len(kappa)
    total = 0.0
    for j in range(len(lengths)):
        k0, k1 = kappa[j], kappa[(j + 1) % n]
        total += lengths[j] * (k0 * k0 + k0 * k1 + k1 * k1)
    return total / 3.0


@numba.njit(cache=True)
def _newton_system(
    x: FloatArray,
    points: FloatArray,
    q: int,
    closed: bool,
    scale: float,
    lift: FloatArray,
    a_sp: FloatArray,
    b_sp: FloatArray,
    bc_rows: np.ndarray,
    bc_cols: np.ndarray,
    end_target: FloatArray,
    start_shear: bool,
    end_shear: bool,
    end_vals: FloatArray,
):
    """Residual F, Jacobian values (in :func:`_pattern`'s order) and the points of the current
    iterate ``x`` (see :func:`fit`; ``q`` = 4 with elastic supports, whose ``a_sp``/``b_sp``
    weigh the support rows). Returns (ok, F, values, points, max |F|); ok is False when some
    span's phase exceeds ``_MAX_SPAN_PHASE`` or is not finite.

    The span integrals int cos/sin(phi(t)) t^p dt, p = 0, 1, 2, are composite 8-point
    Gauss-Legendre on equal panels, as many as make the phase change by at most
    ``_PANEL_PHASE`` per panel on the worst span.
    """
    springs = q == 4
    n = points.shape[0]
    nspan = n if closed else n - 1
    size = x.shape[0]
    phi, kap, L = x[0::q], x[1::q], x[q - 1 :: q]
    pts = points.copy()
    if springs:
        for i in range(n):
            pts[i, 0] -= x[q * i + 2] * math.sin(phi[i])
            pts[i, 1] += x[q * i + 2] * math.cos(phi[i])
    F = np.empty(size)
    nv = (25 if springs else 13) * nspan + (n if springs else 0) + len(end_vals)
    v = np.empty(nv)
    max_phase = 0.0
    for j in range(nspan):
        k = (j + 1) % n
        phase = abs(kap[j]) * L[j] + abs(kap[k] - kap[j]) * L[j]
        if not phase <= _MAX_SPAN_PHASE:  # too much, or not finite
            return False, F, v, pts, math.inf
        max_phase = max(max_phase, phase)
    panels = max(1, int(math.ceil(max_phase / _PANEL_PHASE)))
    off = 0 if closed else 1
    residual = 0.0
    jump = np.zeros(n)
    for j in range(nspan):
        k = (j + 1) % n
        k0, k1, Lj = kap[j], kap[k], L[j]
        dk = k1 - k0
        C0 = S0 = C1 = S1 = C2 = S2 = 0.0
        for p in range(panels):
            for g in range(8):
                t = p / panels + _GX[g] / panels
                w = _GW[g] / panels
                ph = phi[j] + Lj * k0 * t + Lj * dk / 2 * (t * t)
                c, sn = math.cos(ph), math.sin(ph)
                C0 += c * w
                S0 += sn * w
                C1 += c * (w * t)
                S1 += sn * (w * t)
                C2 += c * (w * t * t)
                S2 += sn * (w * t * t)
        r1 = off + q * j + (q - 3)
        F[r1] = (Lj * C0 - (pts[k, 0] - pts[j, 0])) / scale
        F[r1 + 1] = (Lj * S0 - (pts[k, 1] - pts[j, 1])) / scale
        F[r1 + 2] = phi[j] + Lj * (k0 + k1) / 2 - phi[k] - lift[j]
        Ls = Lj / scale
        vals = (
            -Ls * S0,
            -Ls * Lj * (S1 - S2 / 2),
            -Ls * Lj * S2 / 2,
            (C0 - Lj * (k0 * S1 + dk * S2 / 2)) / scale,
            Ls * C0,
            Ls * Lj * (C1 - C2 / 2),
            Ls * Lj * C2 / 2,
            (S0 + Lj * (k0 * C1 + dk * C2 / 2)) / scale,
            1.0,
            Lj / 2,
            Lj / 2,
            (k0 + k1) / 2,
            -1.0,
        )
        for e in range(13):
            v[e * nspan + j] = vals[e]
        if springs:
            Q = dk / Lj
            jump[j] += Q
            jump[k] -= Q
            ui, un = x[q * j + 2], x[q * k + 2]
            si, ci, sx, cx = math.sin(phi[j]), math.cos(phi[j]), math.sin(phi[k]), math.cos(phi[k])
            v[j] -= ui * ci / scale  # d P_j / d phi_j
            v[4 * nspan + j] -= ui * si / scale
            g0, g1 = a_sp[j] * scale**2 / Lj, a_sp[k] * scale**2 / Lj
            more = (
                -si / scale,
                un * cx / scale,
                sx / scale,
                ci / scale,
                un * sx / scale,
                -cx / scale,
                g0,
                -g0,
                -g0 * Q,
                -g1,
                g1,
                g1 * Q,
            )
            for e in range(12):
                v[(13 + e) * nspan + j] = more[e]
    tail = 13 * nspan
    if springs:
        for i in range(n):
            F[off + q * i] = a_sp[i] * scale**2 * jump[i] + b_sp[i] * x[q * i + 2]
            v[25 * nspan + i] = b_sp[i]
        tail = 25 * nspan + n
    v[tail:] = end_vals
    if not closed:
        # boundary rows: x[col] - target (clamped, natural) or kappa difference (zero shear)
        for e in range(len(bc_rows)):
            F[bc_rows[e]] = x[bc_cols[e]] - end_target[bc_rows[e]]
        if start_shear:
            F[0] = x[1] - x[1 + q]
        if end_shear:
            F[size - 1] = x[q * (n - 1) + 1] - x[q * (n - 2) + 1]
    for i in range(size):
        a = abs(F[i])
        residual = a if math.isnan(a) or a > residual else residual
    return True, F, v, pts, residual


def fit(
    points: FloatArray,
    phi0: FloatArray,
    kappa0: FloatArray,
    lengths0: FloatArray,
    *,
    closed: bool,
    start: str = "clamped",
    end: str = "clamped",
    turning: int = 0,
    stiffness: FloatArray | None = None,
    offsets0: FloatArray | None = None,
    tol: float = 1e-11,
    max_iter: int = 30,
) -> ClothoidSpline:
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
    q = 4 if springs else 3  # unknowns per point: phi, kappa, [u], L
    n = len(points)
    nspan = n if closed else n - 1
    points = np.ascontiguousarray(points, dtype=float)
    x, scale = _start(points, phi0, kappa0, lengths0, np.zeros(n) if offsets0 is None else offsets0, q, closed)
    size = len(x)
    weights = (np.zeros(0), np.zeros(0))
    if springs:
        khat = np.asarray(stiffness, dtype=float) * scale**3
        fixed = ~np.isfinite(khat)
        kf = np.where(fixed, 0.0, khat)
        # support row a (jump of kappa') scale^2 + b u / scale: a = 1/(1 + k scale^3), b = 1 - a
        a_sp = np.where(fixed, 0.0, 1.0 / (1.0 + kf))
        weights = (a_sp, np.where(fixed, 1.0, kf * a_sp) / scale)
    lift = np.zeros(nspan)
    end_target = np.zeros(size)
    if closed:
        lift[-1] = 2.0 * math.pi * turning
    else:
        if start == "clamped":
            end_target[0] = phi0[0]
        if end == "clamped":
            end_target[-1] = phi0[-1]
    pat = _pattern(n, closed, start, end, springs)
    residual = math.inf
    for it in range(1, max_iter + 1):
        ok, F, v, pts, residual_now = _newton_system(
            x,
            points,
            q,
            closed,
            scale,
            lift,
            *weights,
            pat.bc_rows,
            pat.bc_cols,
            end_target,
            start == "zero_shear",
            end == "zero_shear",
            pat.end_vals,
        )
        if not ok:
            raise ConvergenceError(
                f"clothoid-spline Newton diverged (a span would turn by more than {_MAX_SPAN_PHASE:g} rad)",
                iterations=it - 1,
                residual=residual,
            )
        residual = residual_now
        if residual < tol:
            return ClothoidSpline(
                pts if springs else points,
                x[0::q].copy(),
                x[1::q].copy(),
                x[q - 1 :: q].copy(),
                closed,
                it - 1,
                residual,
                x[2::q].copy() if springs else None,
            )
        if closed:
            A = scipy.sparse.csc_matrix((v, (pat.rows, pat.cols)), shape=(size, size))
            moved = _apply_step(x, scipy.sparse.linalg.spsolve(A, F), q)
        else:
            moved = _band_step(pat.rows, pat.cols, v, F, x, q)
        if not moved:
            raise ConvergenceError("clothoid-spline Newton step is singular", iterations=it, residual=residual)
    raise ConvergenceError("clothoid-spline Newton did not converge", iterations=max_iter, residual=residual)


@dataclass(frozen=True)
class _Pattern:
    """Sparsity pattern of the Newton system (see :func:`_pattern`); arrays are read-only."""

    rows: np.ndarray
    cols: np.ndarray
    bc_rows: np.ndarray  # the open ends' boundary rows (none when closed) ...
    bc_cols: np.ndarray  # ... and the column each of them fixes
    end_vals: np.ndarray  # Jacobian values of the boundary rows, after the span values


@functools.lru_cache(maxsize=32)
def _pattern(n: int, closed: bool, start: str, end: str, springs: bool) -> _Pattern:
    """Row/column indices of every Jacobian entry, in the order :func:`fit` lists the values.

    Per span j three rows (x, y closure, heading); per point a support row when there are
    springs; open ends one boundary row each.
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
        rs = off + q * i_pt  # support row of each point
        cu, cun = q * i_pt + 2, (q * nxt + 2) % size
        rsj, rsn = rs[j], rs[nxt]
        # x/y rows: position offsets of both ends; support rows: Q of each span, u
        rows += [r1, r1, r1, r2, r2, r2, rsj, rsj, rsj, rsn, rsn, rsn, rs]
        cols += [cu[j], cphin, cun, cu[j], cphin, cun, ckn, ck, cL, ckn, ck, cL, cu]
    bc_rows = bc_cols = np.zeros(0, dtype=np.int64)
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
    if not closed:
        assert (r - c).max() <= banded.KL and (c - r).max() <= banded.KU  # the compiled band LU's width
    values = np.concatenate(end_vals) if end_vals else np.zeros(0)
    for a in (r, c, bc_rows, bc_cols, values):
        a.setflags(write=False)
    return _Pattern(r, c, bc_rows, bc_cols, values)


@numba.njit(cache=True)
def _start(
    points: FloatArray,
    phi0: FloatArray,
    kappa0: FloatArray,
    lengths0: FloatArray,
    offsets0: FloatArray,
    q: int,
    closed: bool,
) -> tuple[FloatArray, float]:
    """Newton's starting vector, unknowns per point (phi, kappa, [u,] L), and the longest chord."""
    n = points.shape[0]
    nspan = n if closed else n - 1
    scale = chord_extent(points, closed)[0]
    x = np.empty(q * n if closed else q * n - 1)
    for i in range(n):
        x[q * i], x[q * i + 1] = phi0[i], kappa0[i]
        if q == 4:
            x[q * i + 2] = offsets0[i]
        if i < nspan:
            x[q * i + q - 1] = lengths0[i]
    return x, scale


@numba.njit(cache=True)
def _apply_step(x: FloatArray, step: FloatArray, q: int) -> bool:
    """x -= step, shortened so that no span length more than halves (lengths stay positive);
    False (x unchanged) when the step is not finite."""
    shrink = 0.0
    for i in range(len(step)):
        if not math.isfinite(step[i]):
            return False
        if i % q == q - 1:
            shrink = max(shrink, step[i] / (0.5 * x[i]))
    shrink = max(1.0, shrink)
    for i in range(len(step)):
        x[i] -= step[i] / shrink
    return True


@numba.njit(cache=True)
def _band_step(rows: np.ndarray, cols: np.ndarray, v: FloatArray, F: FloatArray, x: FloatArray, q: int) -> bool:
    """The Newton step of an open spline: solve J step = F, J given by its entries (row, col,
    value; repeats summed) in a band of :mod:`planner.banded`'s width, and apply it
    (:func:`_apply_step`); False when J is singular."""
    size = F.shape[0]
    store = np.zeros((size, banded.WIDTH))
    for e in range(len(v)):
        store[rows[e], cols[e] - rows[e] + banded.KL] += v[e]
    pivots = np.empty(size, dtype=np.int64)
    if banded.factor(store, pivots) != 0:
        return False
    step = F.copy()
    banded.solve(store, pivots, step)
    return _apply_step(x, step, q)


def _end_row(cond: str, phi_c: int, k_c: int, k_other: int) -> tuple[list[int], list[float]]:
    """Boundary row (columns, values): clamped phi, natural kappa, zero shear kappa - kappa'."""
    if cond == "clamped":
        return [phi_c], [1.0]
    if cond == "natural":
        return [k_c], [1.0]
    return [k_c, k_other], [1.0, -1.0]


def sample(spline: ClothoidSpline, max_turn: float = math.pi / 90) -> tuple[FloatArray, ...]:
    """Sample the spline: returns s, x, y, heading, curvature, real-point sample indices.

    Each span is cut into equal arc-length steps turning at most ``max_turn`` rad (to a
    relative 1e-9, so that a span turning by a whole number of steps is not given one more
    by rounding); the real points are samples, so curvature is linear between consecutive
    samples and the piecewise-linear energy rule is exact on them. Positions are integrated
    per step with 3-point Gauss-Legendre: the heading changes by at most ``max_turn`` = d
    within a step, so the rule's error is about d^6 / 2e6 of the step (1e-15 at the default
    2 deg); each span restarts from its exact real point.
    """
    return _sample(np.ascontiguousarray(spline.points, dtype=float), spline.phi, spline.kappa, spline.lengths, max_turn)


@numba.njit(cache=True)
def _sample(points: FloatArray, phi: FloatArray, kap: FloatArray, L: FloatArray, max_turn: float):
    n = points.shape[0]
    nspan = len(L)
    m = np.empty(nspan, dtype=np.int64)
    first = np.zeros(nspan + 1, dtype=np.int64)
    for j in range(nspan):
        k = (j + 1) % n
        steps = max(abs(kap[j]), abs(kap[k])) * L[j] / max_turn
        m[j] = max(1, int(math.ceil(steps - 1e-9 * steps)))
        first[j + 1] = first[j] + m[j]
    total = first[nspan]
    s, x, y = np.empty(total + 1), np.empty(total + 1), np.empty(total + 1)
    heading, curvature = np.empty(total + 1), np.empty(total + 1)
    s[0], x[0], y[0], heading[0], curvature[0] = 0.0, points[0, 0], points[0, 1], phi[0], kap[0]
    cx = cy = 0.0  # running sum of the steps (all spans)
    S = 0.0  # arc length at the span's start
    for j in range(nspan):
        k = (j + 1) % n
        k0, k1 = kap[j], kap[k]
        h = L[j] / m[j]
        dk_ds = (k1 - k0) / L[j]
        bx, by = cx, cy  # the running sum at the span's real point
        for i in range(m[j]):
            sa = i * h
            sc = ss = 0.0
            for g in range(3):
                q = sa + h * _SX[g]
                ph = phi[j] + k0 * q + dk_ds * q * q / 2
                sc += math.cos(ph) * _SW[g]
                ss += math.sin(ph) * _SW[g]
            cx += sc * h
            cy += ss * h
            sb = sa + h
            e = first[j] + i + 1
            x[e] = points[j, 0] + cx - bx
            y[e] = points[j, 1] + cy - by
            s[e] = S + sb
            heading[e] = phi[j] + k0 * sb + dk_ds * sb * sb / 2
            curvature[e] = k0 + dk_ds * sb
        e = first[j + 1]  # the span's end is the next real point, exactly
        x[e], y[e] = points[k, 0], points[k, 1]
        S += L[j]
        s[e] = S
        heading[e] = phi[j] + L[j] * (k0 + k1) / 2
        curvature[e] = k1
    return s, x, y, heading, curvature, first
