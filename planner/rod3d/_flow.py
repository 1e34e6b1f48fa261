"""The Kirchhoff rod's equations and their variational equations, integrated (compiled RK).

Nondimensional (arc length and positions over L, moments times L/EI_ref, forces times
L²/EI_ref, stiffnesses over EI_ref, curvatures times L, loads per length times L³/EI_ref).
World components; n is the force and m the moment the part beyond s exerts on the part
before s (so the start gripper holds −n(0), −m(0), the end gripper n(L), m(L)):

    r' = d1 = R e1,   R' = R û,   u = K⁻¹ Rᵀ m + u0,   n' = −f,   m' = n × d1,

with K = diag(GJ, EI_y, EI_z) about the material axes d1, d2, d3 (the columns of R) and
u0 the natural curvature (body components). The rotation is a quaternion q (R' = R û is
q' = ½ q ⊗ (0, u); R is formed from q/|q|, so the integrator's drift of |q| never enters);
the force is exact, n(s) = n_a − f (s − s_a) on a segment; the energy ½ ∫ (u − u0)·K(u − u0)
is integrated alongside (E' = ½ Rᵀm · K⁻¹ Rᵀm).

Variational equations, for perturbations (δr, δθ, δn, δm) with δθ the world rotation vector
(R → exp(δθ̂) R):

    δr' = δθ × d1,   δθ' = C (δm + m × δθ),   δn' = 0,   δm' = δn × d1 + n × (δθ × d1),

C = R K⁻¹ Rᵀ. δr feeds nothing back, so the 12 × 12 transfer matrix of a segment (the
seed's field transfer matrix, here exact to the integrator's order) needs 9 integrated
columns, those of δθ, δn and δm at its start.

Integration: an explicit Runge–Kutta method of the tableau passed in (:data:`RK6`, Butcher's
seven-stage sixth-order method, by default), fixed steps.
"""

from __future__ import annotations

import numba
import numpy as np

from planner.types import FloatArray

#: Node state layout: position 0–2, quaternion 3–6, force 7–9, moment 10–12.
NODE = 13
#: Integrated state: position 0–2, quaternion 3–6, moment 7–9, energy 10.
STATE = 11
#: A segment's end: the node layout plus the segment's energy at 13.
END = 14


def _butcher6() -> tuple[FloatArray, FloatArray, FloatArray]:
    """Butcher's seven-stage, sixth-order explicit Runge–Kutta method (Butcher 1964;
    Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5)."""
    a = np.zeros((7, 7))
    a[1, 0] = 1 / 3
    a[2, 1] = 2 / 3
    a[3, :3] = [1 / 12, 1 / 3, -1 / 12]
    a[4, :4] = [-1 / 16, 9 / 8, -3 / 16, -3 / 8]
    a[5, :5] = [0.0, 9 / 8, -3 / 8, -3 / 4, 1 / 2]
    a[6, :6] = [9 / 44, -9 / 11, 63 / 44, 18 / 11, 0.0, -16 / 11]
    b = np.array([11 / 120, 0.0, 27 / 40, 27 / 40, -4 / 15, -4 / 15, 11 / 120])
    return a, b, a.sum(axis=1)


#: (a, b, c) of the default method and its order.
RK6 = _butcher6()
ORDER = 6


