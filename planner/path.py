"""Discretisation of a curve into tool poses with a guaranteed chord error.

:func:`discretize` picks poses (x, y, heading) on a :class:`~planner.geometry.Curve` so
that the polyline through them never deviates from the curve by more than
``max_chord_error`` (same length unit as the curve, e.g. mm). Poses are dense where the
curve bends and sparse where it is straight.

The bound
---------
Let a sub-arc p(σ), σ ∈ [0, h] (arc length), have curvature |κ(σ)| ≤ K, and let e be the
unit normal of its chord p(0)p(h). The signed distance d(σ) = (p(σ) - p(0))·e from the
chord's line satisfies d(0) = d(h) = 0 and d''(σ) = κ(σ) n(σ)·e, so |d''| ≤ K. The
function w(σ) = K σ (h - σ) / 2 has w'' = -K and w(0) = w(h) = 0, so w - d and w + d are
concave and vanish at the ends, hence non-negative (maximum principle): for all σ,

    |d(σ)| ≤ K σ (h - σ) / 2 ≤ K h² / 8.

This holds for any hK, not only for small ones. It bounds the distance to the chord's
*line*; to make it the distance to the chord *segment* (and, conversely, to bound the
distance from every chord point to the curve) we also require hK ≤ 1: the chord
direction is a mean of the tangent directions, so every tangent is within hK ≤ 1 < π/2 of
it, the projection of p(σ) on the chord is monotone in σ and sweeps exactly the segment,
and each chord point has a curve point at distance |d| ≤ K h²/8 straight above it. So the
Hausdorff distance between sub-arc and chord is at most K h² / 8 ≤ ``max_chord_error``.

Curvature between samples
-------------------------
K must bound |κ| on the whole sub-arc, between the samples of the input curve too. We
use K = max |κ_k| + max |κ_{k+1} - κ_k| over the samples k of the sub-arc: the second term
covers the overshoot of κ between two neighbouring samples (which, for a C² curve
sampled at spacing δ, is at most δ² max|κ''| / 8, far below the sample-to-sample jump
δ |κ'| it is compared with unless κ' vanishes, where it is O(δ²) anyway). When the input
curve is too coarse for the tolerance, it is first resampled finer (exactly, on its
parametric ``source`` if it has one), so that every pose is an exact point of the curve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.geometry import Curve, FloatArray, Pose

# Largest number of input samples examined ahead of a pose at once (the search resumes
# from the last accepted sample when a window is exhausted).
_WINDOW = 4096


@dataclass(frozen=True, eq=False)
class ToolPath:
    """Tool poses along a curve: arc length ``s``, position ``x``, ``y``, ``heading`` (rad,
    unwrapped, tangent to the curve), signed ``curvature`` at each pose; ``chord_bound[i]``
    is the proven bound K h²/8 on the deviation between the curve and the chord from pose
    i to pose i + 1; ``max_chord_error`` is the tolerance that was asked for."""

    s: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    curvature: FloatArray
    chord_bound: FloatArray
    max_chord_error: float

    def __len__(self) -> int:
        return len(self.s)

    @property
    def length(self) -> float:
        """Arc length from the first to the last pose."""
        return float(self.s[-1] - self.s[0])

    @property
    def array(self) -> FloatArray:
        """Poses as an (N, 3) array of (x, y, heading)."""
        return np.column_stack([self.x, self.y, self.heading])

    @property
    def poses(self) -> list[Pose]:
        """Poses as :class:`~planner.geometry.Pose` objects."""
        return [Pose(float(a), float(b), float(c)) for a, b, c in zip(self.x, self.y, self.heading)]


def _curvature_bounds(curve: Curve) -> tuple[FloatArray, FloatArray]:
    """|κ| at the samples and |Δκ| between neighbouring samples."""
    kappa = np.asarray(curve.curvature, dtype=float)
    return np.abs(kappa), np.abs(np.diff(kappa))


def _needs_resampling(curve: Curve, eps: float, max_step: float) -> float | None:
    """A uniform step fine enough for ``eps`` if some sample gap is too long, else None."""
    absk, dk = _curvature_bounds(curve)
    gaps = np.diff(curve.s)
    k_gap = np.maximum(absk[:-1], absk[1:]) + dk
    ok = (gaps <= max_step) & (gaps**2 * k_gap <= 8.0 * eps) & (gaps * k_gap <= 1.0)
    if np.all(ok):
        return None
    k_max = float(np.max(absk) + np.max(dk, initial=0.0))
    limits = [max_step, float(np.min(gaps[~ok]))]
    if k_max > 0:
        limits += [math.sqrt(8.0 * eps / k_max), 1.0 / k_max]
    return 0.5 * min(limits)


def discretize(curve: Curve, max_chord_error: float, max_step: float | None = None) -> ToolPath:
    """Poses along ``curve`` whose chords deviate from it by at most ``max_chord_error``.

    ``max_step`` (optional) caps the arc length between consecutive poses. Both are in the
    curve's length unit. The first and last samples of the curve are always poses. The
    bound is proven in the module docstring; ``chord_bound`` of the result gives it per
    segment. Raises ``ValueError`` for a non-positive or non-finite tolerance or step.
    """
    eps = float(max_chord_error)
    if not (math.isfinite(eps) and eps > 0):
        raise ValueError(f"max_chord_error must be a positive finite number, got {max_chord_error!r}")
    step_cap = math.inf if max_step is None else float(max_step)
    if not step_cap > 0 or math.isnan(step_cap):
        raise ValueError(f"max_step must be positive, got {max_step!r}")
    for _ in range(4):
        step = _needs_resampling(curve, eps, step_cap)
        if step is None:
            break
        curve = curve.resample(step=step)
    else:
        raise ValueError(f"cannot resolve the curve to a chord error of {eps:g}: its curvature varies too fast "
                         "between samples; give a denser curve")
    s = np.asarray(curve.s, dtype=float)
    absk, dk = _curvature_bounds(curve)
    n = len(s)
    chosen = [0]
    bounds: list[float] = []
    i = 0
    while i < n - 1:
        hi = min(n - 1, i + _WINDOW)
        h = s[i + 1:hi + 1] - s[i]
        k = np.maximum.accumulate(absk[i + 1:hi + 1])
        k = np.maximum(k, absk[i]) + np.maximum.accumulate(dk[i:hi])
        ok = (h <= step_cap) & (h * h * k <= 8.0 * eps) & (h * k <= 1.0)
        # ok is monotone (h and k only grow); take the farthest sample that still satisfies it.
        count = int(np.argmin(ok)) if not ok.all() else len(ok)
        if count == 0:  # cannot happen after _needs_resampling passed; never accept a bad chord
            raise AssertionError(f"chord from sample {i} violates the bound")
        j = i + count
        bounds.append(float(h[count - 1] ** 2 * k[count - 1] / 8.0))
        chosen.append(j)
        i = j
    idx = np.array(chosen)
    return ToolPath(s=s[idx].copy(), x=np.asarray(curve.x)[idx].copy(), y=np.asarray(curve.y)[idx].copy(),
                    heading=np.asarray(curve.heading)[idx].copy(),
                    curvature=np.asarray(curve.curvature)[idx].copy(),
                    chord_bound=np.array(bounds), max_chord_error=eps)
