"""Stability of a GNB equilibrium: sign of the second variation of the total potential.

For an inextensible rod under dead loads, with internal force n(s) and axial force
N = n·t, the second variation about an equilibrium is (perturbing the heading by δθ)

    δ²Π = ∫ [EI δθ'² + N δθ²] ds,

over δθ with δθ(0) = 0 if the start heading is held (clamped start), δθ(L) = 0 if the end
heading is held, and ∫ ν δθ ds = 0 if the end position is held (the linearised closure;
the start position is always held). The equilibrium is stable iff δ²Π > 0 on that space —
equivalently (Bretl & McCarthy) there is no conjugate point. The criterion value is the
smallest Rayleigh quotient

    μ = min δ²Π / ∫ δθ² ds, reported dimensionless as μ L² / EI_mean.

Discretisation: a finite-difference (lumped linear finite-element) form on two grids that
refine with the solver's elements — the element nodes (h = element length) and the
element nodes plus the element midpoints (h/2), where the heading and axial force come from
the element interpolants of the GNB solution (:mod:`planner.gnb._element_sampling`). Every grid
interval lies inside one element, so per-element EI (stiffness steps) enters exactly. The
error is O(h²) with an even expansion, so the two values μ_h, μ_{h/2} give the
Richardson value (4 μ_{h/2} − μ_h)/3 (fourth order), which is reported, and the error
estimate |μ_{h/2} − μ_h|/3 — the estimated error of μ_{h/2}, an upper bound of the
extrapolated value's error wherever the expansion holds (it also covers the O(h⁴) error of
the shape itself while the second-order term dominates; see ``docs/gnb.md``). μ > 0:
stable; μ < 0: unstable; μ → 0 at folds, bifurcations and a loop free to slide along a
taut wire. The caller (:func:`planner.gnb.solve`) calls an equilibrium *verified* stable
only if μ exceeds its error estimate.

A normal pressure is a follower load; with both end positions held it is conservative
(potential −P × the area against the chord) and its load stiffness is added
(:func:`_follower_pressure`, a dense term: the eigenvalue is then found densely, on grids
of at most ``PRESSURE_INTERVALS`` intervals); with a free end it is not conservative, and
the verdict treats the pressure forces as fixed in direction.

On a grid the second variation is the symmetric tridiagonal T (bending, scaled by the
trapezoid weights, with N on its diagonal) restricted to the complement of the closure
constraint's columns Q (orthonormal, rank r ≤ 2). Its smallest eigenvalue is found by
bisection on the count of constrained eigenvalues below σ, which by the inertia of the
bordered matrix [[T − σI, Q], [Qᵀ, 0]] (Haynsworth; Gould 1985) is

    neg(T − σI) + neg(−Qᵀ (T − σI)⁻¹ Q) − r,

both terms from one LDLᵀ factorisation of the tridiagonal T − σI (O(m) per count;
compiled with numba). The same pass gives the slope of log|det| of the restriction, and
once the bracket holds the smallest eigenvalue alone, Newton steps from below (which
cannot overshoot: the determinant is a polynomial with real roots) converge quadratically;
every bracket update still rests on a count (:func:`_bracket`). The element grid's search
starts from a warm start's margin if there is one, the finer grid's from the element grid's
value.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numba
import numpy as np
from numpy.typing import NDArray

from planner.types import FloatArray

#: Intervals per element of the finer second-variation grid (element nodes and midpoints).
SUBDIVISIONS = 2
#: With a pressure (a dense load-stiffness term) the finer grid has at most this many
#: intervals (every k-th point of the fine grid), the coarser half as many.
PRESSURE_INTERVALS = 128
#: Bisection stops when the bracket is this wide relative to 1 + |μ| (dimensionless μ) …
TOLERANCE = 1e-10
#: … or this many units of roundoff of ‖T‖ wide.
_ROUNDOFF_WIDTHS = 4.0
#: Pivots of T − σI below this fraction of ‖T‖ count as zero (σ on a pole of S(σ)) …
_GUARD = 1e-12
#: … and the bisection point is moved (within the bracket) up to this many times.
_NUDGES = 4
#: The finer grid's bracket starts this far (relative to 1 + |μ|) either side of the
#: coarser grid's value and grows by ``_GROWTH`` until it holds the eigenvalue.
_FIRST_STEP = 1e-4
_GROWTH = 8.0


@lru_cache(maxsize=64)
def _grid_nodes(points: int, step: int) -> NDArray[np.intp]:
    """Every ``step``-th of ``points`` fine-grid points, and the last (cached: the same few
    grids serve solve after solve; read-only)."""
    idx = np.append(np.arange(0, points - 1, step), points - 1)
    idx.setflags(write=False)
    return idx


@numba.njit(cache=True)
def _grid(
    s: FloatArray,
    theta: FloatArray,
    axial: FloatArray,
    EI_elem: FloatArray,
    idx: NDArray[np.intp],
    hold_start_heading: bool,
    hold_end_heading: bool,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """The points ``idx`` of the fine grid ``s`` (``SUBDIVISIONS`` intervals per element) as a
    second-variation grid.

    Returns the diagonal ``a`` and off-diagonal ``b`` of T, the two closure columns
    √w (−sin θ, cos θ) at the free nodes, and the index of the first free node (0 if the
    start heading is free, else 1); the free nodes run to the last one (M, of M intervals)
    if the end heading is free, else to M − 1. The bending energy Σ k_j (δθ_{j+1} − δθ_j)²
    has the stiffness k_j = 1 / ∫ ds/EI of each interval (EI/h inside one element; springs
    in series across a stiffness step); the axial term Σ w N δθ² adds N to the diagonal; both
    are scaled symmetrically by w^(−1/2) (w: the nodes' trapezoid weights).
    """
    per = (len(s) - 1) // len(EI_elem)
    M = len(idx) - 1
    k = np.empty(M)
    h = np.empty(M)
    for j in range(M):
        lo, hi = idx[j], idx[j + 1]
        h[j] = s[hi] - s[lo]
        compliance = 0.0
        for q in range(lo, hi):
            compliance += (s[q + 1] - s[q]) / EI_elem[q // per]
        k[j] = 1.0 / compliance
    first = 1 if hold_start_heading else 0
    m = (M - 1 if hold_end_heading else M) - first + 1
    a, b, C0, C1 = np.empty(m), np.empty(max(m - 1, 0)), np.empty(m), np.empty(m)
    sw_prev = 0.0
    for i in range(m):
        node = first + i
        d, w = 0.0, 0.0
        if node > 0:
            d += k[node - 1]
            w += 0.5 * h[node - 1]
        if node < M:
            d += k[node]
            w += 0.5 * h[node]
        sw = math.sqrt(w)
        a[i] = d / w + axial[idx[node]]
        if i > 0:
            b[i - 1] = -k[node - 1] / (sw_prev * sw)
        C0[i] = -math.sin(theta[idx[node]]) * sw
        C1[i] = math.cos(theta[idx[node]]) * sw
        sw_prev = sw
    return a, b, C0, C1, first


@numba.njit(cache=True)
def _orthonormal(C0: FloatArray, C1: FloatArray) -> tuple[FloatArray, FloatArray, int]:
    """Orthonormal basis (q0, q1) of span(C0, C1) and its rank r: Gram–Schmidt (twice) with
    the longer column first; the other is dropped if its remainder is below 1e-12 of the
    first (a straight wire: the closure then constrains the transverse direction only)."""
    n0, n1 = math.sqrt(np.dot(C0, C0)), math.sqrt(np.dot(C1, C1))
    first, other = (C0, C1) if n0 >= n1 else (C1, C0)
    big = max(n0, n1)
    q0 = first / big
    q1 = other - np.dot(q0, other) * q0
    q1 -= np.dot(q0, q1) * q0
    rest = math.sqrt(np.dot(q1, q1))
    if not rest > 1e-12 * big:
        return q0, q1, 1
    return q0, q1 / rest, 2


@numba.njit(cache=True)
def _count_below(
    sigma: float, a: FloatArray, b: FloatArray, q0: FloatArray, q1: FloatArray, r: int, guard: float
) -> tuple[int, bool, float]:
    """Number of eigenvalues below σ of T restricted to the complement of span(q0[, q1])
    (r = 0: of T itself), whether a pivot fell below ``guard``, and the slope
    d/dσ log|det| of the restricted T − σI, which is −Σ_k 1/(λ_k − σ).

    One pass of the LDLᵀ factorisation of T − σI (one division per row), which also gives
    S = Qᵀ (T − σ)⁻¹ Q = Σ z zᵀ / d with L z = q; with the σ-derivatives of the pivots d
    and of z carried along, the slope is Σ d'/d + tr(S⁻¹ S') (det of the restriction =
    ± det(T − σ) det(S)). A pivot below ``guard`` (σ at or next to an eigenvalue of a leading
    block of T) is set to ±guard: the count is then that of T perturbed by at most 2·guard
    on the diagonal (and the slope is not to be trusted)."""
    near_singular = False
    neg = 0
    inv = dd = 0.0  # 1/d and d' of the previous row
    z0 = z1 = dz0 = dz1 = 0.0
    s00 = s01 = s11 = 0.0
    t00 = t01 = t11 = 0.0  # S'
    slope = 0.0
    for i in range(len(a)):
        di = a[i] - sigma
        ddi = -1.0
        y0, y1 = q0[i], q1[i]
        dy0 = dy1 = 0.0
        if i > 0:
            li = b[i - 1] * inv
            dli = -li * dd * inv
            di -= li * b[i - 1]
            ddi += li * li * dd
            y0 -= li * z0
            y1 -= li * z1
            dy0 = -dli * z0 - li * dz0
            dy1 = -dli * z1 - li * dz1
        if abs(di) < guard:
            di = guard if di > 0.0 else -guard
            near_singular = True
        if di < 0.0:
            neg += 1
        inv = 1.0 / di
        slope += ddi * inv
        s00 += y0 * y0 * inv
        s01 += y0 * y1 * inv
        s11 += y1 * y1 * inv
        w = ddi * inv * inv
        t00 += 2.0 * y0 * dy0 * inv - y0 * y0 * w
        t01 += (dy0 * y1 + y0 * dy1) * inv - y0 * y1 * w
        t11 += 2.0 * y1 * dy1 * inv - y1 * y1 * w
        dd, z0, z1, dz0, dz1 = ddi, y0, y1, dy0, dy1
    if r == 0:
        return neg, near_singular, slope
    # negative eigenvalues of −S
    if r == 1:
        return neg + (1 if s00 > 0.0 else 0) - 1, near_singular, slope + t00 / s00 if s00 != 0.0 else np.nan
    det = s00 * s11 - s01 * s01
    tr = s00 + s11
    if det < 0.0:
        neg_s = 1
    elif det > 0.0:
        neg_s = 2 if tr > 0.0 else 0
    else:  # one eigenvalue zero, the other −tr
        neg_s = 1 if tr > 0.0 else 0
    trace = (s11 * t00 - 2.0 * s01 * t01 + s00 * t11) / det if det != 0.0 else np.nan  # tr(S⁻¹ S')
    return neg + neg_s - 2, near_singular, slope + trace


@numba.njit(cache=True)
def _probe(
    point: float,
    shift: float,
    lo: float,
    hi: float,
    a: FloatArray,
    b: FloatArray,
    q0: FloatArray,
    q1: FloatArray,
    r: int,
    guard: float,
) -> tuple[float, int, float]:
    """The count below ``point`` and the slope there (nan if not to be trusted), the point
    moved by ``shift`` (up to ``_NUDGES`` times, staying strictly inside (lo, hi)) while it
    sits on a pole of (T − σ)⁻¹; returns the point used, its count and slope."""
    count, near_singular, slope = _count_below(point, a, b, q0, q1, r, guard)
    for _ in range(_NUDGES):
        trial = point + shift
        if not (near_singular and lo < trial < hi):  # (rounds onto an end: keep the point,
            break  #  so the bracket still shrinks)
        point = trial
        count, near_singular, slope = _count_below(point, a, b, q0, q1, r, guard)
    if near_singular or not math.isfinite(slope):
        slope = np.nan
    return point, count, slope


@numba.njit(cache=True)
def _bracket(
    a: FloatArray,
    b: FloatArray,
    C0: FloatArray,
    C1: FloatArray,
    hold_end_position: bool,
    guess: float,
    tolerance: float,
) -> tuple[float, float]:
    """A bracket (lo, hi) of the smallest eigenvalue λ₁ of T (diagonal a, off-diagonal b),
    restricted to the complement of the closure columns if ``hold_end_position``, ``tolerance``
    (1 + |λ₁|) or a few units of roundoff of ‖T‖ wide.

    Starts from T's Gershgorin interval, narrowed first by steps growing from ``guess`` if it
    is finite. Bisection on the count below σ until the bracket holds λ₁ alone; then Newton
    steps from below, δ = −1/slope(lo) = 1/Σ_k 1/(λ_k − lo) ≤ λ₁ − lo (the determinant of
    the restriction is a polynomial with real roots, so these steps never pass λ₁ and
    converge quadratically), each followed by a probe 2δ (at least half the wanted width)
    above to lower the top of the bracket. Every bracket update rests on a count; a step
    that would leave the bracket, a slope near a pole, or a Newton pair that did not halve
    the bracket (steps of roundoff size next to λ₁) is followed by a bisection."""
    m = len(a)
    lo, hi = np.inf, -np.inf
    for i in range(m):
        rad = (abs(b[i - 1]) if i > 0 else 0.0) + (abs(b[i]) if i < m - 1 else 0.0)
        lo, hi = min(lo, a[i] - rad), max(hi, a[i] + rad)
    norm = max(abs(lo), abs(hi), np.finfo(np.float64).tiny)
    guard = _GUARD * norm
    if hold_end_position:
        q0, q1, r = _orthonormal(C0, C1)
    else:
        q0, q1, r = C0, C1, 0
    hi += 1e-12 * norm
    lo -= 1e-12 * norm
    count_hi, slope_lo = m - r, np.nan  # eigenvalues below hi; slope at lo
    if math.isfinite(guess) and lo < guess < hi:
        step = _FIRST_STEP * (1.0 + abs(guess))
        while guess - step > lo:  # grow down until no eigenvalue is below
            point, count, slope = _probe(guess - step, -0.1 * step, lo, hi, a, b, q0, q1, r, guard)
            if count == 0:
                lo, slope_lo = point, slope
                break
            hi, count_hi = min(hi, point), count
            step *= _GROWTH
        step = _FIRST_STEP * (1.0 + abs(guess))
        while guess + step < hi:  # grow up until one is below
            point, count, slope = _probe(guess + step, 0.1 * step, lo, hi, a, b, q0, q1, r, guard)
            if count >= 1:
                hi, count_hi = point, count
                break
            lo, slope_lo = max(lo, point), slope
            step *= _GROWTH
    roundoff = _ROUNDOFF_WIDTHS * np.finfo(np.float64).eps * norm
    bisect = False  # the last Newton pair did not halve the bracket
    while True:
        goal = max(roundoff, tolerance * (1.0 + max(abs(lo), abs(hi))))
        before = hi - lo
        if not before > goal:
            break
        newton = lo - 1.0 / slope_lo if count_hi == 1 and slope_lo < 0.0 and not bisect else np.nan
        if lo < newton < hi:
            point, count, slope = _probe(newton, 0.0, lo, hi, a, b, q0, q1, r, guard)
            if count >= 1:  # (only by rounding)
                hi, count_hi = point, count
            else:
                lo, slope_lo = point, slope
                above = lo + max(-2.0 / slope, 0.5 * goal) if slope < 0.0 else np.nan
                if lo < above < hi:
                    point, count, slope = _probe(above, 0.0, lo, hi, a, b, q0, q1, r, guard)
                    if count >= 1:
                        hi, count_hi = point, count
                    else:
                        lo, slope_lo = point, slope
            bisect = hi - lo > 0.5 * before  # (steps of roundoff size near λ₁)
            continue
        bisect = False
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:  # the bracket is down to adjacent doubles
            break
        mid, count, slope = _probe(mid, 0.1 * (hi - lo), lo, hi, a, b, q0, q1, r, guard)
        if count >= 1:
            hi, count_hi = mid, count
        else:
            lo, slope_lo = mid, slope
    return lo, hi


@numba.njit(cache=True)
def _smallest(a: FloatArray, b: FloatArray, C0: FloatArray, C1: FloatArray, hold_end_position: bool) -> float:
    """Smallest eigenvalue of T (diagonal a, off-diagonal b), restricted to the complement of
    the closure columns if ``hold_end_position``, to roundoff of ‖T‖ (see :func:`_bracket`)."""
    lo, hi = _bracket(a, b, C0, C1, hold_end_position, np.nan, 0.0)
    return 0.5 * (lo + hi)


@numba.njit(cache=True)
def _follower_pressure(
    s: FloatArray, theta: FloatArray, x: FloatArray, y: FloatArray, first: int, m: int, pressure: float
) -> FloatArray:
    """The load-stiffness term of a normal pressure P on the grid s (the grid nodes'
    arc lengths, headings and positions; the m free nodes from ``first``, scaled like T of
    :func:`_grid`): the second variation of its potential −P·A minus that of the same
    forces held fixed in direction (which T already has through N).

    With both end positions held, uniform pressure does the work P·δA (A = ½∫ r × t ds, the
    area swept against the chord), so it is conservative. For δθ = η, the positions vary by
    r₁ = ∫₀^s η ν and r₂ = −½∫₀^s η² t, and

        δ²(−P A) − δ²(dead) = −P ∫ [−½ η² r × t + η r₁ × ν + r₂ × t] ds − 2P ∫ ν · r₂ ds
                              − ½P ∫ η² r_L × t ds,

    the last term because the end force conjugate to this A is n(L) − ½P R90 r_L, not n(L)
    (A's first variation has the boundary term ½ r_L × δr(L)); with r measured from r_L it
    merges into the first. A dense quadratic form in η (r₁ couples every node with those
    before it), integrated by the trapezoid rule on the grid like the rest of δ²Π.
    """
    n = len(s)
    W = np.zeros(n)  # trapezoid weights of ∫ ds
    for i in range(n - 1):
        half = 0.5 * (s[i + 1] - s[i])
        W[i] += half
        W[i + 1] += half
    sn, cs = np.sin(theta), np.cos(theta)

    def B(i: int, j: int) -> float:
        """Weight of node j in the cumulative trapezoid ∫₀^{s_i} (j ≤ i)."""
        left = 0.5 * (s[j] - s[j - 1]) if j >= 1 else 0.0
        return left if j == i else left + 0.5 * (s[j + 1] - s[j])

    D = np.zeros((n, n))
    for i in range(n):
        cross = (x[i] - x[-1]) * sn[i] - (y[i] - y[-1]) * cs[i]  # (r − r_L) × t
        D[i, i] += 0.5 * pressure * W[i] * cross
        for j in range(i):
            # ∫ η r₁ × ν couples i with j < i by W_i B_ij sin(θ_i − θ_j); the r₂ terms put the
            # same on j's diagonal
            c = -0.5 * pressure * W[i] * B(i, j) * (sn[i] * cs[j] - cs[i] * sn[j])
            D[i, j] += c
            D[j, i] += c
            D[j, j] += c
    out = np.empty((m, m))
    for a in range(m):
        for b in range(m):
            out[a, b] = D[first + a, first + b] / math.sqrt(W[first + a] * W[first + b])
    return out


def _dense_smallest(a: FloatArray, b: FloatArray, extra: FloatArray, C0: FloatArray, C1: FloatArray) -> float:
    """Smallest eigenvalue of the dense T + extra restricted to the complement of the closure
    columns: of PTP + α QQᵀ (P = I − QQᵀ, α above ‖T‖, so the eigenvalues α stay on top)."""
    T = np.diag(a) + np.diag(b, 1) + np.diag(b, -1) + extra
    q0, q1, r = _orthonormal(C0, C1)
    Q = np.column_stack([q0, q1])[:, :r]
    G = T @ Q
    alpha = float(np.linalg.norm(T)) + 1.0
    M = T - Q @ G.T - (G - Q @ (Q.T @ G + alpha * np.eye(r))) @ Q.T
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])


def _dense_value(
    s: FloatArray,
    theta: FloatArray,
    axial: FloatArray,
    EI_elem: FloatArray,
    idx: NDArray[np.intp],
    hold_start_heading: bool,
    hold_end_heading: bool,
    x: FloatArray,
    y: FloatArray,
    pressure: float,
) -> float:
    """The smallest constrained eigenvalue with a pressure's load stiffness on the points
    ``idx`` of the fine grid (dense)."""
    a, b, C0, C1, first = _grid(s, theta, axial, EI_elem, idx, hold_start_heading, hold_end_heading)
    extra = _follower_pressure(s[idx], theta[idx], x[idx], y[idx], first, len(a), pressure)
    return _dense_smallest(a, b, extra, C0, C1)


@numba.njit(cache=True)
def _margins(
    s: FloatArray,
    theta: FloatArray,
    axial: FloatArray,
    EI_elem: FloatArray,
    coarse_idx: NDArray[np.intp],
    fine_idx: NDArray[np.intp],
    hold_start_heading: bool,
    hold_end_heading: bool,
    hold_end_position: bool,
    guess: float,
) -> tuple[float, float, float, float]:
    """μ on the coarser grid (its search from ``guess``) and on the finer one (from the
    coarser value), each with the half-width of its bracket."""
    a, b, C0, C1, _ = _grid(s, theta, axial, EI_elem, coarse_idx, hold_start_heading, hold_end_heading)
    lo, hi = _bracket(a, b, C0, C1, hold_end_position, guess, TOLERANCE)
    coarse = 0.5 * (lo + hi)
    a, b, C0, C1, _ = _grid(s, theta, axial, EI_elem, fine_idx, hold_start_heading, hold_end_heading)
    lo_f, hi_f = _bracket(a, b, C0, C1, hold_end_position, coarse, TOLERANCE)
    return coarse, 0.5 * (hi - lo), 0.5 * (lo_f + hi_f), 0.5 * (hi_f - lo_f)


def stability_margin(
    s: FloatArray,
    theta: FloatArray,
    axial: FloatArray,
    EI_elem: FloatArray,
    hold_start_heading: bool,
    hold_end_heading: bool,
    hold_end_position: bool,
    x: FloatArray | None = None,
    y: FloatArray | None = None,
    pressure: float = 0.0,
    guess: float = math.nan,
) -> tuple[float, float]:
    """Dimensionless smallest eigenvalue μ L²/EI_mean of the constrained second variation and
    an estimate of its discretisation error: ``(margin, error)``.

    ``s``, ``theta``, ``axial``: arc lengths, headings and axial forces N = n·t
    (nondimensional) at the element nodes and the element midpoints, in order along the
    wire (2 n + 1 values for n elements); ``EI_elem`` per element (n). ``pressure`` (with
    the positions ``x``, ``y`` from the start at the same points): a normal pressure's load
    stiffness is included when the end position is held (the load is then conservative); for
    a free end it is not (the verdict treats the pressure forces as fixed in direction).
    μ is computed on the element nodes (μ_h) and on nodes plus midpoints (μ_{h/2}); the
    margin is (4 μ_{h/2} − μ_h)/3, the error |μ_{h/2} − μ_h|/3 plus the brackets' widths.
    With the pressure term both grids are coarsened to at most ``PRESSURE_INTERVALS`` and
    half as many intervals (the estimate is then that of those grids).
    ``guess``: the margin of a nearby equilibrium (a warm start's), where the search for μ_h
    starts (the result does not depend on it beyond the bracket's width).
    """
    n = len(EI_elem)
    points = SUBDIVISIONS * n + 1
    if len(s) != points:
        raise ValueError(
            f"the stability grid needs {SUBDIVISIONS} intervals per element: "
            f"{points} points for {n} elements, got {len(s)}"
        )
    free = n + 1 - int(hold_start_heading) - int(hold_end_heading)  # on the element nodes
    if hold_end_position and free < 3:
        raise ValueError(
            f"too few elements for the stability check: {free} free nodes, the end-position "
            f"constraint needs at least 3 (use at least 4 elements, or stability=False)"
        )
    scale = float(s[-1] - s[0]) ** 2 * n / float(EI_elem.sum())
    if pressure and hold_end_position:
        if x is None or y is None:
            raise ValueError("the pressure term of the stability check needs the positions x, y")
        step = max(1, math.ceil((points - 1) / PRESSURE_INTERVALS))
        coarse, fine = (
            _dense_value(
                s,
                theta,
                axial,
                EI_elem,
                _grid_nodes(points, k * step),
                hold_start_heading,
                hold_end_heading,
                x,
                y,
                pressure,
            )
            for k in (2, 1)
        )
        coarse_width = fine_width = 0.0
    else:
        coarse, coarse_width, fine, fine_width = _margins(
            s,
            theta,
            axial,
            EI_elem,
            _grid_nodes(points, SUBDIVISIONS),
            _grid_nodes(points, 1),
            hold_start_heading,
            hold_end_heading,
            hold_end_position,
            guess / scale,
        )
    mu = (4.0 * fine - coarse) / 3.0
    error = abs(fine - coarse) / 3.0 + (4.0 * fine_width + coarse_width) / 3.0
    return mu * scale, error * scale
