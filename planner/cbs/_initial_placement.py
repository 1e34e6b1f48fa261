"""Initial placement of the CBS imaginary points.

The seed leaves the first positions of the imaginary points free ("arbitrarily placed
between the real ones ... naturally refined during the calculation"). Placing them on the
chords makes the first linear step see the full end-tangent misalignment as the
deformational angle theta; beyond ~90 deg the linearisation (3) is useless there and the
iteration runs away. We therefore start them on a smooth guess that already honours the
tangents, so every linear step sees small angles:

* tangent directions at the real points: the prescribed end headings; elsewhere the
  circle through the point and its two neighbours (heading = incoming chord direction +
  psi * d_in / (d_in + d_out)); at a free open end, the same circle's tangent there;
* each span: the heading varies quadratically along it, phi(t) = phi0 + (phi1 - phi0 - a) t
  + a t^2 (angles to the chord, t in [0, 1]) with ``a`` closing the span (started at the
  small-angle value ``3 (phi0 + phi1)``, the classic starting value of G1 clothoid
  fitting, and improved by three guarded Newton steps); the curve is integrated from it
  and mapped by a similarity onto the chord. It is only a guess (it ignores curvature
  continuity at the real points) - the CBS iteration does the rest;
* the imaginary points sit at equal steps of t (equal arc length of the guess), so many per
  span that no section of the guess turns by more than 1.8 ``theta_max`` (its end angles
  |theta| then stay below ``theta_max`` and the first step inserts nothing), or exactly
  ``per_span`` when given.

Compiled (numba; explicit loops over spans): at a few real points the numpy version spent
its time on array set-up, not arithmetic.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.cbs._tmm import Polygon, turn, wrap
from planner.types import FloatArray

_GX, _GW = np.polynomial.legendre.leggauss(4)
_GX, _GW = 0.5 * (_GX + 1.0), 0.5 * _GW
_NX, _NW = np.polynomial.legendre.leggauss(8)
_NX, _NW = 0.5 * (_NX + 1.0), 0.5 * _NW


@numba.njit(cache=True)
def guess_tangents(xy: FloatArray, closed: bool, h0: float, h1: float) -> FloatArray:
    """Tangent heading (rad) at every real point (see module doc); ``h0``/``h1`` NaN: not given."""
    n = xy.shape[0]
    nseg = n if closed else n - 1
    d = np.empty(nseg)
    tx = np.empty(nseg)
    ty = np.empty(nseg)
    ang = np.empty(nseg)
    for i in range(nseg):
        j = (i + 1) % n
        sx, sy = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
        d[i] = math.hypot(sx, sy)
        tx[i], ty[i] = sx / d[i], sy / d[i]
        ang[i] = math.atan2(ty[i], tx[i])
    head = np.empty(n)
    if closed:
        for i in range(n):
            p = (i - 1) % n
            head[i] = ang[p] + turn(tx[p], ty[p], tx[i], ty[i]) * d[p] / (d[p] + d[i])
        return head
    if n > 2:
        for i in range(1, n - 1):
            head[i] = ang[i - 1] + turn(tx[i - 1], ty[i - 1], tx[i], ty[i]) * d[i - 1] / (d[i - 1] + d[i])
        head[0] = ang[0] - turn(tx[0], ty[0], tx[1], ty[1]) * d[0] / (d[0] + d[1])
        last = nseg - 1
        head[n - 1] = ang[last] + turn(tx[last - 1], ty[last - 1], tx[last], ty[last]) * d[last] / (
            d[last - 1] + d[last]
        )
    else:
        head[0] = head[1] = ang[0]
    if not math.isnan(h0):
        head[0] = h0
    if not math.isnan(h1):
        head[n - 1] = h1
    return head


def initial_polygon(
    xy: FloatArray, closed: bool, h0: float | None, h1: float | None, theta_max: float, per_span: int | None
) -> Polygon:
    """Real points plus imaginary points on the smooth guess (see module doc)."""
    verts, real = _place(
        np.ascontiguousarray(xy, dtype=float),
        closed,
        math.nan if h0 is None else h0,
        math.nan if h1 is None else h1,
        theta_max,
        -1 if per_span is None else per_span,
    )
    return Polygon(verts, real, closed)


@numba.njit(cache=True)
def _place(
    xy: FloatArray, closed: bool, h0: float, h1: float, theta_max: float, per_span: int
) -> tuple[FloatArray, np.ndarray]:
    """Vertices and real mask of the starting polygon (``per_span`` < 0: count from the guess)."""
    n = xy.shape[0]
    head = guess_tangents(xy, closed, h0, h1)
    nspan = n if closed else n - 1
    f0 = np.empty(nspan)
    f1 = np.empty(nspan)
    for j in range(nspan):
        k = (j + 1) % n
        cdir = math.atan2(xy[k, 1] - xy[j, 1], xy[k, 0] - xy[j, 0])
        f0[j], f1[j] = wrap(head[j] - cdir), wrap(head[k] - cdir)
    a = _closure(f0, f1)
    b = np.empty(nspan)
    count = np.empty(nspan, dtype=np.int64)
    inserted = 0
    for j in range(nspan):
        b[j] = f1[j] - f0[j] - a[j]
        if per_span < 0:
            # heading rate phi' = b + 2 a t is extreme at t = 0 or 1; a section turning by d has
            # |theta| ~ d / 2 at its ends, so equal steps of rate / m keep |theta| <= 0.9 theta_max
            rate = max(abs(b[j]), abs(b[j] + 2.0 * a[j]))
            count[j] = max(int(math.ceil(rate / (1.8 * theta_max))) - 1, 0)
        else:
            count[j] = per_span
        inserted += count[j]
    total = nspan + inserted + (0 if closed else 1)
    verts = np.empty((total, 2))
    real = np.zeros(total, dtype=np.bool_)
    v = 0
    for j in range(nspan):
        k = (j + 1) % n
        m = count[j] + 1  # steps of the guess per span
        verts[v, 0], verts[v, 1] = xy[j, 0], xy[j, 1]
        real[v] = True
        # positions of the guess with unit speed, t = 0 .. tb (complex: x + i y)
        ux = np.empty(m)
        uy = np.empty(m)
        cx = cy = 0.0
        for step in range(m):
            ta, tb = step / m, (step + 1) / m
            sc = ss = 0.0
            for g in range(4):
                q = ta + (tb - ta) * _GX[g]
                ph = f0[j] + b[j] * q + a[j] * q * q
                sc += math.cos(ph) * _GW[g]
                ss += math.sin(ph) * _GW[g]
            cx += sc * (tb - ta)
            cy += ss * (tb - ta)
            ux[step], uy[step] = cx, cy
        # map the span's guess by a similarity so that its end lands on the next real point
        chx, chy = xy[k, 0] - xy[j, 0], xy[k, 1] - xy[j, 1]
        den = cx * cx + cy * cy
        rx, ry = (chx * cx + chy * cy) / den, (chy * cx - chx * cy) / den
        for step in range(m - 1):  # every step's end but the last (the next real point)
            v += 1
            verts[v, 0] = xy[j, 0] + rx * ux[step] - ry * uy[step]
            verts[v, 1] = xy[j, 1] + rx * uy[step] + ry * ux[step]
        v += 1
    if not closed:
        verts[v, 0], verts[v, 1] = xy[n - 1, 0], xy[n - 1, 1]
        real[v] = True
    return verts, real


@numba.njit(cache=True)
def _closure(f0: FloatArray, f1: FloatArray) -> FloatArray:
    """Quadratic-heading coefficient a closing the span: int_0^1 sin(phi(t)) dt = 0.

    Start a = 3 (f0 + f1) (small angles), then three guarded Newton steps; a step is kept
    only where it reduces |residual|, so the result is never worse than the start.
    (8-point Gauss-Legendre: plenty for a starting guess.)
    """
    a = np.empty(len(f0))
    for j in range(len(a)):
        a[j] = 3.0 * (f0[j] + f1[j])
        F, dF = _closure_terms(f0[j], f1[j], a[j])
        for _ in range(3):
            trial = a[j] - (F / dF if abs(dF) > 1e-12 else 0.0)
            Ft, dFt = _closure_terms(f0[j], f1[j], trial)
            if abs(Ft) < abs(F):
                a[j], F, dF = trial, Ft, dFt
    return a


@numba.njit(cache=True, inline="always")
def _closure_terms(f0: float, f1: float, a: float) -> tuple[float, float]:
    """int_0^1 sin(phi) dt and its derivative in a, phi(t) = f0 + (f1 - f0 - a) t + a t^2."""
    F = dF = 0.0
    for g in range(8):
        t = _NX[g]
        ph = f0 + (f1 - f0 - a) * t + a * t * t
        F += math.sin(ph) * _NW[g]
        dF += math.cos(ph) * (_NW[g] * (t * t - t))
    return F, dF
