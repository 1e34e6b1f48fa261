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


@numba.njit(cache=True)
def dimensional(
    samples: FloatArray, kinv: FloatArray, u0: FloatArray, L: float, EI: float, g_over_e: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The result arrays of nondimensional samples (N, NODE): the samples with their
    quaternions made continuous along the wire (q and −q are one rotation), rotations
    (N, 3, 3), body curvatures (N, 3; 1/length), force and moment (N, 3; force, force·length)
    and the peaks (max |u⊥|, max |u_x|, then of the strain u − u0 per unit radius: bending
    max |u⊥ − u0⊥|, torsion max |u_x − u0_x|, von Mises max sqrt(b² + 3 (G/E)² t²))."""
    N = samples.shape[0]
    S = samples.copy()
    for i in range(1, N):
        dot = S[i, 3] * S[i - 1, 3] + S[i, 4] * S[i - 1, 4] + S[i, 5] * S[i - 1, 5] + S[i, 6] * S[i - 1, 6]
        if dot < 0.0:
            for a in range(3, 7):
                S[i, a] = -S[i, a]
    R = np.empty((N, 3, 3))
    u = np.empty((N, 3))
    force = np.empty((N, 3))
    moment = np.empty((N, 3))
    peaks = np.zeros(5)
    for i in range(N):
        matrix(S[i, 3:7], R[i])
        for a in range(3):
            body = R[i, 0, a] * S[i, 10] + R[i, 1, a] * S[i, 11] + R[i, 2, a] * S[i, 12]
            u[i, a] = (kinv[a] * body + u0[a]) / L
            force[i, a] = S[i, 7 + a] * (EI / (L * L))
            moment[i, a] = S[i, 10 + a] * (EI / L)
        wx, wy, wz = u[i, 0] - u0[0] / L, u[i, 1] - u0[1] / L, u[i, 2] - u0[2] / L
        bend = math.sqrt(wy * wy + wz * wz)
        peaks[0] = max(peaks[0], math.sqrt(u[i, 1] ** 2 + u[i, 2] ** 2))
        peaks[1] = max(peaks[1], abs(u[i, 0]))
        peaks[2] = max(peaks[2], bend)
        peaks[3] = max(peaks[3], abs(wx))
        peaks[4] = max(peaks[4], math.sqrt(bend * bend + 3.0 * (g_over_e * wx) ** 2))
    return S, R, u, force, moment, peaks
