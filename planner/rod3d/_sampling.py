"""States between the integrator's samples: cubic Hermite interpolation with the exact
derivatives the rod equations give at the samples (q' = ½ q ⊗ (0, u), m' = n × d1; n is
linear in s under a dead load), so the interpolant is fourth-order accurate in the
sample spacing. Nondimensional, NODE layout (:mod:`planner.rod3d._flow`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.rod3d._rotation import matrix
from planner.types import FloatArray


@numba.njit(cache=True)
def rotations(q: FloatArray) -> FloatArray:
    """Rotation matrices (N, 3, 3) of the quaternions q (N, 4)."""
    out = np.empty((q.shape[0], 3, 3))
    for i in range(q.shape[0]):
        matrix(q[i], out[i])
    return out


def curvatures(R: FloatArray, m: FloatArray, kinv: FloatArray, u0: FloatArray) -> FloatArray:
    """Body curvatures u = K⁻¹ Rᵀ m + u0 (N, 3) at rotations R (N, 3, 3) and moments m (N, 3)."""
    return np.einsum("iba,ib->ia", R, m) * kinv + u0


@numba.njit(cache=True)
def _rates(
    q: FloatArray, m: FloatArray, n: FloatArray, kinv: FloatArray, u0: FloatArray, dq: FloatArray, dm: FloatArray
) -> None:
    """q' = ½ q ⊗ (0, u) and m' = n × d1 at one sample (q of unit length)."""
    R = np.empty((3, 3))
    matrix(q, R)
    u = np.empty(3)
    for a in range(3):
        u[a] = kinv[a] * (R[0, a] * m[0] + R[1, a] * m[1] + R[2, a] * m[2]) + u0[a]
    dq[0] = -0.5 * (q[1] * u[0] + q[2] * u[1] + q[3] * u[2])
    dq[1] = 0.5 * (q[0] * u[0] + q[2] * u[2] - q[3] * u[1])
    dq[2] = 0.5 * (q[0] * u[1] + q[3] * u[0] - q[1] * u[2])
    dq[3] = 0.5 * (q[0] * u[2] + q[1] * u[1] - q[2] * u[0])
    dm[0] = n[1] * R[2, 0] - n[2] * R[1, 0]
    dm[1] = n[2] * R[0, 0] - n[0] * R[2, 0]
    dm[2] = n[0] * R[1, 0] - n[1] * R[0, 0]


@numba.njit(cache=True)
def refine(
    samples: FloatArray, kinv: FloatArray, u0: FloatArray, factor: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rotations (P, 3, 3), moments and forces (P, 3) at ``factor`` equal parts of every
    interval between the equally spaced samples (N + 1, NODE) over u ∈ [0, 1]:
    P = factor·N + 1 points, the samples among them."""
    N = samples.shape[0] - 1
    h = 1.0 / N
    q = np.empty((N + 1, 4))
    for i in range(N + 1):
        norm = math.sqrt(samples[i, 3] ** 2 + samples[i, 4] ** 2 + samples[i, 5] ** 2 + samples[i, 6] ** 2)
        sign = 1.0
        if i > 0:  # one sign along the wire (q and −q are one rotation)
            dot = 0.0
            for a in range(4):
                dot += samples[i, 3 + a] * q[i - 1, a]
            sign = -1.0 if dot < 0.0 else 1.0
        for a in range(4):
            q[i, a] = sign * samples[i, 3 + a] / norm
    dq = np.empty((N + 1, 4))
    dm = np.empty((N + 1, 3))
    for i in range(N + 1):
        _rates(q[i], samples[i, 10:13], samples[i, 7:10], kinv, u0, dq[i], dm[i])
    P = factor * N + 1
    Rf = np.empty((P, 3, 3))
    mf = np.empty((P, 3))
    nf = np.empty((P, 3))
    qk = np.empty(4)
    for i in range(N):
        for k in range(factor):
            t = k / factor
            h00, h10 = (1 + 2 * t) * (1 - t) ** 2, t * (1 - t) ** 2
            h01, h11 = t * t * (3 - 2 * t), t * t * (t - 1)
            p = i * factor + k
            for a in range(4):
                qk[a] = h00 * q[i, a] + h10 * h * dq[i, a] + h01 * q[i + 1, a] + h11 * h * dq[i + 1, a]
            matrix(qk, Rf[p])
            for a in range(3):
                mf[p, a] = (
                    h00 * samples[i, 10 + a]
                    + h10 * h * dm[i, a]
                    + h01 * samples[i + 1, 10 + a]
                    + h11 * h * dm[i + 1, a]
                )
                nf[p, a] = (1 - t) * samples[i, 7 + a] + t * samples[i + 1, 7 + a]
    matrix(q[N], Rf[P - 1])
    mf[P - 1] = samples[N, 10:13]
    nf[P - 1] = samples[N, 7:10]
    return Rf, mf, nf
