"""One linearised transfer-matrix step of the corotational beam spline (CBS).

Seed ``000_dc2dcba210429c17.txt``, "Short introduction to CBS", eqs. (4)-(16).

Conventions (ours, not the paper's clockwise ones; the equations are unchanged because
the deformational angle ``theta`` and the misalignment ``psi`` are counted in the same
sense):

* the local normal of a section is its tangent rotated **counter-clockwise**; ``W`` is the
  displacement along it, ``theta = dW/ds`` the deformational rotation (CCW positive),
  ``M = d theta/ds`` the bending moment (EI = 1, so M is the linear-beam curvature, positive
  when the curve turns left) and ``Q = dM/ds`` the transverse force;
* ``psi_m`` is the CCW angle from section ``m-1`` to section ``m``, from ``atan2(cross, dot)``
  (eq. 5), so every quadrant, including |psi| near pi, is right.

Field transfer matrix (7): ``p(s) = exp(s N)`` with N the 4x4 shift matrix, hence
``p(a) p(b) = p(a + b)``. An imaginary point adds ``C = (0, -psi, 0, 0)`` (eq. 14), so the
chain "section, imaginary point, section, ..." between two real points collapses (eq. 16)
into one field matrix over the span length ``L`` plus the free terms

    D = p(L) ... = ( -sum psi_k (L - s_k),  -sum psi_k,  0,  0 ),

with ``s_k`` the position of imaginary point k inside the span. Q is continuous through
imaginary points, so M is linear over a whole span and the only unknowns left are the
displacement ``w_i`` and the moment ``M_i`` at each real point (the "three-moment"
reduction the seed mentions). Per real point i two equations remain:

* tangent continuity (eq. 9):  ``a_i - b_{i-1} + psi_i = 0`` with the span start/end angles
  ``a_j = (w_{j+1} - w_j + G_j)/L_j - L_j (2 M_j + M_{j+1})/6`` and
  ``b_j = (w_{j+1} - w_j)/L_j - H_j + L_j (M_j + 2 M_{j+1})/6``, where
  ``G_j = sum psi_k (L_j - s_k)``, ``H_j = sum psi_k s_k / L_j``;
* support (eqs. 11-12): ``w_i = 0`` (interpolation) or, on an elastic support of stiffness
  k (force ``-k W``), ``Q_i - Q_{i-1} + k_i w_i = -k_i d_i`` with ``Q_j = (M_{j+1} - M_j)/L_j``
  and ``d_i`` the offset the real point already has from its measured position.

Interpolating (every w_i = 0) leaves the tangent rows alone: tridiagonal in M, solved by
LAPACK gtsv's algorithm (Sherman-Morrison for the periodic corners of a closed polygon). With
springs the unknowns are ordered ``(w_0, M_0, w_1, M_1, ...)``, rows ``(support_0,
tangent_0, ...)``: banded with 3 sub- and 3 super-diagonals (plus the periodic corners when
closed), solved by sparse LU. Both are O(n). The geometry before the solve and the fields
after it are compiled loops (numba): at the sizes of a few real points array set-up, not
arithmetic, was the cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from planner.types import FloatArray

#: End conditions accepted at an open end.
END_CONDITIONS = ("clamped", "natural", "zero_shear")


@numba.njit(cache=True)
def chord_extent(xy: FloatArray, closed: bool) -> tuple[float, float]:
    """Longest and total chord between consecutive points (the closing one too when closed)."""
    n = xy.shape[0]
    longest = total = 0.0
    for j in range(n if closed else n - 1):
        k = (j + 1) % n
        c = math.hypot(xy[k, 0] - xy[j, 0], xy[k, 1] - xy[j, 1])
        longest = max(longest, c)
        total += c
    return longest, total


@dataclass(frozen=True)
class Polygon:
    """Control polygon: vertices (real and imaginary) and their kinds.

    ``xy`` (P, 2) vertices in order; ``real`` (P,) mask; vertex 0 is always real. For a
    closed polygon the last vertex joins vertex 0 (it is not repeated).
    """

    xy: FloatArray
    real: np.ndarray
    closed: bool

    @property
    def sections(self) -> FloatArray:
        """Section vectors l_m = A_{m+1} - A_m (eq. 4), shape (P-1, 2) or (P, 2) closed."""
        if self.closed:
            return np.roll(self.xy, -1, axis=0) - self.xy
        return self.xy[1:] - self.xy[:-1]


@dataclass(frozen=True)
class StepResult:
    """What one linear step computed on a polygon (all in the current local frames).

    Per vertex: ``W`` displacement along ``normal`` (the bisector of the adjacent section
    normals), ``theta_in``/``theta_out`` the deformational angle at the end of the section
    before / the start of the section after, ``M`` the moment. Per section: ``length``,
    ``direction`` (angle of the chord), ``theta_start``/``theta_end`` and ``W_mid``
    and ``Q`` (constant transverse force), so inside section m, at distance x from its start,
    ``W(x) = W_m + theta_start_m x + M_m x^2/2 + Q_m x^3/6``. Per real point: ``w``, ``M_real``.
    """

    W: FloatArray
    normal: FloatArray
    theta_in: FloatArray
    theta_out: FloatArray
    M: FloatArray
    length: FloatArray
    direction: FloatArray
    theta_start: FloatArray
    theta_end: FloatArray
    Q: FloatArray
    w: FloatArray
    M_real: FloatArray


@dataclass(frozen=True)
class EndSpec:
    """Boundary conditions of an open polygon: condition name and, if clamped, heading (rad)."""

    start: str
    end: str
    start_heading: float | None
    end_heading: float | None


@numba.njit(cache=True)
def real_indices(real: np.ndarray) -> np.ndarray:
    """Indices (int64, ascending) of the real points among the polygon's vertices ``real``
    (bool per vertex)."""
    count = 0
    for v in range(len(real)):
        count += 1 if real[v] else 0
    ridx = np.empty(count, dtype=np.int64)
    count = 0
    for v in range(len(real)):
        if real[v]:
            ridx[count] = v
            count += 1
    return ridx


@numba.njit(cache=True, inline="always")
def wrap(a: float) -> float:
    """``a`` wrapped to (-pi, pi]: :func:`planner.geometry.wrap_angle` for compiled code."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@numba.njit(cache=True, inline="always")
