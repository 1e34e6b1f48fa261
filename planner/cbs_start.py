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

Everything is vectorised over spans.
"""

from __future__ import annotations

import numpy as np

from .cbs_tmm import Polygon, misalignment
from .geometry import FloatArray, wrap_angle

_GX, _GW = np.polynomial.legendre.leggauss(4)
_GX, _GW = 0.5 * (_GX + 1.0), 0.5 * _GW
_NX, _NW = np.polynomial.legendre.leggauss(8)
_NX, _NW = 0.5 * (_NX + 1.0), 0.5 * _NW


def guess_tangents(xy: FloatArray, closed: bool, h0: float | None, h1: float | None) -> FloatArray:
    """Tangent heading (rad) at every real point (see module doc)."""
    seg = (np.roll(xy, -1, axis=0) - xy) if closed else np.diff(xy, axis=0)
    d = np.hypot(seg[:, 0], seg[:, 1])
    tan = seg / d[:, None]
    ang = np.arctan2(tan[:, 1], tan[:, 0])
    n = len(xy)
    if closed:
        psi = misalignment(np.roll(tan, 1, axis=0), tan)
        d_in = np.roll(d, 1)
        return np.roll(ang, 1) + psi * d_in / (d_in + d)
    head = np.empty(n)
    if n > 2:
        psi = misalignment(tan[:-1], tan[1:])
        head[1:-1] = ang[:-1] + psi * d[:-1] / (d[:-1] + d[1:])
        head[0] = ang[0] - psi[0] * d[0] / (d[0] + d[1])
        head[-1] = ang[-1] + psi[-1] * d[-1] / (d[-2] + d[-1])
    else:
        head[:] = ang[0]
    if h0 is not None:
        head[0] = h0
    if h1 is not None:
        head[-1] = h1
    return head


def initial_polygon(xy: FloatArray, closed: bool, h0: float | None, h1: float | None,
                    theta_max: float, per_span: int | None) -> Polygon:
    """Real points plus imaginary points on the smooth guess (see module doc)."""
    head = guess_tangents(xy, closed, h0, h1)
    p1 = np.roll(xy, -1, axis=0) if closed else xy[1:]
    p0 = xy if closed else xy[:-1]
    ha, hb = (head, np.roll(head, -1)) if closed else (head[:-1], head[1:])
    chord = p1 - p0
    c = np.hypot(chord[:, 0], chord[:, 1])
    cdir = np.arctan2(chord[:, 1], chord[:, 0])
    f0, f1 = wrap_angle(ha - cdir), wrap_angle(hb - cdir)
    a = _closure(f0, f1)
    b = f1 - f0 - a
    if per_span is None:
        # heading rate phi' = b + 2 a t is extreme at t = 0 or 1; a section turning by d has
        # |theta| ~ d / 2 at its ends, so equal steps of rate / m keep |theta| <= 0.9 theta_max
        rate = np.maximum(np.abs(b), np.abs(b + 2.0 * a))
        count = np.maximum(np.ceil(rate / (1.8 * theta_max)).astype(int) - 1, 0)
    else:
        count = np.full(len(c), per_span)
    nspan = len(c)
    m = count + 1                                   # steps of the guess per span
    span = np.repeat(np.arange(nspan), m)
    first = np.concatenate(([0], np.cumsum(m)))
    k = np.arange(len(span)) - first[span[:]] if len(span) else np.zeros(0, int)
    ta, tb = k / m[span], (k + 1) / m[span]
    q = ta[:, None] + (tb - ta)[:, None] * _GX[None, :]
    ph = f0[span, None] + b[span, None] * q + a[span, None] * q * q
    # positions as complex numbers (the matrix products stay real: complex gemv is slow here)
    cz = (((np.cos(ph) @ _GW) + 1j * (np.sin(ph) @ _GW)) * (tb - ta)).cumsum()
    u = cz - np.concatenate(([0.0], cz))[first[span]]   # guess with unit speed, t = 0 .. tb
    # map each span's guess by a similarity so that its end lands on the next real point
    chord_c = chord[:, 0] + 1j * chord[:, 1]
    g = (p0[:, 0] + 1j * p0[:, 1])[span] + (chord_c / u[first[1:] - 1])[span] * u
    # Keep every step's end except each span's last (that is the next real point).
    keep = np.ones(len(span), bool)
    keep[first[1:] - 1] = False
    total = nspan + int(count.sum()) + (0 if closed else 1)
    verts = np.empty((total, 2))
    real = np.zeros(total, bool)
    real_pos = first[:-1]
    verts[real_pos] = p0
    real[real_pos] = True
    imag = keep.nonzero()[0]
    verts[imag + 1, 0] = g.real[imag]
    verts[imag + 1, 1] = g.imag[imag]
    if not closed:
        verts[-1] = xy[-1]
        real[-1] = True
    return Polygon(verts, real, closed)


def _closure(f0: FloatArray, f1: FloatArray) -> FloatArray:
    """Quadratic-heading coefficient a closing the span: int_0^1 sin(phi(t)) dt = 0.

    Start a = 3 (f0 + f1) (small angles), then three guarded Newton steps; a step is kept
    only where it reduces |residual|, so the result is never worse than the start.
    (8-point Gauss-Legendre: plenty for a starting guess.)
    """
    a = 3.0 * (f0 + f1)
    t, w, wd = _NX, _NW, _NW * (_NX * _NX - _NX)

    def phase(a: FloatArray) -> FloatArray:
        return f0[:, None] + (f1 - f0 - a)[:, None] * t + a[:, None] * (t * t)

    ph = phase(a)
    F, dF = np.sin(ph) @ w, np.cos(ph) @ wd
    for _ in range(3):
        trial = a - F / np.where(np.abs(dF) > 1e-12, dF, np.inf)
        ph = phase(trial)
        Ft = np.sin(ph) @ w
        better = np.abs(Ft) < np.abs(F)
        a = np.where(better, trial, a)
        F = np.where(better, Ft, F)
        dF = np.where(better, np.cos(ph) @ wd, dF)
    return a