@numba.njit(cache=True, error_model="numpy")
def _rates(
    y: FloatArray,
    n0: float,
    n1: float,
    n2: float,
    kinv: FloatArray,
    u0: FloatArray,
    cols: int,
    Vn: FloatArray,
    dy: FloatArray,
    st: int,
) -> None:
    """Derivatives of the flat state ``y`` into ``dy[st]``: the rod's state (STATE entries)
    and, after it, ``cols`` variational columns stored row-major as (9, cols) (δr, δθ, δm;
    δn = ``Vn`` (3, cols), constant), at force (n0, n1, n2)."""
    qw, qx, qy, qz = y[3], y[4], y[5], y[6]
    sq = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    r00 = 1.0 - sq * (qy * qy + qz * qz)
    r01 = sq * (qx * qy - qw * qz)
    r02 = sq * (qx * qz + qw * qy)
    r10 = sq * (qx * qy + qw * qz)
    r11 = 1.0 - sq * (qx * qx + qz * qz)
    r12 = sq * (qy * qz - qw * qx)
    r20 = sq * (qx * qz - qw * qy)
    r21 = sq * (qy * qz + qw * qx)
    r22 = 1.0 - sq * (qx * qx + qy * qy)
    m0, m1, m2 = y[7], y[8], y[9]
    b0 = r00 * m0 + r10 * m1 + r20 * m2
    b1 = r01 * m0 + r11 * m1 + r21 * m2
    b2 = r02 * m0 + r12 * m1 + r22 * m2
    w0, w1, w2 = kinv[0] * b0, kinv[1] * b1, kinv[2] * b2
    u_0, u_1, u_2 = w0 + u0[0], w1 + u0[1], w2 + u0[2]
    dy[st, 0], dy[st, 1], dy[st, 2] = r00, r10, r20
    dy[st, 3] = -0.5 * (qx * u_0 + qy * u_1 + qz * u_2)
    dy[st, 4] = 0.5 * (qw * u_0 + qy * u_2 - qz * u_1)
    dy[st, 5] = 0.5 * (qw * u_1 + qz * u_0 - qx * u_2)
    dy[st, 6] = 0.5 * (qw * u_2 + qx * u_1 - qy * u_0)
    dy[st, 7] = n1 * r20 - n2 * r10
    dy[st, 8] = n2 * r00 - n0 * r20
    dy[st, 9] = n0 * r10 - n1 * r00
    dy[st, 10] = 0.5 * (b0 * w0 + b1 * w1 + b2 * w2)
    if cols == 0:
        return
    t0, t1, t2 = r00, r10, r20
    k0, k1, k2 = kinv[0], kinv[1], kinv[2]
    # C = R K⁻¹ Rᵀ (symmetric)
    c00 = k0 * r00 * r00 + k1 * r01 * r01 + k2 * r02 * r02
    c11 = k0 * r10 * r10 + k1 * r11 * r11 + k2 * r12 * r12
    c22 = k0 * r20 * r20 + k1 * r21 * r21 + k2 * r22 * r22
    c01 = k0 * r00 * r10 + k1 * r01 * r11 + k2 * r02 * r12
    c02 = k0 * r00 * r20 + k1 * r01 * r21 + k2 * r02 * r22
    c12 = k0 * r10 * r20 + k1 * r11 * r21 + k2 * r12 * r22
    o = STATE
    for k in range(cols):
        a0, a1, a2 = y[o + 3 * cols + k], y[o + 4 * cols + k], y[o + 5 * cols + k]  # δθ
        # δθ × d1
        x0 = a1 * t2 - a2 * t1
        x1 = a2 * t0 - a0 * t2
        x2 = a0 * t1 - a1 * t0
        dy[st, o + k], dy[st, o + cols + k], dy[st, o + 2 * cols + k] = x0, x1, x2
        # δm + m × δθ
        e0 = y[o + 6 * cols + k] + m1 * a2 - m2 * a1
        e1 = y[o + 7 * cols + k] + m2 * a0 - m0 * a2
        e2 = y[o + 8 * cols + k] + m0 * a1 - m1 * a0
        dy[st, o + 3 * cols + k] = c00 * e0 + c01 * e1 + c02 * e2
        dy[st, o + 4 * cols + k] = c01 * e0 + c11 * e1 + c12 * e2
        dy[st, o + 5 * cols + k] = c02 * e0 + c12 * e1 + c22 * e2
        # δn × d1 + n × (δθ × d1)
        g0, g1, g2 = Vn[0, k], Vn[1, k], Vn[2, k]
        dy[st, o + 6 * cols + k] = g1 * t2 - g2 * t1 + n1 * x2 - n2 * x1
        dy[st, o + 7 * cols + k] = g2 * t0 - g0 * t2 + n2 * x0 - n0 * x2
        dy[st, o + 8 * cols + k] = g0 * t1 - g1 * t0 + n0 * x1 - n1 * x0


