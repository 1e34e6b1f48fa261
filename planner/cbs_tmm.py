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
LAPACK ``gtsv`` (Sherman-Morrison for the periodic corners of a closed polygon). With
springs the unknowns are ordered ``(w_0, M_0, w_1, M_1, ...)``, rows ``(support_0,
tangent_0, ...)``: banded with 3 sub- and 3 super-diagonals (plus the periodic corners when
closed), solved by sparse LU. Both are O(n). Everything is assembled with numpy arrays, no
per-point Python loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
import scipy.sparse
import scipy.sparse.linalg

from .geometry import FloatArray, wrap_angle

#: End conditions accepted at an open end.
END_CONDITIONS = ("clamped", "natural", "zero_shear")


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


def misalignment(t_prev: FloatArray, t_next: FloatArray) -> FloatArray:
    """CCW angle from unit vectors ``t_prev`` to ``t_next`` (eq. 5, quadrant-safe)."""
    cross = t_prev[:, 0] * t_next[:, 1] - t_prev[:, 1] * t_next[:, 0]
    dot = t_prev[:, 0] * t_next[:, 0] + t_prev[:, 1] * t_next[:, 1]
    return np.arctan2(cross, dot)


def linear_step(poly: Polygon, ends: EndSpec | None, stiffness: FloatArray, offset: FloatArray) -> StepResult:
    """Solve the linear CBS problem (eqs. 7-16) on ``poly`` once.

    ``stiffness`` (n_real,) support stiffness, ``inf`` for a fixed (interpolated) point;
    ``offset`` (n_real,) normal offset of each real vertex from its measured position
    (zero in interpolation). ``ends`` is ``None`` for a closed polygon.
    """
    xy, real, closed = poly.xy, poly.real, poly.closed
    P = len(xy)
    seg = poly.sections
    length = np.hypot(seg[:, 0], seg[:, 1])
    tan = seg / length[:, None]
    direction = np.arctan2(tan[:, 1], tan[:, 0])
    nsec = len(length)
    ridx = real.nonzero()[0]
    n = len(ridx)
    nspan = n if closed else n - 1

    # psi at each vertex (0 where a vertex has only one section: open ends).
    psi = np.zeros(P)
    if closed:
        psi[:] = misalignment(np.roll(tan, 1, axis=0), tan)
    else:
        psi[1:-1] = misalignment(tan[:-1], tan[1:])

    S = np.concatenate(([0.0], length.cumsum()))             # vertex arc positions along polygon
    r_end = np.concatenate((ridx, [P])) if closed else ridx   # span j: r_end[j] -> r_end[j+1]
    S0 = S[r_end[:-1]]
    L = S[r_end[1:]] - S0
    sec_span = real[:nsec].cumsum() - 1                      # span of each section
    s_loc = S[:nsec] - S0[sec_span]                          # local start of each section in its span
    psi_i = np.where(real[:nsec], 0.0, psi[:nsec])           # imaginary jumps at section starts
    G = np.bincount(sec_span, psi_i * (L[sec_span] - s_loc), minlength=nspan)
    Psi = np.bincount(sec_span, psi_i, minlength=nspan)
    H = Psi - G / L
    psi_R = psi[ridx]

    w, Mr = _solve_real(n, L, G, H, psi_R, closed, ends, direction, stiffness, offset)

    j = np.arange(nspan)
    jn = (j + 1) % n
    Q = (Mr[jn] - Mr[j]) / L
    a = (w[jn] - w[j] + G) / L - L * (2 * Mr[j] + Mr[jn]) / 6

    c1 = psi_i.cumsum()
    c2 = (psi_i * s_loc).cumsum()
    base = ridx[sec_span]
    cpsi = c1 - c1[base]
    cpsis = c2 - c2[base]
    sp = sec_span
    ws, as_, Ms, Qs = w[sp], a[sp], Mr[sp], Q[sp]

    def field(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        Wv = ws + as_ * s + Ms * s**2 / 2 + Qs * s**3 / 6 - (s * cpsi - cpsis)
        th = as_ + Ms * s + Qs * s**2 / 2 - cpsi
        return Wv, th, Ms + Qs * s

    W_start, theta_start, M_start = field(s_loc)
    _, theta_end, M_end = field(s_loc + length)

    W = np.empty(P)
    M = np.empty(P)
    theta_out = np.empty(P)
    theta_in = np.empty(P)
    W[:nsec] = W_start
    M[:nsec] = M_start
    theta_out[:nsec] = theta_start
    if closed:
        theta_in[:] = np.roll(theta_end, 1)
    else:
        W[-1] = w[-1]
        M[-1] = M_end[-1]
        theta_out[-1] = theta_end[-1]
        theta_in[1:] = theta_end
        theta_in[0] = theta_start[0]
    W[ridx] = w

    normal = vertex_normals(tan, closed)
    return StepResult(W=W, normal=normal, theta_in=theta_in, theta_out=theta_out, M=M,
                      length=length, direction=direction, theta_start=theta_start,
                      theta_end=theta_end, Q=Qs, w=w, M_real=Mr)


def vertex_normals(tan: FloatArray, closed: bool) -> FloatArray:
    """Unit normal at each vertex: bisector of the adjacent sections' CCW normals.

    Open ends use their single section's normal; where |psi| -> pi the bisector
    degenerates and the following section's normal is used.
    """
    nrm = tan[:, ::-1] * [-1.0, 1.0]
    if closed:
        bis = nrm + np.roll(nrm, 1, axis=0)
        fallback = nrm
    else:
        bis = np.concatenate((nrm[:1], nrm[:-1] + nrm[1:], nrm[-1:]))
        fallback = np.concatenate((nrm, nrm[-1:]))
    bl = np.hypot(bis[:, 0], bis[:, 1])
    flat = bl < 1e-9
    bis[flat] = fallback[flat]
    bl[flat] = 1.0
    return bis / bl[:, None]


def _solve_real(n: int, L: FloatArray, G: FloatArray, H: FloatArray, psi_R: FloatArray,
                closed: bool, ends: EndSpec | None, direction: FloatArray,
                stiffness: FloatArray, offset: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Solve for (w_i, M_i) at the real points.

    Interpolation (every point fixed, w = 0): the tangent rows alone form a tridiagonal
    system in M (cyclic for a closed polygon), solved by LAPACK ``gtsv`` (Sherman-Morrison
    for the periodic corners). With springs the (w, M) system is assembled sparse
    (bandwidth 3, periodic corners when closed) and solved by sparse LU; both are O(n).
    """
    lo, di, up, rhs, wcoef = _tangent_rows(n, L, G, H, psi_R, closed, ends, direction)
    fixed = ~np.isfinite(stiffness)
    if np.all(fixed):
        if closed:
            M = _cyclic_tridiagonal(lo, di, up, rhs)
        else:
            M = _tridiagonal(lo[1:], di, up[:-1], rhs)
        w = np.zeros(n)
    else:
        w, M = _spring_system(n, L, lo, di, up, rhs, wcoef, closed, stiffness, offset)
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(w))):
        raise np.linalg.LinAlgError("singular CBS system")
    return w, M


def _tangent_rows(n, L, G, H, psi_R, closed, ends, direction):
    """Tangent-continuity (and end) rows: M coefficients (lo, di, up), rhs, w coefficients.

    Row i reads ``lo_i M_{i-1} + di_i M_i + up_i M_{i+1} + wl_i w_{i-1} + wd_i w_i + wu_i w_{i+1}
    = rhs_i`` (indices cyclic when closed; ``lo_0``/``up_{n-1}`` are the periodic corners).
    """
    i = np.arange(n)
    im = (i - 1) % n
    Li = L[i % len(L)]
    Lm = L[im % len(L)]
    lo, di, up = Lm / 6, (Lm + Li) / 3, Li / 6
    wl, wd, wu = -1 / Lm, 1 / Li + 1 / Lm, -1 / Li
    rhs = G[i % len(L)] / Li + H[im % len(L)] + psi_R
    if not closed:
        assert ends is not None
        last = n - 1
        for row in (0, last):
            lo[row] = di[row] = up[row] = wl[row] = wd[row] = wu[row] = rhs[row] = 0.0
        # Start. clamped: a_0 = alpha_0, i.e. L(2 M_0 + M_1)/6 - (w_1 - w_0)/L = G_0/L - alpha_0.
        if ends.start == "clamped":
            alpha = float(wrap_angle(ends.start_heading - direction[0]))
            di[0], up[0], wd[0], wu[0] = L[0] / 3, L[0] / 6, 1 / L[0], -1 / L[0]
            rhs[0] = G[0] / L[0] - alpha
        elif ends.start == "natural":                      # M_0 = 0
            di[0] = 1.0
        else:                                              # zero shear: M_0 - M_1 = 0
            di[0], up[0] = 1.0, -1.0
        # End. clamped: b_{n-2} = alpha, i.e. L(M_{n-2} + 2 M_{n-1})/6 + (w_{n-1} - w_{n-2})/L = alpha + H.
        if ends.end == "clamped":
            alpha = float(wrap_angle(ends.end_heading - direction[-1]))
            lo[last], di[last], wl[last], wd[last] = L[-1] / 6, L[-1] / 3, -1 / L[-1], 1 / L[-1]
            rhs[last] = alpha + H[-1]
        elif ends.end == "natural":
            di[last] = 1.0
        else:
            di[last], lo[last] = 1.0, -1.0
    return lo, di, up, rhs, (wl, wd, wu)


def _tridiagonal(dl: FloatArray, d: FloatArray, du: FloatArray, b: FloatArray) -> FloatArray:
    """Solve a tridiagonal system (LAPACK gtsv, partial pivoting). b may be (n,) or (n, k)."""
    if len(d) == 1:
        return b / d[0]
    *_, x, info = scipy.linalg.lapack.dgtsv(dl, d, du, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"tridiagonal solve failed (info={info})")
    return x


def _cyclic_tridiagonal(lo: FloatArray, di: FloatArray, up: FloatArray, rhs: FloatArray) -> FloatArray:
    """Periodic tridiagonal solve by Sherman-Morrison (two gtsv solves)."""
    n = len(di)
    gamma = -di[0]
    d = di.copy()
    d[0] -= gamma
    d[-1] -= lo[0] * up[-1] / gamma
    u = np.zeros(n)
    u[0], u[-1] = gamma, up[-1]
    v0, vn = 1.0, lo[0] / gamma
    x = _tridiagonal(lo[1:], d, up[:-1], np.column_stack([rhs, u]))
    y, z = x[:, 0], x[:, 1]
    fac = (v0 * y[0] + vn * y[-1]) / (1.0 + v0 * z[0] + vn * z[-1])
    return y - fac * z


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
