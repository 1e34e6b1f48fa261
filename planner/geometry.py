"""Planar geometry shared by every curve family: :class:`Curve` (and :class:`~planner.pose.Pose`).

Conventions:

* angles are radians, counter-clockwise from +x;
* lengths are in whatever unit the caller's numbers are in (configs use millimetres);
* ``heading`` arrays are *unwrapped* (continuous, may leave (-pi, pi]) so that total
  turning is ``heading[-1] - heading[0]``;
* ``curvature`` is signed: positive when the curve turns left (counter-clockwise).

Every curve family (Bézier, splines, NURBS, CBS, GNB, ...) produces a :class:`Curve`, so
fairness metrics and plots treat all families alike. A family that has an exact
parametric form implements :class:`ParametricCurve`; :func:`curve_from_parametric`
samples it and keeps a reference to it in ``Curve.source`` so that
:mod:`planner.curves.fairness` can integrate the exact derivatives instead of the samples.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.errors import InputError
from planner.pose import Pose, poses_to_array, wrap_angle
from planner.types import FloatArray

#: Most samples a curve is sampled or resampled to (:func:`curve_from_parametric`,
#: :meth:`Curve.resample`): bounds the memory and time of every sampling.
MAX_SAMPLES = 1_000_000
#: Floor of a chord-error tolerance relative to the curve's size (bounding-box diagonal): below it
#: the bound is lost in the rounding of the positions (:mod:`planner.motion.path`, the blade job).
MIN_RELATIVE_CHORD_ERROR = 1e-9

# 8-point Gauss-Legendre rule on [0, 1], used for arc-length integration.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


@runtime_checkable
class ParametricCurve(Protocol):
    """A planar curve x(t), t in ``domain``, with exact derivatives of any order.

    ``breakpoints`` lists the parameter values (including both ends) between which the
    curve is smooth (C-infinity); adaptive quadrature splits there.
    """

    @property
    def domain(self) -> tuple[float, float]: ...

    @property
    def breakpoints(self) -> FloatArray: ...

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Points, shape (len(t), 2)."""
        ...

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """``order``-th derivative with respect to t, shape (len(t), 2)."""
        ...


def parametric_curvature(d1: FloatArray, d2: FloatArray) -> FloatArray:
    """Signed curvature (x'y'' - y'x'') / |x'|^3 from first and second derivatives, shape (N, 2)."""
    speed = np.hypot(d1[:, 0], d1[:, 1])
    if np.any(speed == 0.0):
        raise InputError("curve has a singular point (zero parametric speed); curvature is undefined there")
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3


def _arc_lengths_between(curve: ParametricCurve, a: FloatArray, b: FloatArray) -> FloatArray:
    """Arc length from parameter ``a[i]`` to ``b[i]`` (negative if b < a), 8-point Gauss each."""
    nodes = a[:, None] + (b - a)[:, None] * _GL_X[None, :]
    d1 = curve.derivative(nodes.ravel(), 1)
    speed = np.hypot(d1[:, 0], d1[:, 1]).reshape(nodes.shape)
    return (b - a) * (speed @ _GL_W)


def arc_length_parametric(curve: ParametricCurve, t: FloatArray) -> FloatArray:
    """Cumulative arc length at the increasing parameter values ``t`` (8-point Gauss per interval)."""
    t = np.asarray(t, dtype=float)
    return np.concatenate([[0.0], np.cumsum(_arc_lengths_between(curve, t[:-1], t[1:]))])


def curve_from_parametric(
    curve: ParametricCurve,
    samples: int = 401,
    *,
    label: str = "",
    closed: bool = False,
) -> Curve:
    """Sample a parametric curve into a :class:`Curve`.

    Samples are uniform in the parameter within each smooth piece (so breakpoints are
    always samples); arc length is integrated exactly to ~1e-14 relative per interval by
    Gauss-Legendre quadrature, so ``length`` does not depend on the sample count.
    """
    samples = validate.integer("samples", samples, low=2, high=MAX_SAMPLES)
    bps = np.asarray(curve.breakpoints, dtype=float)
    pieces = len(bps) - 1
    per_piece = max(2, int(math.ceil((samples - 1) / pieces)) + 1)
    t = np.unique(np.concatenate([np.linspace(bps[i], bps[i + 1], per_piece) for i in range(pieces)]))
    pts = curve.evaluate(t)
    d1 = curve.derivative(t, 1)
    d2 = curve.derivative(t, 2)
    s = arc_length_parametric(curve, t)
    heading = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
    kappa = parametric_curvature(d1, d2)
    return Curve(
        s=s,
        x=pts[:, 0],
        y=pts[:, 1],
        heading=heading,
        curvature=kappa,
        closed=closed,
        label=label,
        source=curve,
        parameter=t,
    )


