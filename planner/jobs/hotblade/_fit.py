"""The hot blade's end poses at each station: approximation by planar elastic curves.

At a station the blade (length ``L`` fixed, weak-axis ``EI``) must cut the target profile ``T``
(the design section offset by half the kerf toward the waste side; a planar curve across the
block's footprint). The blade is an elastica: every shape it can take, held at its start pose
``P0 = (x0, y0, θ0)``, is one point ``a = (a1, a2, a3)`` of the base-costate chart
(:mod:`planner.rod`). Following Brander, Gravesen & Nørbjerg ("Approximation by planar
elastic curves", Adv. Comput. Math. 2017) the fit is the orthogonal-distance least squares

    min over p = (x0, y0, θ0, a1, a2, a3), s_1 … s_m:   Σ_j |B(s_j; p) − t_j|²,

with ``t_j`` equally spaced samples of ``T`` by arc length (:meth:`~planner.geometry.Curve.at`:
the target's headings must be its tangents) and ``B(s; p)`` the blade's point at arc length ``s``.

*Foot points eliminated by re-projection.* For given ``p`` each ``s_j`` minimises its own
term: it is the foot point of ``t_j`` on the blade (a 1D Newton iteration per sample, from the
nearest node of the chart). The reduced residuals are the signed distances
``d_j(p) = ν_j · (B(s_j) − t_j)`` (``ν`` the blade's unit normal), and their Jacobian is
exactly ``∂d_j/∂p = ν_j · ∂B/∂p (s_j)``: the terms through ``s_j`` and ``ν_j`` vanish at a foot
point (``B − t ⟂ B'`` and ``|ν| = 1``, the envelope theorem). So the problem has 6 unknowns
instead of 6 + m, no ordering constraint on the ``s_j`` is needed (foot points are ordered
along the blade by construction), and each iteration's ``s_j`` are exact projections, not a
Gauss–Newton guess of them. ``∂B/∂p`` comes from the chart's variational solution
(:func:`planner.rod.place`) at its RK4 nodes and is carried between them by the same cubic
Hermite interpolation (values and ``s``-slopes) as the points, so it is the exact derivative of
the model evaluated.

*The slide.* The part of the blade outside the footprint is not seen: sliding the blade
along its own (infinitely continued) elastica changes no foot distance. That direction is
fixed by one more residual, ``g = (s_1 − (L − s_m)) / 2``: the target is centred on the blade
(equal margins at both ends; ``∂g/∂p`` by implicit differentiation of the foot-point
condition). Because the slide is an exact symmetry of the distances, ``g`` is met exactly and
biases nothing. MINPACK's Levenberg–Marquardt (``lmder``, through :func:`scipy.optimize.leastsq`)
solves the problem. The foot points, the residuals and their Jacobian are compiled
(:mod:`planner.jobs.hotblade._hermite`), as are the blade's crossings of the footprint.

*Start.* A first station starts from the target's own elastica: the heading of an elastica
satisfies ``θ(s) = θ_a + c1 s + c2 ∫(y − y_a) − c3 ∫(x − x_a)`` (curvature linear in position),
fitted to the target's headings by linear least squares (exact for an elastica target, and
needing headings only, not curvatures), continued backwards by ``(L − ℓ_T)/2`` with
:func:`planner.rod.integrate`. Later stations (:func:`fit_stations`) start from the previous
ones' parameters extrapolated to their feed: along the secant of the last two, or the parabola
of the last three once there are three (the design's second derivative along the feed then
costs no iteration: about 4 evaluations a station instead of 5).

*Checks.* The fitted blade is re-solved by :func:`planner.gnb.solve` between its two end poses
(:func:`planner.rod.resolve`: seeded with the chart's shape at a first station, warm from the
previous station's shape at the others, so one equilibrium branch is followed) and must agree
with the chart to ``BRANCH_TOL``·L (else, along the feed, a snap-through); it must be stable
and, given a radius and yield strain, elastic. Both ends must lie outside the footprint and
the target's end foot points at least ``clearance`` (arc length) inside the blade's ends;
along the feed the blade may move at most ``max_jump`` between stations (more is a
snap-through). A failure raises :class:`~planner.errors.InfeasibleError` (or
:class:`~planner.errors.ConvergenceError`) naming the station.

*Reported deviation.* ``max_deviation`` and ``rms_deviation`` are the orthogonal distances from
``DENSE_SAMPLES`` equally spaced target points to the GNB shape (the blade GNB holds between
the poses, not the chart): the largest, and the root mean square over the target's arc length
(trapezoid rule).

Frame and units: the target, the footprint and the poses share one frame (the cutting plane,
world x-y in the hot-blade cell; mm, radians CCW from +x); EI in N·mm²; the costates are
dimensionless (m0 L/EI, n L²/EI in the start pose's frame).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.optimize import OptimizeResult, leastsq

from planner import validate
from planner.errors import ConvergenceError, InfeasibleError, InputError, InputTypeError
from planner.geometry import Curve, Pose
from planner.gnb import GNBResult
from planner.jobs.hotblade._hermite import box_crossing, box_distances, foot_distances, foot_points, hermite
from planner.progress import Progress, as_callback
from planner.rod import RodShapes, integrate, place, resolve
from planner.types import FloatArray

#: Target samples in the least-squares problem (equally spaced by arc length).
DEFAULT_SAMPLES = 101
#: RK4 steps of the chart in the fit (error ≲ 1e-7·L, see planner.rod).
FIT_STEPS = 256
#: Newton steps of a foot point from the nearest knot, at most (quadratic convergence: 3 or 4 reach FOOT_TOL).
FOOT_NEWTON = 8
#: A foot point's Newton step below this fraction of the curve's length ends the iteration
#: (the error left is of the order of its square).
FOOT_TOL = 1e-10
#: Tolerances of the least squares (MINPACK's xtol, ftol, gtol): the fit's residual floor is
#: GNB's and the chart's discretisation (~1e-7·L), reached in 3 to 5 evaluations from a warm start.
LSQ_TOL = 1e-10
#: MINPACK's lmder results that are failures: improper input, the evaluations exhausted.
_LM_FAILED = (0, 5)
#: Largest deviation (fraction of L) of GNB's re-solved shape from the chart's fit.
BRANCH_TOL = 1e-4
#: Precision (mm) of the arc lengths where the blade enters and leaves the footprint.
CROSSING_TOL = 1e-9
#: Target points at which the reported deviations are measured.
DENSE_SAMPLES = 1001
#: Default least arc length (mm) of blade beyond each end of the target.
DEFAULT_CLEARANCE = 10.0
#: Default bound on the blade's move between consecutive stations, as a fraction of L.
JUMP_FRACTION = 0.05
#: Bounds of ``samples`` and of ``max_evaluations``.
MAX_SAMPLES = 10_000
MAX_EVALUATIONS = 10_000
#: The progress stage of :func:`fit_stations`.
STAGE = "blade fit"


@dataclass(frozen=True)
class Footprint:
    """The block's footprint in the cutting plane: the axis-aligned rectangle
    [x_min, x_max] × [y_min, y_max] (mm)."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float

    def __post_init__(self) -> None:
        for name in ("x_min", "y_min", "x_max", "y_max"):
            object.__setattr__(self, name, validate.number(f"Footprint.{name}", getattr(self, name), kind="length"))
        if not (self.x_max > self.x_min and self.y_max > self.y_min):
            raise InputError(f"the footprint must have x_max > x_min and y_max > y_min, got {self}")

    def signed_distance(self, points: FloatArray) -> FloatArray:
        """Distance (mm) of each point (M, 2) from the rectangle's boundary: positive
        outside, negative inside."""
        p = np.ascontiguousarray(np.atleast_2d(points), dtype=np.float64)
        return box_distances(p, *self.box)

    @property
    def box(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max), mm."""
        return (self.x_min, self.y_min, self.x_max, self.y_max)


@dataclass(frozen=True, eq=False)
class StationFit:
    """The blade at one station.

    ``start``/``end``: the blade's end poses (mm, rad; the tangent points along the blade
    from start to end). ``shape``: the GNB equilibrium between them (arc length from
    ``start``). ``costates``: the dimensionless base costates at ``start``. ``s_in``/``s_out``
    (mm): the arc lengths where the blade enters and leaves the footprint.
    ``max_deviation``/``rms_deviation`` (mm): the orthogonal distances from the target to
    the blade, largest and root mean square over the target's length. ``iterations``: the
    least-squares evaluations. ``info``: what the fit did (margins, chart against GNB, the
    move from the previous station, where the deviation is largest, …).
    """

    start: Pose
    end: Pose
    shape: GNBResult
    costates: FloatArray
    s_in: float
    s_out: float
    max_deviation: float
    rms_deviation: float
    iterations: int
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def parameters(self) -> FloatArray:
        """The fit's unknowns (x0, y0, θ0, a1, a2, a3)."""
        return np.array([self.start.x, self.start.y, self.start.heading, *self.costates])