def turn(tx0: float, ty0: float, tx1: float, ty1: float) -> float:
    """CCW angle (rad) from unit vector t0 to unit vector t1 (eq. 5, quadrant-safe)."""
    return math.atan2(tx0 * ty1 - ty0 * tx1, tx0 * tx1 + ty0 * ty1)


def linear_step(
    poly: Polygon, ends: EndSpec | None, stiffness: FloatArray, offset: FloatArray, fixed: bool | None = None
) -> StepResult:
    """Solve the linear CBS problem (eqs. 7-16) on ``poly`` once.

    ``stiffness`` (n_real,) support stiffness, ``inf`` for a fixed (interpolated) point;
    ``offset`` (n_real,) normal offset of each real vertex from its measured position
    (zero in interpolation). ``ends`` is ``None`` for a closed polygon. ``fixed``: whether
    every stiffness is ``inf`` (found from ``stiffness`` when None). Raises
    ``numpy.linalg.LinAlgError`` when the system is singular.
    """
    xy, real, closed = np.ascontiguousarray(poly.xy, dtype=float), poly.real, poly.closed
    ends_code = (
        (0, 0, 0.0, 0.0)
        if ends is None
        else (
            END_CONDITIONS.index(ends.start),
            END_CONDITIONS.index(ends.end),
            0.0 if ends.start_heading is None else ends.start_heading,
            0.0 if ends.end_heading is None else ends.end_heading,
        )
    )
    if fixed if fixed is not None else np.isinf(stiffness).all():
        ok, per_vertex, normal, per_section, per_real = _fixed_step(xy, real, closed, *ends_code)
        if not ok:
            raise np.linalg.LinAlgError("singular CBS system")
        W, theta_in, theta_out, M = per_vertex
        length, direction, theta_start, theta_end, Qs = per_section
        return StepResult(W, normal, theta_in, theta_out, M, length, direction, theta_start, theta_end, Qs, *per_real)
    length, tan, direction, psi, ridx, L, G, H, sec_span, s_loc, psi_i = _geometry(xy, real, closed)
    lo, di, up, rhs, *wcoef = _tangent_rows(L, G, H, psi[ridx], closed, *ends_code, direction)
    w, Mr = _spring_system(len(ridx), L, lo, di, up, rhs, wcoef, closed, stiffness, offset)
    if not (np.all(np.isfinite(Mr)) and np.all(np.isfinite(w))):
        raise np.linalg.LinAlgError("singular CBS system")
    W, M, theta_in, theta_out, theta_start, theta_end, Qs = _fields(
        len(xy), closed, ridx, L, G, w, Mr, length, sec_span, s_loc, psi_i
    )
    return StepResult(
        W, vertex_normals(tan, closed), theta_in, theta_out, M, length, direction, theta_start, theta_end, Qs, w, Mr
    )


