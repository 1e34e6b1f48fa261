"""Independent reference for the rod3d tests: single shooting on the Kirchhoff rod in space.

This module imports nothing from :mod:`planner.rod3d` (nor from :mod:`planner.gnb`). It
writes the equations in the *body* frame (the solver under test uses world components),
with Euler parameters for the rotation, and integrates them with
``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-12) in nondimensional form
(lengths over L, stiffnesses over EI_z):

    r' = R e1,   q' = ½ q ⊗ (0, u),   u = K⁻¹ m_b + u0,
    n_b' = −u × n_b − Rᵀ f,   m_b' = n_b × e1 − u × m_b,   E' = ½ m_b · K⁻¹ m_b,

with n_b = Rᵀ n, m_b = Rᵀ m the body components of the force and moment the part beyond s
exerts on the part before s. The unknowns are the start costates
a = (m_b(0) L/EI_z, n_b(0) L²/EI_z) (the start frame's components); between two clamped
poses ``scipy.optimize.root`` (hybr) finds them from a guess. The conjugate-point test of
Bretl & McCarthy (det ∂(r/L, θ)(s)/∂a changes sign on (0, L] ⇔ unstable) uses a central
finite-difference Jacobian of the dense solutions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root
from scipy.spatial.transform import Rotation

RTOL = 1e-12
ATOL = 1e-12


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of the Euler parameters (w, x, y, z), normalised."""
    w, x, y, z = q / np.sqrt(q @ q)
    return np.array(
        [
            [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
        ]
    )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _rhs(kinv: np.ndarray, u0: np.ndarray, f: np.ndarray):
    def rhs(_s: float, z: np.ndarray) -> np.ndarray:
        q, nb, mb = z[3:7], z[7:10], z[10:13]
        R = _quat_matrix(q)
        u = kinv * mb + u0
        w, v = q[0], q[1:]
        out = np.empty(14)
        out[0:3] = R[:, 0]
        out[3] = -0.5 * (v @ u)
        out[4:7] = 0.5 * (w * u + _cross(v, u))
        out[7:10] = -_cross(u, nb) - R.T @ f
        out[10:13] = np.array([0.0, nb[2], -nb[1]]) - _cross(u, mb)  # n_b × e1 − u × m_b
        out[13] = 0.5 * (mb @ (kinv * mb))
        return out

    return rhs


@dataclass(frozen=True)
class Shot:
    """A shot from the start pose with costates ``a``, sampled at ``s`` (fractions of L):
    positions (N, 3), rotations (N, 3, 3), force and moment in world components (N, 3), and
    the elastic energy (dimensional)."""

    a: np.ndarray
    s: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    energy: float


@dataclass(frozen=True)
class Rod:
    """Dimensional data: length, (GJ, EI_y, EI_z), dead load per length (world), u0 (body)."""

    length: float
    stiffness: np.ndarray
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    u0: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def shoot(self, p0: np.ndarray, R0: np.ndarray, a: np.ndarray, s: np.ndarray | None = None) -> Shot:
        """Integrate from (p0, R0) with costates ``a``; samples at the fractions ``s``
        (default: the end only)."""
        L, EI = self.length, self.stiffness[2]
        kinv = EI / self.stiffness
        f = self.gravity * L**3 / EI
        q0 = Rotation.from_matrix(R0).as_quat()  # (x, y, z, w)
        z0 = np.concatenate([[0.0, 0.0, 0.0, q0[3], q0[0], q0[1], q0[2]], a[3:], a[:3], [0.0]])
        t_eval = np.array([1.0]) if s is None else np.asarray(s, dtype=float)
        sol = solve_ivp(
            _rhs(kinv, self.u0 * L, f), (0.0, 1.0), z0, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=t_eval
        )
        if sol.status != 0:
            raise RuntimeError(sol.message)
        Z = sol.y.T
        Rs = np.array([_quat_matrix(z[3:7]) for z in Z])
        return Shot(
            a=np.asarray(a, dtype=float),
            s=t_eval,
            positions=p0 + L * Z[:, 0:3],
            rotations=Rs,
            force=np.einsum("iab,ib->ia", Rs, Z[:, 7:10]) * EI / L**2,
            moment=np.einsum("iab,ib->ia", Rs, Z[:, 10:13]) * EI / L,
            energy=float(Z[-1, 13]) * EI / L,
        )

    def end_error(self, p0: np.ndarray, R0: np.ndarray, a: np.ndarray, p1: np.ndarray, R1: np.ndarray) -> np.ndarray:
        """(r(L) − p1)/L and the rotation vector of R1ᵀ R(L)."""
        shot = self.shoot(p0, R0, a)
        return np.concatenate(
            [
                (shot.positions[-1] - p1) / self.length,
                Rotation.from_matrix(R1.T @ shot.rotations[-1]).as_rotvec(),
            ]
        )

    def solve(self, p0: np.ndarray, R0: np.ndarray, p1: np.ndarray, R1: np.ndarray, guess: np.ndarray) -> Shot:
        """The equilibrium between (p0, R0) and (p1, R1) from the costate ``guess``
        (scipy root, hybr, xtol 1e-13); raises if the end error stays above 1e-10."""
        sol = root(lambda a: self.end_error(p0, R0, a, p1, R1), guess, method="hybr", options={"xtol": 1e-13})
        err = np.abs(self.end_error(p0, R0, sol.x, p1, R1)).max()
        if err > 1e-10:
            raise RuntimeError(f"reference shooting did not converge: end error {err:.2e} ({sol.message})")
        return self.shoot(p0, R0, sol.x, np.linspace(0.0, 1.0, 201))

    def det_j(self, p0: np.ndarray, R0: np.ndarray, a: np.ndarray, s: np.ndarray, eps: float = 1e-4) -> np.ndarray:
        """det ∂(r/L, θ)(s)/∂a at the fractions ``s`` (central differences; θ the body
        rotation vector of the perturbed rotation against the unperturbed one)."""
        base = self.shoot(p0, R0, a, s)
        J = np.empty((len(s), 6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = eps
            plus, minus = self.shoot(p0, R0, a + e, s), self.shoot(p0, R0, a - e, s)
            J[:, :3, k] = (plus.positions - minus.positions) / (2 * eps * self.length)
            for i in range(len(s)):
                J[i, 3:, k] = (
                    Rotation.from_matrix(base.rotations[i].T @ plus.rotations[i]).as_rotvec()
                    - Rotation.from_matrix(base.rotations[i].T @ minus.rotations[i]).as_rotvec()
                ) / (2 * eps)
        return np.linalg.det(J)

    def stable(self, p0: np.ndarray, R0: np.ndarray, a: np.ndarray) -> bool:
        """No conjugate point: det J keeps its sign on [0.05, 1] (101 points)."""
        d = self.det_j(p0, R0, a, np.linspace(0.05, 1.0, 101))
        return bool(np.all(d > 0) or np.all(d < 0))