class _Hermite:
    """The piecewise cubic Hermite interpolant of ``values`` with ``slopes`` (d/ds) at the
    increasing ``knots`` (values and slopes (N, ...)): :mod:`planner.jobs.hotblade._hermite`."""

    def __init__(self, knots: FloatArray, values: FloatArray, slopes: FloatArray):
        self.knots, self.shape = np.ascontiguousarray(knots, dtype=np.float64), values.shape[1:]
        self.values = np.ascontiguousarray(values, dtype=np.float64).reshape(len(knots), -1)
        self.slopes = np.ascontiguousarray(slopes, dtype=np.float64).reshape(len(knots), -1)

    def __call__(self, s: FloatArray, order: int) -> list[FloatArray]:
        """The interpolant and its first ``order`` derivatives in s, at ``s`` (M,)."""
        out = hermite(self.knots, self.values, self.slopes, np.ascontiguousarray(s, dtype=np.float64), order)
        return [v.reshape((len(s),) + self.shape) for v in out]

    def feet(self, goal: FloatArray) -> FloatArray:
        """Arc lengths of the foot points of ``goal`` (M, 2) on this planar curve (values the
        points, slopes the unit tangents): Newton on B'(s)·(B(s) − t) = 0 from the nearest knot
        (within half a knot spacing of the foot point: in Newton's quadratic range), kept on the
        curve (:func:`~planner.jobs.hotblade._hermite.foot_points`)."""
        tol = FOOT_TOL * (self.knots[-1] - self.knots[0])
        return foot_points(self.knots, self.values, self.slopes, np.ascontiguousarray(goal), tol, FOOT_NEWTON)

    def crossing(self, lo: float, hi: float, footprint: Footprint) -> float:
        """An arc length in [lo, hi] where this planar curve crosses the boundary of ``footprint``,
        given one end inside and the other not: bisection to ``CROSSING_TOL``
        (:func:`~planner.jobs.hotblade._hermite.box_crossing`)."""
        return float(box_crossing(self.knots, self.values, self.slopes, lo, hi, footprint.box, CROSSING_TOL))