@dataclass(frozen=True, eq=False)
class Curve:
    """A sampled planar curve, the common result type of every family.

    Arrays (all of the same length N >= 2): ``s`` arc length from the start (increasing),
    ``x``, ``y`` positions, ``heading`` (unwrapped, radians) and signed ``curvature``
    (1/length unit). ``closed`` marks a contour whose last sample joins the first.
    ``source`` is the exact parametric curve when there is one, ``parameter`` its
    parameter at each sample. ``info`` holds what a solver reports (iterations, residual, ...).
    Subclasses (CBS, GNB results) add their own fields.
    """

    s: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    curvature: FloatArray
    closed: bool = False
    label: str = ""
    source: ParametricCurve | None = None
    parameter: FloatArray | None = None
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = None
        for name in ("s", "x", "y", "heading", "curvature"):
            arr = validate.array(f"Curve.{name}", getattr(self, name), allow="any")
            if arr.ndim != 1:
                raise InputError(f"Curve.{name} must be one-dimensional, got shape {arr.shape}")
            if n is None:
                n = arr.shape[0]
            elif arr.shape[0] != n:
                raise InputError(f"Curve.{name} has {arr.shape[0]} samples, expected {n}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if n is None or n < 2:
            raise InputError("a Curve needs at least 2 samples")
        if (self.s[1:] < self.s[:-1]).any():
            raise InputError("Curve.s must be non-decreasing")

    @property
    def length(self) -> float:
        """Total arc length."""
        return float(self.s[-1] - self.s[0])

    @property
    def points(self) -> FloatArray:
        """Positions, shape (N, 2)."""
        return np.column_stack([self.x, self.y])

    @property
    def start(self) -> Pose:
        """Pose at the first sample."""
        return Pose(float(self.x[0]), float(self.y[0]), float(self.heading[0]))

    @property
    def end(self) -> Pose:
        """Pose at the last sample."""
        return Pose(float(self.x[-1]), float(self.y[-1]), float(self.heading[-1]))

    @property
    def total_turning(self) -> float:
        """heading(end) - heading(start), radians (unwrapped, so it may exceed 2*pi)."""
        return float(self.heading[-1] - self.heading[0])

    def at(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Interpolate (x, y, heading, curvature) at arc lengths ``s``.

        Positions use cubic Hermite interpolation with the sampled tangents (third-order
        accurate in the spacing); heading and curvature are interpolated linearly.
        """
        q = np.atleast_1d(validate.array("s", s))
        if np.any(q < self.s[0] - 1e-9 * max(1.0, self.length)) or np.any(
            q > self.s[-1] + 1e-9 * max(1.0, self.length)
        ):
            raise InputError(f"arc length outside [{self.s[0]:g}, {self.s[-1]:g}]")
        q = np.clip(q, self.s[0], self.s[-1])
        i = np.clip(np.searchsorted(self.s, q, side="right") - 1, 0, len(self.s) - 2)
        h = self.s[i + 1] - self.s[i]
        safe_h = np.where(h > 0, h, 1.0)
        u = np.where(h > 0, (q - self.s[i]) / safe_h, 0.0)
        h00 = 2 * u**3 - 3 * u**2 + 1
        h10 = u**3 - 2 * u**2 + u
        h01 = -2 * u**3 + 3 * u**2
        h11 = u**3 - u**2
        tx, ty = np.cos(self.heading), np.sin(self.heading)
        x = h00 * self.x[i] + h10 * h * tx[i] + h01 * self.x[i + 1] + h11 * h * tx[i + 1]
        y = h00 * self.y[i] + h10 * h * ty[i] + h01 * self.y[i + 1] + h11 * h * ty[i + 1]
        heading = self.heading[i] + u * (self.heading[i + 1] - self.heading[i])
        kappa = self.curvature[i] + u * (self.curvature[i + 1] - self.curvature[i])
        return x, y, heading, kappa

    def resample(self, samples: int | None = None, *, step: float | None = None) -> Curve:
        """Resample uniformly in arc length, by sample count or by (maximum) step.

        With an exact ``source`` the new samples are evaluated on it exactly (the
        parameter for each arc length is found by inverting the arc-length table
        with Newton steps); otherwise :meth:`at` interpolates.
        """
        if (samples is None) == (step is None):
            raise InputError("give exactly one of samples or step")
        if step is not None:
            step = validate.number("step", step, positive=True, kind="length")
            if self.length / step >= MAX_SAMPLES:
                raise InputError(
                    f"step {step:g} would resample the curve (length {self.length:g}) to more than "
                    f"{MAX_SAMPLES} samples"
                )
            samples = max(2, int(math.ceil(self.length / step)) + 1)
        samples = validate.integer("samples", samples, low=2, high=MAX_SAMPLES)
        s_new = np.linspace(self.s[0], self.s[-1], samples)
        if self.source is not None and self.parameter is not None:
            return self._resample_exact(s_new)
        x, y, heading, kappa = self.at(s_new)
        return Curve(
            s=s_new, x=x, y=y, heading=heading, curvature=kappa, closed=self.closed, label=self.label, info=self.info
        )

    def _resample_exact(self, s_new: FloatArray) -> Curve:
        src = self.source
        assert src is not None and self.parameter is not None
        t = np.interp(s_new, self.s, self.parameter)
        for _ in range(6):
            # Newton on s(t) = s_new, with s(t) measured from the nearest tabulated sample.
            j = np.clip(np.searchsorted(self.parameter, t, side="right") - 1, 0, len(self.parameter) - 2)
            base_t = self.parameter[j]
            ds = _arc_lengths_between(src, base_t, t)
            speed = np.hypot(*src.derivative(t, 1).T)
            t = np.clip(t - (self.s[j] + ds - s_new) / speed, self.parameter[0], self.parameter[-1])
        t[0], t[-1] = self.parameter[0], self.parameter[-1]
        pts = src.evaluate(t)
        d1 = src.derivative(t, 1)
        d2 = src.derivative(t, 2)
        heading = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
        heading += self.heading[0] - heading[0]
        return Curve(
            s=s_new,
            x=pts[:, 0],
            y=pts[:, 1],
            heading=heading,
            curvature=parametric_curvature(d1, d2),
            closed=self.closed,
            label=self.label,
            source=src,
            parameter=t,
            info=self.info,
        )


__all__ = [
    "MAX_SAMPLES",
    "MIN_RELATIVE_CHORD_ERROR",
    "Curve",
    "ParametricCurve",
    "Pose",
    "arc_length_parametric",
    "curve_from_parametric",
    "parametric_curvature",
    "poses_to_array",
    "wrap_angle",
]