@numba.njit(cache=True)
def _fixed_step(xy: FloatArray, real: np.ndarray, closed: bool, start: int, end: int, h0: float, h1: float):
    """:func:`linear_step` when every real point is fixed (w = 0): the tangent rows alone, a
    tridiagonal system in M. Returns (ok: False when it is singular, rows W, theta_in,
    theta_out, M per vertex, the vertex normals, rows length, direction, theta_start,
    theta_end, Q per section, rows w, M per real point) - four arrays, not twelve: every
    array handed back to Python costs about a microsecond."""
    length, tan, direction, psi, ridx, L, G, H, sec_span, s_loc, psi_i = _geometry(xy, real, closed)
    n = len(ridx)
    psi_R = np.empty(n)
    for i in range(n):
        psi_R[i] = psi[ridx[i]]
    lo, di, up, rhs, _, _, _ = _tangent_rows(L, G, H, psi_R, closed, start, end, h0, h1, direction)
    per_real = np.zeros((2, n))
    per_real[1] = _solve_moments(lo, di, up, rhs, closed)
    ok = True
    for value in per_real[1]:
        ok = ok and math.isfinite(value)
    W, M, theta_in, theta_out, theta_start, theta_end, Qs = _fields(
        len(xy), closed, ridx, L, G, per_real[0], per_real[1], length, sec_span, s_loc, psi_i
    )
    per_vertex = np.empty((4, len(xy)))
    per_vertex[0], per_vertex[1], per_vertex[2], per_vertex[3] = W, theta_in, theta_out, M
    per_section = np.empty((5, len(length)))
    per_section[0], per_section[1], per_section[2], per_section[3], per_section[4] = (
        length,
        direction,
        theta_start,
        theta_end,
        Qs,
    )
    return ok, per_vertex, vertex_normals(tan, closed), per_section, per_real


@numba.njit(cache=True)
def _geometry(xy: FloatArray, real: np.ndarray, closed: bool):
    """Sections (length, unit tangent, direction), psi at each vertex (eq. 5: the CCW angle
    from the section before to the one after, quadrant-safe; 0 at open ends), the real
    vertices ``ridx``, span lengths L and the imaginary-point sums G, H of each span, and per
    section its span, its start inside the span and the psi at its start (0 at a real point)."""
    P = xy.shape[0]
    nsec = P if closed else P - 1
    length = np.empty(nsec)
    tan = np.empty((nsec, 2))
    direction = np.empty(nsec)
    for m in range(nsec):
        k = (m + 1) % P
        sx, sy = xy[k, 0] - xy[m, 0], xy[k, 1] - xy[m, 1]
        length[m] = math.hypot(sx, sy)
        tan[m, 0], tan[m, 1] = sx / length[m], sy / length[m]
        direction[m] = math.atan2(tan[m, 1], tan[m, 0])
    psi = np.zeros(P)
    for v in range(P if closed else P - 1):
        if closed or v > 0:
            a, b = (v - 1) % nsec, v
            psi[v] = turn(tan[a, 0], tan[a, 1], tan[b, 0], tan[b, 1])
    ridx = real_indices(real)
    n = len(ridx)
    nspan = n if closed else n - 1
    S = np.empty(nsec + 1)  # vertex arc positions along the polygon
    S[0] = 0.0
    for m in range(nsec):
        S[m + 1] = S[m] + length[m]
    L = np.empty(nspan)  # span j: ridx[j] -> ridx[j + 1] (or P)
    for j in range(nspan):
        L[j] = S[ridx[j + 1] if j + 1 < n else P] - S[ridx[j]]
    sec_span = np.empty(nsec, dtype=np.int64)
    s_loc = np.empty(nsec)
    psi_i = np.empty(nsec)
    G = np.zeros(nspan)
    Psi = np.zeros(nspan)
    span = -1
    for m in range(nsec):
        if real[m]:
            span += 1
        sec_span[m] = span
        s_loc[m] = S[m] - S[ridx[span]]
        psi_i[m] = 0.0 if real[m] else psi[m]
        G[span] += psi_i[m] * (L[span] - s_loc[m])
        Psi[span] += psi_i[m]
    H = np.empty(nspan)
    for j in range(nspan):
        H[j] = Psi[j] - G[j] / L[j]
    return length, tan, direction, psi, ridx, L, G, H, sec_span, s_loc, psi_i


