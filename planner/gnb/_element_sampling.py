"""Sampling a solved GNB wire inside its elements (compiled, numba).

From the node states X (nondimensional, see :mod:`planner.gnb._elements`) every element is
sampled at ``spe`` equally spaced fractions u = 0, 1/spe, … of its length (the last node
closes the list): the moment m is the cubic Hermite interpolant of the node moments and
slopes m' = n × t, the heading θ its integral, θ = θ_a + (ℓ/EI)∫₀ᵘ m, the position the
Hermite cubic of the node positions and tangents, and the internal force exactly
n = n_a − f h u + P R90 (r − r_a) (n' = −f + P ν). The energy per element is the same
fourth-order rule as the element equations: ∫κ² ds = ℓ(m_a² + m_b²)/(2EI²) +
ℓ²(m_a m'_a − m_b m'_b)/(6EI²).
"""

from __future__ import annotations

import math

import numba

from planner.types import FloatArray

#: Rows of :func:`sample`'s output.
ROWS = ("s", "x", "y", "heading", "curvature", "axial_force", "shear_force", "bending_moment")


@numba.njit(cache=True)
def sample(
    X: FloatArray,
    h: FloatArray,
    EI: FloatArray,
    c: float,
    f: FloatArray,
    P: float,
    spe: int,
    L: float,
    EIr: float,
    x0: float,
    y0: float,
    out: FloatArray,
    node_s: FloatArray,
    quality: FloatArray,
) -> None:
    """Fill ``out`` (8, n·spe + 1) with the dimensional samples (rows :data:`ROWS`: arc
    length, position, heading, curvature κ = m/EI, axial force n·t, shear force n·ν and
    bending moment EIκ), ``node_s`` (n + 1) with the nondimensional node arc lengths and
    ``quality`` (n) with the nondimensional ∫κ² ds of each element.

    ``L``, ``EIr``: the length and stiffness units; ``(x0, y0)``: the start position.
    """
    n = len(h)
    fs, ms = EIr / (L * L), EIr / L  # force and moment units
    node_s[0] = 0.0
    for i in range(n):
        xa, ya, tha, ma, nxa, nya = X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5]
        xb, yb, thb, mb, nxb, nyb = X[i + 1, 0], X[i + 1, 1], X[i + 1, 2], X[i + 1, 3], X[i + 1, 4], X[i + 1, 5]
        ca, sa, cb, sb = math.cos(tha), math.sin(tha), math.cos(thb), math.sin(thb)
        ell = h[i]
        if c:
            thm = 0.5 * (tha + thb)
            ell *= 1.0 + c * (0.5 * (nxa + nxb) * math.cos(thm) + 0.5 * (nya + nyb) * math.sin(thm))
        node_s[i + 1] = node_s[i] + ell
        dma, dmb = nxa * sa - nya * ca, nxb * sb - nyb * cb  # m' at both nodes
        quality[i] = (ell * (ma * ma + mb * mb) / 2.0 + ell * ell * (ma * dma - mb * dmb) / 6.0) / (EI[i] * EI[i])
        l_EI = ell / EI[i]
        for j in range(spe):
            u = j / spe
            u2, u3 = u * u, u * u * u
            # cubic Hermite basis and its integrals from 0 to u
            b0, b1, b2, b3 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2
            i0, i1 = u - u3 + u2 * u2 / 2, u2 / 2 - 2 * u3 / 3 + u2 * u2 / 4
            i2, i3 = u3 - u2 * u2 / 2, -u3 / 3 + u2 * u2 / 4
            x = b0 * xa + b1 * ell * ca + b2 * xb + b3 * ell * cb
            y = b0 * ya + b1 * ell * sa + b2 * yb + b3 * ell * sb
            m = b0 * ma + b1 * ell * dma + b2 * mb + b3 * ell * dmb
            th = tha + l_EI * (i0 * ma + i1 * ell * dma + i2 * mb + i3 * ell * dmb)
            nx = nxa - f[0] * h[i] * u - P * (y - ya)
            ny = nya - f[1] * h[i] * u + P * (x - xa)
            k = i * spe + j
            _store(out, k, node_s[i] + ell * u, x, y, th, m, nx, ny, EI[i], L, fs, ms, x0, y0)
    _store(out, n * spe, node_s[n], X[n, 0], X[n, 1], X[n, 2], X[n, 3], X[n, 4], X[n, 5], EI[n - 1], L, fs, ms, x0, y0)


@numba.njit(cache=True, inline="always")
def _store(
    out: FloatArray,
    k: int,
    s: float,
    x: float,
    y: float,
    th: float,
    m: float,
    nx: float,
    ny: float,
    EI: float,
    L: float,
    fs: float,
    ms: float,
    x0: float,
    y0: float,
) -> None:
    """One sample, made dimensional, into column k of ``out``."""
    ct, st = math.cos(th), math.sin(th)
    out[0, k] = s * L
    out[1, k] = x * L + x0
    out[2, k] = y * L + y0
    out[3, k] = th
    out[4, k] = m / (EI * L)
    out[5, k] = (nx * ct + ny * st) * fs
    out[6, k] = (ny * ct - nx * st) * fs
    out[7, k] = m * ms