@numba.njit(cache=True, error_model="numpy")
def integrate(
    y: FloatArray,
    n_a: FloatArray,
    cols: int,
    Vn: FloatArray,
    length: float,
    steps: int,
    f: FloatArray,
    kinv: FloatArray,
    u0: FloatArray,
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    samples: FloatArray,
    first: int,
    columns: FloatArray,
) -> None:
    """Integrate the flat state ``y`` (the rod's STATE, then ``cols`` variational columns
    row-major as (9, cols)) in place over ``length`` in ``steps`` steps, from force ``n_a``;
    with ``samples`` non-empty, write the node-layout state (position, quaternion, force,
    moment) at every step into rows ``first`` … ``first + steps`` (the start included), and
    with ``columns`` non-empty (steps + 1, 9·cols) the variational columns at every step."""
    stages = len(b)
    size = y.shape[0]
    hs = length / steps
    ks = np.empty((stages, size))
    tmp = np.empty(size)
    record = samples.shape[0] > 0
    keep = columns.shape[0] > 0
    for i in range(steps):
        if record:
            _record(y, n_a, f, i * hs, samples[first + i])
        if keep:
            columns[i] = y[STATE:]
        for st in range(stages):
            for r in range(size):
                tmp[r] = y[r]
            for p in range(st):
                coef = hs * a[st, p]
                if coef != 0.0:
                    for r in range(size):
                        tmp[r] += coef * ks[p, r]
            tau = (i + c[st]) * hs
            _rates(tmp, n_a[0] - f[0] * tau, n_a[1] - f[1] * tau, n_a[2] - f[2] * tau, kinv, u0, cols, Vn, ks, st)
        for st in range(stages):
            coef = hs * b[st]
            if coef != 0.0:
                for r in range(size):
                    y[r] += coef * ks[st, r]
    if record:
        _record(y, n_a, f, length, samples[first + steps])
    if keep:
        columns[steps] = y[STATE:]


@numba.njit(cache=True)
def _record(y: FloatArray, n_a: FloatArray, f: FloatArray, tau: float, row: FloatArray) -> None:
    """The node-layout state at local arc length ``tau`` into ``row``."""
    row[0:7] = y[0:7]
    for r in range(3):
        row[7 + r] = n_a[r] - f[r] * tau
    row[10:13] = y[7:10]


@numba.njit(cache=True)
def shoot(
    X: FloatArray,
    h: float,
    steps: int,
    f: FloatArray,
    kinv: FloatArray,
    u0: FloatArray,
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    ends: FloatArray,
    G: FloatArray,
    samples: FloatArray,
) -> None:
    """Integrate every segment j (length ``h``, ``steps`` steps) from its node state X[j]
    (NODE layout; segments = len(ends)) to its end, ``ends[j]`` (END layout). With ``G``
    non-empty (segments, 12, 12), also each segment's transfer matrix in the minimal
    coordinates (δr, δθ, δn, δm); with ``samples`` non-empty (segments·steps + 1, NODE), the
    states at every step (each segment's from its own node)."""
    segments = ends.shape[0]
    jac = G.shape[0] > 0
    cols = 9 if jac else 0
    y = np.empty(STATE + 9 * cols)
    Vn = np.zeros((3, cols))
    for k in range(3, 6):
        if jac:
            Vn[k - 3, k] = 1.0
    o = STATE
    for j in range(segments):
        y[0:7] = X[j, 0:7]
        y[7:10] = X[j, 10:13]
        y[10] = 0.0
        if jac:
            y[o:] = 0.0
            for k in range(3):
                y[o + (3 + k) * cols + k] = 1.0  # δθ columns
                y[o + (6 + k) * cols + 6 + k] = 1.0  # δm columns
        integrate(y, X[j, 7:10], cols, Vn, h, steps, f, kinv, u0, a, b, c, samples, j * steps, np.empty((0, 0)))
        ends[j, 0:7] = y[0:7]
        for r in range(3):
            ends[j, 7 + r] = X[j, 7 + r] - f[r] * h
        ends[j, 10:13] = y[7:10]
        ends[j, 13] = y[10]
        if jac:
            g = G[j]
            g[:, :] = 0.0
            for r in range(3):
                g[r, r] = 1.0
                g[6 + r, 6 + r] = 1.0
                for k in range(9):
                    g[r, 3 + k] = y[o + r * cols + k]
                    g[3 + r, 3 + k] = y[o + (3 + r) * cols + k]
                    g[9 + r, 3 + k] = y[o + (6 + r) * cols + k]