@numba.njit(cache=True)
def _fields(
    P: int,
    closed: bool,
    ridx: np.ndarray,
    L: FloatArray,
    G: FloatArray,
    w: FloatArray,
    Mr: FloatArray,
    length: FloatArray,
    sec_span: np.ndarray,
    s_loc: FloatArray,
    psi_i: FloatArray,
):
    """W, M, theta_in, theta_out per vertex and theta_start, theta_end, Q per section from the
    real points' (w, M): inside a span M is linear, and W, theta jump by the imaginary points' psi."""
    n = len(ridx)
    nspan = len(L)
    nsec = len(length)
    Q = np.empty(nspan)
    a = np.empty(nspan)
    for j in range(nspan):
        jn = (j + 1) % n
        Q[j] = (Mr[jn] - Mr[j]) / L[j]
        a[j] = (w[jn] - w[j] + G[j]) / L[j] - L[j] * (2 * Mr[j] + Mr[jn]) / 6
    W = np.empty(P)
    M = np.empty(P)
    theta_out = np.empty(P)
    theta_in = np.empty(P)
    theta_start = np.empty(nsec)
    theta_end = np.empty(nsec)
    Qs = np.empty(nsec)
    c1 = c2 = 0.0  # running sums of psi and psi s over the polygon
    b1 = b2 = 0.0  # ... at the span's real point
    M_last = 0.0
    for m in range(nsec):
        c1 += psi_i[m]
        c2 += psi_i[m] * s_loc[m]
        sp = sec_span[m]
        if m == ridx[sp]:
            b1, b2 = c1, c2
        cpsi, cpsis = c1 - b1, c2 - b2
        ws, as_, Ms, Qm = w[sp], a[sp], Mr[sp], Q[sp]
        s = s_loc[m]
        W[m] = ws + as_ * s + Ms * s**2 / 2 + Qm * s**3 / 6 - (s * cpsi - cpsis)
        theta_start[m] = as_ + Ms * s + Qm * s**2 / 2 - cpsi
        M[m] = Ms + Qm * s
        s = s_loc[m] + length[m]
        theta_end[m] = as_ + Ms * s + Qm * s**2 / 2 - cpsi
        M_last = Ms + Qm * s
        theta_out[m] = theta_start[m]
        Qs[m] = Qm
    if closed:
        for m in range(P):
            theta_in[m] = theta_end[(m - 1) % nsec]
    else:
        W[P - 1] = w[n - 1]
        M[P - 1] = M_last
        theta_out[P - 1] = theta_end[nsec - 1]
        theta_in[0] = theta_start[0]
        for m in range(nsec):
            theta_in[m + 1] = theta_end[m]
    for i in range(n):
        W[ridx[i]] = w[i]
    return W, M, theta_in, theta_out, theta_start, theta_end, Qs


