"""An independent discrete Kirchhoff rod for the tests (no planner code): N straight segments
of length h = L/N, each with a material frame (a unit quaternion; the tangent is its x-axis),
clamped frames at both ends. Energy ½ Σ θᵀKθ / Δ over neighbouring frames, θ the body
rotation vector between them and Δ their distance along the wire (h, and h/2 next to a
clamp), K = diag(GJ, EI_y, EI_z); the end position is the constraint h Σ d1 = chord.

:meth:`DiscreteRod.minimum` minimises the energy (SLSQP, gradients by central differences
evaluated in one vectorised batch) from the planar shape, optionally perturbed out of the
plane, or restricted to the plane (the frames turn about z only). A planar equilibrium that
is stable in space is a local minimum: perturbed, the minimisation returns to its energy;
one that is unstable in space descends to a lower energy, out of the plane.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize


def _mul(a, b):
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def _conj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _exp(phi):
    a = np.linalg.norm(phi, axis=-1, keepdims=True)
    safe = np.where(a > 1e-12, a, 1.0)
    return np.concatenate([np.cos(a / 2), np.where(a > 1e-12, np.sin(a / 2) / safe, 0.5) * phi], axis=-1)


def _log(q):
    q = q * np.where(q[..., :1] < 0.0, -1.0, 1.0)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    safe = np.where(s > 1e-12, s, 1.0)
    return np.where(s > 1e-12, 2.0 * np.arctan2(s, q[..., :1]) / safe, 2.0) * v


def _tangent(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=-1)


def _about_z(theta):
    t = np.asarray(theta, float)
    return np.stack([np.cos(t / 2), 0 * t, 0 * t, np.sin(t / 2)], axis=-1)


class DiscreteRod:
    """The discrete rod between the clamps of a planar shape (``s``, ``x``, ``y``, ``heading``
    arrays, e.g. a GNBResult) with stiffnesses ``GJ``, ``EI`` (both bending axes)."""

    def __init__(self, shape, EI: float, GJ: float, segments: int = 30):
        L = float(shape.s[-1] - shape.s[0])
        self.n = segments
        self.h = L / segments
        mid = shape.s[0] + (np.arange(segments) + 0.5) * self.h
        self.q0 = _about_z(np.interp(mid, shape.s, shape.heading))
        self.qa, self.qb = _about_z(shape.heading[0]), _about_z(shape.heading[-1])
        self.chord = np.array([shape.x[-1] - shape.x[0], shape.y[-1] - shape.y[0], 0.0])
        self.K = np.array([GJ, EI, EI])
        self.gaps = np.concatenate([[self.h / 2], np.full(segments - 1, self.h), [self.h / 2]])

    def _frames(self, phi):
        return _mul(_exp(phi.reshape(phi.shape[:-1] + (self.n, 3))), self.q0)

    def energy(self, phi):
        """Energies (N·mm) of frames turned by world rotation vectors ``phi`` (..., 3N) from the planar ones."""
        q = self._frames(phi)
        ends = np.broadcast_to(self.qa, q.shape[:-2] + (1, 4)), np.broadcast_to(self.qb, q.shape[:-2] + (1, 4))
        chain = np.concatenate([ends[0], q, ends[1]], axis=-2)
        theta = _log(_mul(_conj(chain[..., :-1, :]), chain[..., 1:, :]))
        return 0.5 * np.sum(theta**2 * self.K / self.gaps[:, None], axis=(-2, -1))

    def gap(self, phi):
        """End position error h Σ d1 − chord (..., 3), mm."""
        return self.h * _tangent(self._frames(phi)).sum(axis=-2) - self.chord

    def _jacobian(self, f, phi, step=1e-7):
        d = step * np.eye(phi.size)
        return (f(phi + d) - f(phi - d)) / (2 * step)

    def minimum(self, perturbation: float = 0.0, planar: bool = False):
        """(energy, frames' rotation vectors (N, 3), largest distance of the centre line from the
        plane (mm)) of the minimisation from the planar frames; ``perturbation``: the frames
        first turned about the chord by that amplitude (rad) times sin(πs/L), out of the
        plane; ``planar``: turn about z only."""
        keep = np.zeros((self.n, 3), bool)
        keep[:, 2] = True
        if not planar:
            keep[:] = True
        axis = self.chord / np.linalg.norm(self.chord)
        start = perturbation * np.sin(np.pi * (np.arange(self.n) + 0.5) / self.n)[:, None] * axis
        rows = slice(0, 2) if planar else slice(0, 3)

        def full(v):
            phi = np.broadcast_to(start, v.shape[:-1] + (self.n, 3)).copy()
            phi[..., keep] = v
            return phi.reshape(v.shape[:-1] + (3 * self.n,))

        def fun(v):
            return float(self.energy(full(v)))

        def con(v):
            return self.gap(full(v))[..., rows]

        res = minimize(
            fun,
            start[keep],
            jac=lambda v: self._jacobian(lambda u: self.energy(full(u)), v),
            constraints=[{"type": "eq", "fun": con, "jac": lambda v: self._jacobian(con, v).T}],
            method="SLSQP",
            options={"maxiter": 3000, "ftol": 1e-13},
        )
        assert res.success, res.message
        assert np.abs(con(res.x)).max() < 1e-8 * self.h * self.n
        phi = full(res.x).reshape(self.n, 3)
        centre = np.cumsum(self.h * _tangent(self._frames(phi.ravel())), axis=0)
        return float(res.fun), phi, float(np.abs(centre[:, 2]).max())