def _tangents(heading: FloatArray) -> FloatArray:
    return np.column_stack([np.cos(heading), np.sin(heading)])


def _deviations(shape: Curve, goal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Distances (M,) from ``goal`` (M, 2) to ``shape`` and the arc lengths of the foot points."""
    curve = _Hermite(shape.s, shape.points, _tangents(shape.heading))
    s = curve.feet(goal)
    return np.hypot(*(curve(s, 0)[0] - goal).T), s


def _model(p: FloatArray, length: float, goal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Residuals (m + 1,) — the signed foot distances of the m target samples ``goal`` and the
    centring ``g`` — and their exact Jacobian (m + 1, 6) at the parameters ``p``."""
    chart = place(p, length, steps=FIT_STEPS)
    knots = chart.u * length
    c, sn = np.cos(chart.heading), np.sin(chart.heading)
    # ∂B/∂p at the knots and its s-slope ∂B'/∂p = (−sin θ, cos θ) ∂θ/∂p: interpolated alike
    d_slopes = np.column_stack([-sn, c])[:, :, None] * chart.jacobian[:, None, 2, :]
    s, dist, j_dist, ds = foot_distances(
        knots,
        chart.points,
        np.column_stack([c, sn]),
        np.ascontiguousarray(chart.jacobian[:, :2, :]),
        d_slopes,
        goal,
        FOOT_TOL * length,
        FOOT_NEWTON,
    )
    gauge = 0.5 * (s[0] + s[-1] - length)  # its derivative from the end samples' ds/dp
    return np.append(dist, gauge), np.vstack([j_dist, 0.5 * (ds[0] + ds[-1])])


def _cold_start(target: Curve, length: float) -> FloatArray:
    """Parameters of the elastica of the target's moment balance, the target centred on it
    (see the module docstring)."""
    s = target.s - target.s[0]
    dx, dy = target.x - target.x[0], target.y - target.y[0]
    A = np.column_stack(
        [np.ones_like(s), s, cumulative_trapezoid(dy, s, initial=0.0), -cumulative_trapezoid(dx, s, initial=0.0)]
    )
    (theta_a, c1, c2, c3), *_ = np.linalg.lstsq(A, target.heading, rcond=None)
    g = np.array([-c3, c2])  # curvature = c1 + g · (P − P_a)
    anchor = np.array([target.x[0], target.y[0]])

    def costates(base: Pose, kappa: float, grad: FloatArray, ell: float) -> FloatArray:
        co, si = math.cos(base.heading), math.sin(base.heading)
        gb = ell * ell * np.array([co * grad[0] + si * grad[1], -si * grad[0] + co * grad[1]])
        return np.array([kappa * ell, gb[1], -gb[0]])

    extra = 0.5 * (length - target.length)
    base = Pose(float(anchor[0]), float(anchor[1]), float(theta_a))
    if extra > 0:  # continue the elastica backwards: the reversed rod has curvature −(c1 + g·(P − P_a))
        back = Pose(base.x, base.y, base.heading + math.pi)
        end = integrate(back, costates(back, -c1, -g, extra), extra, jacobian=False).end_poses[0]
        base = Pose(end.x, end.y, end.heading - math.pi)
    kappa = float(c1 + g @ (base.xy - anchor))
    return np.array([base.x, base.y, base.heading, *costates(base, kappa, g, length)])


def _check_inputs(
    target: Any, length: Any, footprint: Any, EI: Any, radius: Any, yield_strain: Any, clearance: Any, samples: Any
) -> tuple[float, float, float, int]:
    if not isinstance(target, Curve):
        raise InputTypeError(f"target must be a planner.geometry.Curve, got {type(target).__name__}")
    if target.closed or not target.length > 0:
        raise InputError("the target must be an open curve of positive length (a section across the block)")
    if not isinstance(footprint, Footprint):
        raise InputTypeError(f"footprint must be a Footprint, got {type(footprint).__name__}")
    L = validate.number("length", length, positive=True, kind="length")
    EI = validate.number("EI", EI, positive=True, kind="stiffness")
    if (radius is None) != (yield_strain is None):
        raise InputError("give both radius and yield_strain (or neither) to check the strain")
    if radius is not None:
        validate.number("radius", radius, positive=True, kind="length")
        validate.number("yield_strain", yield_strain, positive=True, kind="strain")
    clearance = validate.number("clearance", clearance, low=0.0, kind="length")
    samples = validate.integer("samples", samples, low=8, high=MAX_SAMPLES)
    return L, EI, clearance, samples


def _least_squares(
    target: Curve, length: float, samples: int, start: FloatArray, max_evaluations: int, station: str
) -> OptimizeResult:
    """Levenberg–Marquardt on the reduced problem (:func:`_model`) from the parameters ``start``:
    MINPACK's ``lmder`` (:func:`scipy.optimize.leastsq`, the routine and settings
    ``least_squares(method="lm", x_scale="jac")`` runs, without its per-call wrapping), the
    variables scaled by the Jacobian's column norms. ``optimality``: the gradient's largest entry."""
    goal = np.column_stack(target.at(np.linspace(target.s[0], target.s[-1], samples))[:2])
    cache: dict[bytes, tuple[FloatArray, FloatArray]] = {}

    def model(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        key = p.tobytes()
        if key not in cache:  # the last two points: MINPACK asks for the Jacobian at the last
            if len(cache) == 2:  # accepted point, which a rejected trial may have followed
                cache.pop(next(iter(cache)))
            cache[key] = _model(p, length, goal)
        return cache[key]

    x, _, info, message, status = leastsq(
        lambda p: model(p)[0],
        start,
        Dfun=lambda p: model(p)[1],
        full_output=True,
        xtol=LSQ_TOL,
        ftol=LSQ_TOL,
        gtol=LSQ_TOL,
        maxfev=max_evaluations,
    )
    f, nfev = info["fvec"], int(info["nfev"])
    if status in _LM_FAILED or not np.all(np.isfinite(x)):
        raise ConvergenceError(
            f"{station}: the blade fit failed: {message}",
            iterations=nfev,
            residual=float(np.max(np.abs(f))) if np.all(np.isfinite(f)) else math.inf,
        )
    return OptimizeResult(x=x, fun=f, nfev=nfev, optimality=float(np.max(np.abs(model(x)[1].T @ f))))


def _held_blade(
    chart: RodShapes,
    EI: float,
    radius: float | None,
    yield_strain: float | None,
    previous: StationFit | None,
    station: str,
) -> tuple[GNBResult, float]:
    """The GNB blade between the chart's end poses on the fit's branch (seeded by the chart,
    or warm from the previous station) and its distance from the chart; checked to be the
    chart's equilibrium, stable and elastic."""
    try:
        w, branch_dev = resolve(
            chart,
            EI=EI,
            radius=radius,
            yield_strain=yield_strain,
            guess=chart.curve() if previous is None else previous.shape,
            label=station,
        )
    except InfeasibleError as exc:
        raise InfeasibleError(f"{station}: the best-fitting blade cannot be held: {exc}") from exc
    if branch_dev > BRANCH_TOL * chart.length:
        if previous is not None:
            raise InfeasibleError(
                f"{station}: the best-fitting blade is not on the previous station's equilibrium branch (GNB "
                f"from the previous shape finds one {branch_dev:.3g} mm away): a snap-through"
            )
        raise InfeasibleError(
            f"{station}: GNB between the fitted end poses finds another equilibrium ({branch_dev:.3g} mm "
            f"from the fitted one): the fit is not the blade's shape for these poses"
        )
    if not w.stable:
        raise InfeasibleError(f"{station}: the best-fitting blade is {w.stability_report}")
    if w.elastic is False:
        raise InfeasibleError(
            f"{station}: the best-fitting blade bends beyond its yield strain ({w.max_strain:.4g} > {yield_strain:g})"
        )
    return w, branch_dev


def _station_fit(
    target: Curve,
    length: float,
    footprint: Footprint,
    *,
    EI: float,
    radius: float | None,
    yield_strain: float | None,
    clearance: float,
    samples: int,
    max_jump: float | None,
    max_evaluations: int,
    start: FloatArray | None,
    previous: StationFit | None,
    station: str,
) -> StationFit:
    """One station (inputs checked); ``start``: the initial parameters (else the cold start)."""
    L = length
    ends = math.hypot(target.x[-1] - target.x[0], target.y[-1] - target.y[0])
    if L <= ends + 2.0 * clearance:
        raise InfeasibleError(
            f"{station}: the blade ({L:g} mm) is too short to span the target with {clearance:g} mm of "
            f"clearance at each end: the target's ends are {ends:.4g} mm apart"
        )
    p0 = _cold_start(target, L) if start is None else start
    sol = _least_squares(target, L, samples, p0, max_evaluations, station)
    p = sol.x
    chart = integrate(Pose(float(p[0]), float(p[1]), float(p[2])), p[3:6], L, steps=FIT_STEPS, jacobian=False)
    w, branch_dev = _held_blade(chart, EI, radius, yield_strain, previous, station)
    s_t = np.linspace(0.0, target.length, DENSE_SAMPLES)
    dist, foot = _deviations(w, np.column_stack(target.at(target.s[0] + s_t)[:2]))
    margins = (float(foot[0]), float(L - foot[-1]))
    if min(margins) < clearance:
        raise InfeasibleError(
            f"{station}: the blade reaches {min(margins):.4g} mm beyond the target's "
            f"{'start' if margins[0] < margins[1] else 'end'}, less than the clearance {clearance:g} mm"
        )
    s_in, s_out = crossings_of(w, footprint, station)
    jump = math.nan
    if previous is not None:
        same = np.array_equal(previous.shape.s, w.s)  # the same samples: at() would return its points exactly
        px, py = (previous.shape.x, previous.shape.y) if same else previous.shape.at(w.s)[:2]
        jump = float(np.max(np.hypot(w.x - px, w.y - py)))
        bound = JUMP_FRACTION * L if max_jump is None else max_jump
        if jump > bound:
            raise InfeasibleError(
                f"{station}: the blade moves {jump:.4g} mm from the previous station (more than {bound:.4g} mm): "
                f"a snap-through, or stations too far apart"
            )
    worst = int(np.argmax(dist))
    return StationFit(
        start=chart.base,
        end=chart.end_poses[0],
        shape=w,
        costates=p[3:6].copy(),
        s_in=s_in,
        s_out=s_out,
        max_deviation=float(dist[worst]),
        rms_deviation=float(np.sqrt(np.trapezoid(dist**2, s_t) / target.length)),
        iterations=int(sol.nfev),
        info={
            "method": "Levenberg-Marquardt on start pose and base costates, foot points by re-projection",
            "start": "target's elastica" if start is None else "previous stations",
            "samples": samples,
            "margins_mm": margins,
            "worst_target_s_mm": float(s_t[worst]),
            "gnb_vs_chart_mm": branch_dev,
            "jump_mm": jump,
            "optimality": float(sol.optimality),
            "centring_mm": float(sol.fun[-1]),
        },
    )


def crossings_of(w: GNBResult, footprint: Footprint, station: str) -> tuple[float, float]:
    """Arc lengths where the blade first enters and last leaves the footprint (to ``CROSSING_TOL``, on
    the Hermite interpolant of its samples); its ends must be outside."""
    sd = footprint.signed_distance(w.points)
    if sd[0] <= 0 or sd[-1] <= 0:
        which = "start" if sd[0] <= 0 else "end"
        raise InfeasibleError(f"{station}: the blade's {which} is inside the block's footprint")
    inside = np.flatnonzero(sd < 0)
    if not len(inside):
        raise InfeasibleError(f"{station}: the blade does not pass through the block's footprint")
    curve = _Hermite(w.s, w.points, _tangents(w.heading))
    first, last = inside[0], inside[-1]
    return curve.crossing(w.s[first - 1], w.s[first], footprint), curve.crossing(w.s[last], w.s[last + 1], footprint)


def fit_station(
    target: Curve,
    length: float,
    footprint: Footprint,
    *,
    EI: float = 1.0,
    radius: float | None = None,
    yield_strain: float | None = None,
    clearance: float = DEFAULT_CLEARANCE,
    samples: int = DEFAULT_SAMPLES,
    previous: StationFit | None = None,
    max_jump: float | None = None,
    max_evaluations: int = 200,
    station: str = "the station",
) -> StationFit:
    """The blade's end poses whose part inside ``footprint`` best fits ``target`` (see the
    module docstring).

    ``length`` (mm), ``EI`` (N·mm², weak axis), ``radius`` (mm: strain = |κ|·radius) and
    ``yield_strain`` (both or neither): the blade. ``clearance`` (mm): the least arc length of
    blade beyond each end of the target. ``previous``: a fit of a neighbouring station to
    start from (its parameters, and its GNB shape to stay on its branch; the blade may move
    at most ``max_jump`` mm from it, default ``JUMP_FRACTION``·L). ``station`` names the
    station in error messages.

    Raises :class:`~planner.errors.InputError` for bad inputs, :class:`InfeasibleError` (the
    blade too short for the target and the clearance, the best fit unstable, over-strained,
    not held by GNB on its branch, an end inside the footprint, a snap-through) and
    :class:`ConvergenceError` when the least squares fail.
    """
    L, EI, clearance, samples = _check_inputs(target, length, footprint, EI, radius, yield_strain, clearance, samples)
    return _station_fit(
        target,
        L,
        footprint,
        EI=EI,
        radius=radius,
        yield_strain=yield_strain,
        clearance=clearance,
        samples=samples,
        max_jump=None if max_jump is None else validate.number("max_jump", max_jump, positive=True, kind="length"),
        max_evaluations=validate.integer("max_evaluations", max_evaluations, low=1, high=MAX_EVALUATIONS),
        start=None if previous is None else previous.parameters,
        previous=previous,
        station=station,
    )


def _predicted(fits: Sequence[StationFit], feeds: FloatArray) -> FloatArray:
    """The parameters of the last (up to three) ``fits`` at ``feeds[:-1]``'s last entries,
    extrapolated to ``feeds[-1]`` by the Lagrange polynomial through them."""
    known = fits[-3:]
    nodes = feeds[-1 - len(known) : -1]
    start = np.zeros(6)
    for i, fit in enumerate(known):
        others = [j for j in range(len(known)) if j != i]
        start += np.prod([(feeds[-1] - nodes[j]) / (nodes[i] - nodes[j]) for j in others]) * fit.parameters
    return start


def fit_stations(
    targets: Sequence[Curve],
    length: float,
    footprint: Footprint,
    *,
    feeds: Sequence[float] | None = None,
    EI: float = 1.0,
    radius: float | None = None,
    yield_strain: float | None = None,
    clearance: float = DEFAULT_CLEARANCE,
    samples: int = DEFAULT_SAMPLES,
    max_jump: float | None = None,
    max_evaluations: int = 200,
    progress: bool | Progress | None = None,
) -> list[StationFit]:
    """:func:`fit_station` at every station along the feed, in order, each started from the
    previous ones extrapolated to its feed (the secant of the last two, the parabola of the last
    three; feed positions ``feeds``, mm, increasing; default equal steps) and its GNB re-solve
    warm-started from the previous shape, so the fits follow one equilibrium branch. Errors
    name the station (``station k``, with its feed when given). ``progress(STAGE, fraction)``
    after each station.
    """
    if not len(targets):
        raise InputError("fit_stations needs at least one target")
    f = np.arange(len(targets), dtype=float) if feeds is None else validate.array("feeds", feeds, shape=(len(targets),))
    if np.any(np.diff(f) <= 0):
        raise InputError("feeds must be increasing")
    report: Callable[[str, float], None] = as_callback(progress)
    jump = None if max_jump is None else validate.number("max_jump", max_jump, positive=True, kind="length")
    evaluations = validate.integer("max_evaluations", max_evaluations, low=1, high=MAX_EVALUATIONS)
    fits: list[StationFit] = []
    for k, target in enumerate(targets):
        L, EI_, clr, m = _check_inputs(target, length, footprint, EI, radius, yield_strain, clearance, samples)
        name = f"station {k}" if feeds is None else f"station {k} (feed {f[k]:g} mm)"
        fits.append(
            _station_fit(
                target,
                L,
                footprint,
                EI=EI_,
                radius=radius,
                yield_strain=yield_strain,
                clearance=clr,
                samples=m,
                max_jump=jump,
                max_evaluations=evaluations,
                start=_predicted(fits, f[: k + 1]) if fits else None,
                previous=fits[-1] if fits else None,
                station=name,
            )
        )
        report(STAGE, (k + 1) / len(targets))
    return fits


__all__ = ["DEFAULT_CLEARANCE", "Footprint", "StationFit", "crossings_of", "fit_station", "fit_stations"]