@numba.njit(cache=True)
def vertex_normals(tan: FloatArray, closed: bool) -> FloatArray:
    """Unit normal at each vertex: bisector of the adjacent sections' CCW normals.

    Open ends use their single section's normal; where |psi| -> pi the bisector
    degenerates and the following section's normal is used.
    """
    nsec = tan.shape[0]
    P = nsec if closed else nsec + 1
    out = np.empty((P, 2))
    for v in range(P):
        after = v if v < nsec else nsec - 1  # the section after (or the last one)
        ax, ay = -tan[after, 1], tan[after, 0]
        if closed or 0 < v < nsec:
            b = (v - 1) % nsec
            bx, by = ax - tan[b, 1], ay + tan[b, 0]
        else:
            bx, by = ax, ay
        bl = math.hypot(bx, by)
        if bl < 1e-9:
            bx, by, bl = ax, ay, 1.0
        out[v, 0], out[v, 1] = bx / bl, by / bl
    return out


@numba.njit(cache=True)
def _tangent_rows(
    L: FloatArray,
    G: FloatArray,
    H: FloatArray,
    psi_R: FloatArray,
    closed: bool,
    start: int,
    end: int,
    h0: float,
    h1: float,
    direction: FloatArray,
):
    """Tangent-continuity (and end) rows: M coefficients (lo, di, up), rhs, w coefficients.

    Row i reads ``lo_i M_{i-1} + di_i M_i + up_i M_{i+1} + wl_i w_{i-1} + wd_i w_i + wu_i w_{i+1}
    = rhs_i`` (indices cyclic when closed; ``lo_0``/``up_{n-1}`` are the periodic corners).
    ``start``/``end``: codes of the open ends' conditions (index in :data:`END_CONDITIONS`),
    ``h0``/``h1`` the clamped headings (rad; unused otherwise).
    """
    n = len(psi_R)
    nL = len(L)
    lo, di, up = np.empty(n), np.empty(n), np.empty(n)
    wl, wd, wu, rhs = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        im = (i - 1) % n
        Li, Lm = L[i % nL], L[im % nL]
        lo[i], di[i], up[i] = Lm / 6, (Lm + Li) / 3, Li / 6
        wl[i], wd[i], wu[i] = -1 / Lm, 1 / Li + 1 / Lm, -1 / Li
        rhs[i] = G[i % nL] / Li + H[im % nL] + psi_R[i]
    if not closed:
        last = n - 1
        for row in (0, last):
            lo[row] = di[row] = up[row] = wl[row] = wd[row] = wu[row] = rhs[row] = 0.0
        # Start. clamped: a_0 = alpha_0, i.e. L(2 M_0 + M_1)/6 - (w_1 - w_0)/L = G_0/L - alpha_0.
        if start == 0:
            di[0], up[0], wd[0], wu[0] = L[0] / 3, L[0] / 6, 1 / L[0], -1 / L[0]
            rhs[0] = G[0] / L[0] - wrap(h0 - direction[0])
        elif start == 1:  # natural: M_0 = 0
            di[0] = 1.0
        else:  # zero shear: M_0 - M_1 = 0
            di[0], up[0] = 1.0, -1.0
        # End. clamped: b_{n-2} = alpha, i.e. L(M_{n-2} + 2 M_{n-1})/6 + (w_{n-1} - w_{n-2})/L = alpha + H.
        if end == 0:
            lo[last], di[last], wl[last], wd[last] = L[nL - 1] / 6, L[nL - 1] / 3, -1 / L[nL - 1], 1 / L[nL - 1]
            rhs[last] = wrap(h1 - direction[len(direction) - 1]) + H[nL - 1]
        elif end == 1:
            di[last] = 1.0
        else:
            di[last], lo[last] = 1.0, -1.0
    return lo, di, up, rhs, wl, wd, wu


