"""Rotations for the 3D rod: unit quaternions (w, x, y, z), rotation matrices and rotation
vectors, compiled (numba) so the integrator and the Newton iteration share them.

Conventions: a quaternion q = (w, x, y, z) rotates v to q ⊗ (0, v) ⊗ q*; its matrix
:func:`matrix` acts on column vectors (world = R · body). A rotation vector φ (rad) is the
axis times the angle; :func:`from_rotvec` and :func:`rotvec` are exp and log between them
and quaternions, with the angle of ``rotvec`` in [0, π]. Perturbations are taken on the
left, in world components: R → exp(φ̂) R.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.types import FloatArray

#: Below this angle (rad) the series of :func:`left_jacobian_inverse` replaces its closed form.
_SMALL_ANGLE = 1e-4


@numba.njit(cache=True)
def matrix(q: FloatArray, out: FloatArray) -> None:
    """The rotation matrix of the quaternion ``q`` (normalised here: any non-zero length),
    written into ``out`` (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    s = 2.0 / (w * w + x * x + y * y + z * z)
    out[0, 0] = 1.0 - s * (y * y + z * z)
    out[0, 1] = s * (x * y - w * z)
    out[0, 2] = s * (x * z + w * y)
    out[1, 0] = s * (x * y + w * z)
    out[1, 1] = 1.0 - s * (x * x + z * z)
    out[1, 2] = s * (y * z - w * x)
    out[2, 0] = s * (x * z - w * y)
    out[2, 1] = s * (y * z + w * x)
    out[2, 2] = 1.0 - s * (x * x + y * y)


@numba.njit(cache=True)
def from_matrix(R: FloatArray, out: FloatArray) -> None:
    """The unit quaternion (w ≥ 0) of the rotation matrix ``R``, into ``out`` (4,)
    (Shepperd's method: the largest of the four squared components first)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    big = max(tr, R[0, 0], R[1, 1], R[2, 2])
    if big == tr:
        w = 0.5 * math.sqrt(1.0 + tr)
        k = 0.25 / w
        out[0], out[1], out[2], out[3] = w, (R[2, 1] - R[1, 2]) * k, (R[0, 2] - R[2, 0]) * k, (R[1, 0] - R[0, 1]) * k
    elif big == R[0, 0]:
        x = 0.5 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        k = 0.25 / x
        out[0], out[1], out[2], out[3] = (R[2, 1] - R[1, 2]) * k, x, (R[0, 1] + R[1, 0]) * k, (R[0, 2] + R[2, 0]) * k
    elif big == R[1, 1]:
        y = 0.5 * math.sqrt(1.0 - R[0, 0] + R[1, 1] - R[2, 2])
        k = 0.25 / y
        out[0], out[1], out[2], out[3] = (R[0, 2] - R[2, 0]) * k, (R[0, 1] + R[1, 0]) * k, y, (R[1, 2] + R[2, 1]) * k
    else:
        z = 0.5 * math.sqrt(1.0 - R[0, 0] - R[1, 1] + R[2, 2])
        k = 0.25 / z
        out[0], out[1], out[2], out[3] = (R[1, 0] - R[0, 1]) * k, (R[0, 2] + R[2, 0]) * k, (R[1, 2] + R[2, 1]) * k, z
    if out[0] < 0.0:
        for i in range(4):
            out[i] = -out[i]


@numba.njit(cache=True)
def multiply(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """The quaternion product a ⊗ b into ``out`` (not aliasing a or b)."""
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]


@numba.njit(cache=True)
def from_rotvec(phi: FloatArray, out: FloatArray) -> None:
    """exp: the unit quaternion of the rotation vector ``phi`` into ``out``."""
    angle = math.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    half = 0.5 * angle
    # sin(half)/angle, with its series for tiny angles (exact to rounding below 1e-4)
    k = math.sin(half) / angle if angle > _SMALL_ANGLE else 0.5 - angle * angle / 48.0
    out[0] = math.cos(half)
    out[1], out[2], out[3] = k * phi[0], k * phi[1], k * phi[2]


@numba.njit(cache=True)
def rotvec(q: FloatArray, out: FloatArray) -> None:
    """log: the rotation vector (angle in [0, π]) of the quaternion ``q`` (any non-zero
    length) into ``out``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    v = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(v, w)
    k = angle / v if v > 0.0 else 2.0 / w
    out[0], out[1], out[2] = k * x, k * y, k * z


@numba.njit(cache=True)
def left_jacobian_inverse(phi: FloatArray, out: FloatArray) -> None:
    """J_l⁻¹(φ) into ``out`` (3, 3): log(exp(δ̂) exp(φ̂)) = φ + J_l⁻¹(φ) δ + O(δ²), i.e.
    I − ½ φ̂ + (1/θ² − cot(θ/2)/(2θ)) φ̂², θ = |φ| (series 1/12 + θ²/720 near 0).
    The right inverse Jacobian is its transpose."""
    a, b, c = phi[0], phi[1], phi[2]
    t2 = a * a + b * b + c * c
    t = math.sqrt(t2)
    if t < _SMALL_ANGLE:
        k = 1.0 / 12.0 + t2 / 720.0
    else:
        k = 1.0 / t2 - 0.5 / (t * math.tan(0.5 * t))
    # φ̂² = φ φᵀ − θ² I
    for i in range(3):
        for j in range(3):
            out[i, j] = k * phi[i] * phi[j]
        out[i, i] += 1.0 - k * t2
    out[0, 1] += 0.5 * c
    out[0, 2] -= 0.5 * b
    out[1, 0] -= 0.5 * c
    out[1, 2] += 0.5 * a
    out[2, 0] += 0.5 * b
    out[2, 1] -= 0.5 * a


@numba.njit(cache=True)
def matrices(q: FloatArray) -> FloatArray:
    """Rotation matrices (N, 3, 3) of the quaternions q (N, 4)."""
    out = np.empty((q.shape[0], 3, 3))
    for i in range(q.shape[0]):
        matrix(q[i], out[i])
    return out


@numba.njit(cache=True)
def quaternions(R: FloatArray) -> FloatArray:
    """Unit quaternions (N, 4), w ≥ 0, of the rotation matrices R (N, 3, 3)."""
    out = np.empty((R.shape[0], 4))
    for i in range(R.shape[0]):
        from_matrix(R[i], out[i])
    return out


def quaternion_of(R: FloatArray) -> FloatArray:
    """The unit quaternion (w ≥ 0) of a rotation matrix (a new array)."""
    out = np.empty(4)
    from_matrix(np.ascontiguousarray(R, dtype=float), out)
    return out


def matrix_of(q: FloatArray) -> FloatArray:
    """The rotation matrix of a quaternion (a new array)."""
    out = np.empty((3, 3))
    matrix(np.ascontiguousarray(q, dtype=float), out)
    return out