@numba.njit(cache=True)
def _tridiagonal(dl: FloatArray, d: FloatArray, du: FloatArray, b: FloatArray) -> bool:
    """Solve a tridiagonal system in place, b (n, k) -> x: LAPACK dgtsv's algorithm (Gaussian
    elimination with partial pivoting, the same operations); the arrays are overwritten.
    Returns False (b unusable) when the matrix is singular."""
    n, k = b.shape
    for i in range(n - 1):
        if abs(d[i]) >= abs(dl[i]):  # no row interchange
            if d[i] == 0.0:
                return False
            fact = dl[i] / d[i]
            d[i + 1] -= fact * du[i]
            for c in range(k):
                b[i + 1, c] -= fact * b[i, c]
            if i < n - 2:
                dl[i] = 0.0
        else:  # interchange rows i and i + 1
            fact = d[i] / dl[i]
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact * temp
            if i < n - 2:
                dl[i] = du[i + 1]
                du[i + 1] = -fact * dl[i]
            du[i] = temp
            for c in range(k):
                temp = b[i, c]
                b[i, c] = b[i + 1, c]
                b[i + 1, c] = temp - fact * b[i + 1, c]
    if d[n - 1] == 0.0:
        return False
    for c in range(k):
        b[n - 1, c] /= d[n - 1]
        if n > 1:
            b[n - 2, c] = (b[n - 2, c] - du[n - 2] * b[n - 1, c]) / d[n - 2]
        for i in range(n - 3, -1, -1):
            b[i, c] = (b[i, c] - du[i] * b[i + 1, c] - dl[i] * b[i + 2, c]) / d[i]
    return True


@numba.njit(cache=True)
def _solve_moments(lo: FloatArray, di: FloatArray, up: FloatArray, rhs: FloatArray, closed: bool) -> FloatArray:
    """M at the real points when every point is fixed: the tangent rows are tridiagonal in M
    (:func:`_tridiagonal`), cyclic when closed (Sherman-Morrison: one solve, two right-hand
    sides). NaN where the system is singular."""
    n = len(di)
    k = 2 if closed else 1
    d, dl, du, b = np.empty(n), np.empty(n - 1), np.empty(n - 1), np.zeros((n, k))
    for i in range(n):
        d[i], b[i, 0] = di[i], rhs[i]
        if i < n - 1:
            dl[i], du[i] = lo[i + 1], up[i]
    gamma = -di[0]
    if closed:
        d[0] -= gamma
        d[n - 1] -= lo[0] * up[n - 1] / gamma
        b[0, 1], b[n - 1, 1] = gamma, up[n - 1]
    M = np.empty(n)
    if not _tridiagonal(dl, d, du, b):
        M[:] = np.nan
        return M
    fac = 0.0
    if closed:
        v0, vn = 1.0, lo[0] / gamma
        fac = (v0 * b[0, 0] + vn * b[n - 1, 0]) / (1.0 + v0 * b[0, 1] + vn * b[n - 1, 1])
    for i in range(n):
        M[i] = b[i, 0] - fac * b[i, 1] if closed else b[i, 0]
    return M


def _spring_system(n, L, lo, di, up, rhs, wcoef, closed, stiffness, offset):
    """Sparse (w, M) system with elastic supports; unknowns (w_0, M_0, w_1, M_1, ...)."""
    i = np.arange(n)
    ip, im = (i + 1) % n, (i - 1) % n
    wl, wd, wu = wcoef
    t = 2 * i + 1
    rows = [t, t, t, t, t, t]
    cols = [2 * im + 1, 2 * i + 1, 2 * ip + 1, 2 * im, 2 * i, 2 * ip]
    vals = [lo, di, up, wl, wd, wu]
    b = np.zeros(2 * n)
    b[t] = rhs
    fixed = ~np.isfinite(stiffness)
    k = np.where(fixed, 1.0, stiffness)
    b[2 * i] = np.where(fixed, 0.0, -k * offset)
    # Support rows: w_i = 0 (fixed) or Q_i - Q_{i-1} + k_i w_i = -k_i d_i with Q_j = (M_{j+1} - M_j)/L_j.
    has_next = np.ones(n, bool) if closed else i < n - 1
    has_prev = np.ones(n, bool) if closed else i > 0
    inv_next = np.where(has_next & ~fixed, 1 / L[i % len(L)], 0.0)
    inv_prev = np.where(has_prev & ~fixed, 1 / L[im % len(L)], 0.0)
    sr = 2 * i
    rows += [sr, sr, sr, sr]
    cols += [2 * i, 2 * ip + 1, 2 * i + 1, 2 * im + 1]
    vals += [k, inv_next, -inv_next - inv_prev, inv_prev]
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    keep = v != 0.0
    A = scipy.sparse.csc_matrix((v[keep], (r[keep], c[keep])), shape=(2 * n, 2 * n))
    x = scipy.sparse.linalg.spsolve(A, b)
    return x[0::2], x[1::2]
