"""Corotational beam spline (CBS): fair curves through points by the transfer-matrix method.

Seed ``000_dc2dcba210429c17.txt`` ("Short introduction to CBS"). The user's points are
*real* points; *imaginary* points are inserted between them and move freely. Consecutive
points are joined by straight sections with local frames (eq. 4); each section is a
linear beam (state Z = (W, theta, M, Q), field matrix (7)); the misalignment angles psi
between sections (eq. 5) are the "load". :mod:`planner.cbs._tmm` solves one linear step
with the imaginary points eliminated (eqs. 13-16) in O(n). The iteration here moves every
imaginary point by its W along the vertex normal and recomputes psi until max |W| < tol,
inserting new imaginary points (on the section's deflected shape) into every section whose
end angle |theta| exceeds ``theta_max`` (pi/30 in the seed): ceil(|theta| / theta_max)
equal parts, at most 4 per iteration, and only on undamped steps (see :func:`_iterate`).

Two ways to finish (``finish=``):

* ``"cbs"`` - the seed's result: the converged polygon (its vertices are the samples),
  arc length of each section from its deformed local beam, ``int_0^l sqrt(1 + theta(x)^2)
  dx``, and the curvature refined from the beam moment by ``kappa = M dx/ds`` (see
  :func:`_cbs_samples`; docs/cbs.md compares it with the alternatives). Length, energy and
  curvature converge to the limit at second order in the section size (measured order
  2.0, e.g. energy error 5e-5 with 128 imaginary points on the seed's Task 3).
* ``"clothoid"`` (default) - the converged CBS is the starting point of a Newton solve of
  its own limit (infinitely many imaginary points): a G2 piecewise clothoid, curvature
  linear in arc length between real points (see :mod:`planner.cbs._clothoid`). This gives
  length and energy to ~1e-11 (Newton residual) at a fraction of the cost of the ~300 imaginary
  points per span the seed's scheme needs for 1e-5 (Task 3).

Angles are radians CCW from +x (the seed's clockwise angles are converted: its Task 1
"-90 deg at B1, +90 deg at B2" is ``start_heading=+pi/2, end_heading=-pi/2``). Lengths are
in the caller's unit; EI = 1; ``stiffness`` k is in 1/length^3 (force -k W at a real point).
With the clothoid finish and springs the limit is exact too: G2 clothoids through the
points moved along their normals by u, with d kappa/ds jumping by -k u at each point.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numba
import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.cbs import _clothoid
from planner.cbs._initial_placement import initial_polygon
from planner.cbs._tmm import (
    END_CONDITIONS,
    EndSpec,
    Polygon,
    StepResult,
    chord_extent,
    linear_step,
    real_indices,
    vertex_normals,
    wrap,
)
from planner.errors import ConvergenceError, InputError, InputTypeError
from planner.geometry import Curve, Pose
from planner.types import FloatArray

FINISHES = ("clothoid", "cbs")
#: Default convergence of max |W| (relative to the longest chord). The clothoid finish only
#: needs a starting point inside Newton's basin; the seed's finish is iterated to the end.
_DEFAULT_TOL = {"clothoid": 1e-3, "cbs": 1e-10}
#: Bounds of ``max_iter`` and of the polygon size ``max_points``.
MAX_ITERATIONS = 100_000
MAX_POINTS = 10_000_000
_MAX_PIECES = 4  # a section is split into at most this many parts per iteration
_MAX_ROTATION = 0.25  # rad, trust region of one move (see _assess)
_GX, _GW = np.polynomial.legendre.leggauss(4)
_GX, _GW = 0.5 * (_GX + 1.0), 0.5 * _GW


@dataclass(frozen=True, eq=False)
class CBSResult(Curve):
    """A CBS curve (a :class:`~planner.geometry.Curve`) plus the solver report.

    ``iterations`` CBS iterations; ``imaginary_points`` number of imaginary points at
    convergence; ``max_w`` final max |W| (length unit); ``real_indices`` sample index of each
    real point; ``start_condition``/``end_condition`` ("clamped", "natural", "zero_shear",
    or "periodic"); ``finish`` ("clothoid" or "cbs"); ``bending_energy`` int kappa^2 ds (EI = 1,
    exact for the sampled piecewise-linear curvature); ``fitted_points`` (n, 2) positions of
    the real points on the curve (equal to the input unless ``stiffness`` is given).
    """

    #: read by planner.curves.fairness: curvature is linear in s between samples (exact energy rule)
    curvature_interpolation: ClassVar[str] = "linear"

    iterations: int = 0
    imaginary_points: int = 0
    max_w: float = 0.0
    real_indices: FloatArray = field(default_factory=lambda: np.zeros(0, dtype=int))
    start_condition: str = "clamped"
    end_condition: str = "clamped"
    finish: str = "clothoid"
    bending_energy: float = 0.0
    fitted_points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))


def solve(
    points: Sequence[Pose] | ArrayLike,
    start_heading: float | None = None,
    end_heading: float | None = None,
    closed: bool = False,
    stiffness: float | ArrayLike | None = None,
    *,
    start_condition: str | None = None,
    end_condition: str | None = None,
    finish: str = "clothoid",
    theta_max: float = math.pi / 30,
    imaginary_per_span: int | None = None,
    tol: float | None = None,
    max_iter: int = 200,
    max_points: int | None = None,
    max_turn: float = math.pi / 90,
    label: str = "CBS",
) -> CBSResult:
    """Fair curve through ``points`` by the corotational beam spline.

    ``points``: a sequence of :class:`Pose` (the first/last headings become clamped end
    tangents unless ``start_heading``/``end_heading`` override them) or an (N, 2) array of
    (x, y). ``start_condition``/``end_condition``: "clamped" (needs a heading; the default
    when one is given), "natural" (zero moment; the default otherwise) or "zero_shear"
    (zero transverse force). ``closed=True``: periodic contour, no end conditions or
    headings. ``stiffness``: None interpolates; a scalar or per-point array k > 0
    (``inf`` = fixed) puts real points on springs (approximation of noisy points).

    Solver knobs: ``theta_max`` insertion threshold (rad); ``imaginary_per_span`` initial
    imaginary points per span (default: from the peak heading rate of the starting guess
    and ``theta_max``, see :mod:`planner.cbs._initial_placement`); ``tol`` convergence of max |W|
    relative to the largest chord (default 1e-3 with the clothoid finish, whose Newton
    polish then converges to 1e-11, and 1e-10 with ``finish="cbs"``); ``max_iter``;
    ``max_points`` cap on the polygon size; ``finish`` ("clothoid" or "cbs", see the module
    doc); ``max_turn`` heading change per output sample for the clothoid finish (rad).

    Raises :class:`~planner.errors.InputError` for bad input (see :mod:`planner.validate`:
    finite numbers, coordinates within 1e50, consecutive points distinct; ``max_iter`` at
    most ``MAX_ITERATIONS``, ``max_points`` at most ``MAX_POINTS``) and
    :class:`ConvergenceError` (with iterations and residual) when the iteration does not
    converge.
    """
    closed = validate.flag("closed", closed)
    xy, h0, h1 = _parse_points(points, start_heading, end_heading, closed)
    n = len(xy)
    if closed:
        if start_condition is not None or end_condition is not None:
            raise InputError("a closed contour takes no start_condition/end_condition (it is periodic)")
        ends = None
        conds = ("periodic", "periodic")
    else:
        conds = (_condition("start", start_condition, h0), _condition("end", end_condition, h1))
        if n == 2 and conds == ("zero_shear", "zero_shear"):
            raise InputError(
                "zero_shear at both ends of a single span leaves the curvature undetermined; "
                "give a heading or use 'natural' at one end"
            )
        ends = EndSpec(conds[0], conds[1], h0, h1)
    validate.choice("finish", finish, FINISHES)
    theta_max = validate.number("theta_max", theta_max, positive=True, high=math.pi / 2, kind="angle")
    tol = _DEFAULT_TOL[finish] if tol is None else validate.number("tol", tol, positive=True, kind="tolerance")
    max_turn = validate.number("max_turn", max_turn, positive=True, high=math.pi / 4, kind="angle")
    max_iter = validate.integer("max_iter", max_iter, low=0, high=MAX_ITERATIONS)
    if imaginary_per_span is not None:
        imaginary_per_span = validate.integer("imaginary_per_span", imaginary_per_span, low=0, high=MAX_POINTS)
    k = _stiffness(stiffness, n)
    nspan = n if closed else n - 1
    max_points = (
        max(20_000, 400 * nspan)
        if max_points is None
        else validate.integer("max_points", max_points, low=2, high=MAX_POINTS)
    )
    if not isinstance(label, str):
        raise InputTypeError(f"label must be a string, got {label!r}")

    scale, total = chord_extent(xy, closed)
    start = initial_polygon(
        xy,
        closed,
        h0 if conds[0] == "clamped" else None,
        h1 if conds[1] == "clamped" else None,
        theta_max,
        imaginary_per_span,
    )
    springs = stiffness is not None and not np.isinf(k).all()
    poly, step, iterations, max_w = _iterate(
        start, ends, k, springs, theta_max, tol * scale, max_iter, max_points, runaway=10.0 * total
    )
    cbs_curve = _cbs_samples(poly, step, h0 if conds[0] == "clamped" else None)
    report: dict[str, Any] = dict(
        iterations=iterations,
        imaginary_points=len(poly.real) - int(poly.real.sum()),
        max_w=max_w,
        start_condition=conds[0],
        end_condition=conds[1],
        finish=finish,
    )
    if finish == "cbs":
        s, x, y, heading, kappa, ridx = cbs_curve
        report["fitted_points"] = poly.xy[poly.real]
        energy = _energy(s, kappa)
        info = dict(report, bending_energy=energy)
    else:
        spline = _clothoid_limit(poly, cbs_curve, conds, h0, h1, closed, xy, k if springs else None)
        s, x, y, heading, kappa, ridx = _clothoid.sample(spline, max_turn)
        ridx = ridx[:n]
        report["fitted_points"] = spline.points  # a new array (the real vertices or the fit's)
        energy = spline.bending_energy
        info = dict(
            report,
            bending_energy=energy,
            newton_iterations=spline.iterations,
            newton_residual=spline.residual,
            cbs_bending_energy=_energy(cbs_curve[0], cbs_curve[4]),
            cbs_length=float(cbs_curve[0][-1]),
        )
    return CBSResult(
        s=s,
        x=x,
        y=y,
        heading=heading,
        curvature=kappa,
        closed=closed,
        label=label,
        info=info,
        real_indices=np.asarray(ridx),
        bending_energy=energy,
        **report,
    )


def _parse_points(
    points: Sequence[Pose] | ArrayLike, start_heading: float | None, end_heading: float | None, closed: bool
) -> tuple[FloatArray, float | None, float | None]:
    pts = list(points) if isinstance(points, (list, tuple)) else points
    h0 = None if start_heading is None else validate.number("start_heading", start_heading, kind="angle")
    h1 = None if end_heading is None else validate.number("end_heading", end_heading, kind="angle")
    if isinstance(pts, list) and pts and all(isinstance(p, Pose) for p in pts):
        if closed:
            raise InputError("a closed contour takes no headings: pass (x, y) points, not Poses")
        given: object = np.array([[p.x, p.y] for p in pts], dtype=float)
        h0 = pts[0].heading if h0 is None else h0
        h1 = pts[-1].heading if h1 is None else h1
    elif isinstance(pts, list) and any(isinstance(p, Pose) for p in pts):
        raise InputError("points must be all Poses or all (x, y) pairs, not a mixture")
    else:
        given = pts
    if closed and (h0 is not None or h1 is not None):
        raise InputError("a closed contour takes no start_heading/end_heading (it is periodic)")
    xy = validate.points("points", given, min_points=3 if closed else 2, closed=closed)
    return xy, h0, h1


def _condition(which: str, given: str | None, heading: float | None) -> str:
    if given is None:
        return "clamped" if heading is not None else "natural"
    validate.choice(f"{which}_condition", given, END_CONDITIONS)
    if given == "clamped" and heading is None:
        raise InputError(f"{which}_condition='clamped' needs a {which} heading (Pose or {which}_heading)")
    return given


def _stiffness(stiffness: float | ArrayLike | None, n: int) -> FloatArray:
    if stiffness is None:
        return np.full(n, np.inf)
    k = validate.array("stiffness", stiffness, positive=True, allow="+inf")
    if k.ndim == 0:
        return np.full(n, float(k))
    if k.shape != (n,):
        raise InputError(f"stiffness must be a scalar or one value per point ({n}), got shape {k.shape}")
    return k


def _iterate(
    poly: Polygon,
    ends: EndSpec | None,
    k: FloatArray,
    springs_on: bool,
    theta_max: float,
    tol: float,
    max_iter: int,
    max_points: int,
    runaway: float,
) -> tuple[Polygon, StepResult, int, float]:
    """The seed's iteration: move imaginary points by W, insert where |theta| > theta_max
    (``springs_on``: some real point is on an elastic support, ``k`` finite).

    Raises ConvergenceError when it stalls, when the linear system becomes singular
    (sections collapsing), and as soon as it runs away (a move larger than ``runaway``,
    10 times the real polygon's length: the seed's fixed-point iteration is unstable for
    some hairpin-rich point sets).
    """
    offset = np.zeros(len(k))
    if springs_on:
        springs = np.isfinite(k)
        measured = poly.xy[poly.real].copy()
    residual = math.inf
    for it in range(max_iter + 1):
        try:
            # numpy arithmetic of the spring system may overflow: the checks below catch it
            with (
                np.errstate(divide="ignore", invalid="ignore", over="ignore")
                if springs_on
                else contextlib.nullcontext()
            ):
                step = linear_step(poly, ends, k, offset, fixed=not springs_on)
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(
                f"CBS linear system became singular ({exc})", iterations=it, residual=residual
            ) from None
        movable = ~poly.real
        if springs_on:
            movable[np.flatnonzero(poly.real)[springs]] = True
        biggest, residual, finite, gamma, pieces, added = _assess(
            step.W, movable, step.theta_start, step.theta_end, step.length, poly.closed, theta_max
        )
        if biggest > runaway:
            raise ConvergenceError(
                "CBS iteration is running away (a move exceeds 10x the polygon length)", iterations=it, residual=biggest
            )
        if not finite:
            break
        if len(poly.xy) + added > max_points:
            raise ConvergenceError(
                f"CBS needs more than max_points={max_points} control points (has {len(poly.xy)}, wants {added} more)",
                iterations=it,
                residual=residual,
            )
        if residual < tol and added == 0:
            return poly, step, it, residual
        if it == max_iter:
            break
        poly = _advance(poly, step, movable, pieces, gamma)
        if springs_on:
            offset = _spring_offsets(poly, measured)
    raise ConvergenceError(
        "CBS iteration did not converge (max |W| above tolerance)", iterations=min(it, max_iter), residual=residual
    )


@numba.njit(cache=True)
def _assess(
    W: FloatArray,
    movable: np.ndarray,
    theta_start: FloatArray,
    theta_end: FloatArray,
    length: FloatArray,
    closed: bool,
    theta_max: float,
) -> tuple[float, float, bool, float, np.ndarray, int]:
    """One step's verdict: max |W| over all vertices and over the movable ones (NaN if any is
    NaN), whether those and the section end angles are finite, the damping factor gamma, the
    number of parts each section is to be cut into and the number of points that adds.

    gamma: the fraction of the computed move to apply; the move may rotate no section by more
    than ``_MAX_ROTATION`` rad (beyond that the linearised step (3) is not trustworthy; near
    the solution the factor is 1 and the seed's iteration is unchanged). Insertion only on
    trusted steps: while the move is damped, large theta is the pending deformation, not a
    too-coarse polygon; otherwise ceil(|theta| / theta_max) parts, at most ``_MAX_PIECES``.
    """
    P = len(W)
    nsec = len(length)
    biggest = residual = 0.0
    for v in range(P):
        a = abs(W[v])
        biggest = a if math.isnan(a) or a > biggest else biggest
        if movable[v] and (math.isnan(a) or a > residual):
            residual = a
    worst = np.empty(nsec)
    finite = math.isfinite(residual)
    for m in range(nsec):
        worst[m] = max(abs(theta_start[m]), abs(theta_end[m]))
        finite = finite and math.isfinite(theta_start[m]) and math.isfinite(theta_end[m])
    pieces = np.ones(nsec, dtype=np.int64)
    if not finite:
        return biggest, residual, False, 1.0, pieces, 0
    rot = 0.0
    for m in range(nsec):
        k = (m + 1) % P
        dW = (W[k] if movable[k] else 0.0) - (W[m] if movable[m] else 0.0)
        rot = max(rot, abs(dW) / length[m])
    gamma = 1.0 if rot <= _MAX_ROTATION else _MAX_ROTATION / rot
    cap = _MAX_PIECES if gamma == 1.0 else 1
    added = 0
    for m in range(nsec):
        pieces[m] = min(int(math.ceil(worst[m] / theta_max)), cap)
        added += max(pieces[m] - 1, 0)
    return biggest, residual, True, gamma, pieces, added


def _advance(poly: Polygon, step: StepResult, movable: np.ndarray, pieces: np.ndarray, gamma: float = 1.0) -> Polygon:
    """Move the movable vertices by gamma * W along their normals and split sections.

    Section m is cut into ``pieces[m]`` equal parts by new imaginary points placed on its
    deflected shape W(x) (the seed inserts one point where |theta| > theta_max; cutting
    into ceil(|theta| / theta_max) parts at once does in one iteration what repeated
    halving does in several, since theta at a section end scales with its length).
    """
    xy = poly.xy.copy()
    xy[movable] += gamma * step.W[movable, None] * step.normal[movable]
    real = poly.real
    split = np.flatnonzero(pieces > 1)
    if split.size:
        q = pieces[split]
        sec = np.repeat(split, q - 1)
        first = np.concatenate(([0], np.cumsum(q - 1)))[:-1]
        frac = (np.arange(len(sec)) - np.repeat(first, q - 1) + 1) / np.repeat(q, q - 1)
        seg = poly.sections[sec]
        ell = step.length[sec]
        x = frac * ell
        W = gamma * (step.W[sec] + step.theta_start[sec] * x + step.M[sec] * x**2 / 2 + step.Q[sec] * x**3 / 6)
        new = poly.xy[sec] + seg * frac[:, None] + (W / ell)[:, None] * np.column_stack([-seg[:, 1], seg[:, 0]])
        xy = np.insert(xy, sec + 1, new, axis=0)
        real = np.insert(real, sec + 1, False)
    return Polygon(xy, real, poly.closed)


def _spring_offsets(poly: Polygon, measured: FloatArray) -> FloatArray:
    """Normal offset of each real vertex from its measured position (spring elongation)."""
    seg = poly.sections
    tan = seg / np.hypot(seg[:, 0], seg[:, 1])[:, None]
    nrm = vertex_normals(tan, poly.closed)[poly.real]
    return np.einsum("ij,ij->i", poly.xy[poly.real] - measured, nrm)


def _cbs_samples(poly: Polygon, step: StepResult, h0: float | None) -> tuple[FloatArray, ...]:
    """The seed's CBS curve sampled at the polygon vertices (closing vertex repeated).

    Arc length of a section: that of its deformed local beam, ``l_arc = int_0^l
    sqrt(1 + theta(x)^2) dx`` (4-point Gauss; theta is quadratic in x). Curvature
    refinement ("exact differential geometry"): the linear beam turns by ``M dx`` per unit
    *chord* length, the curve by ``kappa ds``, so ``kappa = M dx/ds``; with dx/ds averaged
    over a section this is ``kappa = M l / l_arc``, and at a vertex the mean of its two
    sections. Measured against the exact limit (docs/cbs.md, ``benchmarks/bench_cbs.py``):
    all local formulas leave the O(h^2) error of the discrete polygon itself; this one
    gives the smallest bending-energy error (about 1/6 of the raw M's, 1/55 of the graph
    curvature ``W''/(1+W'^2)^1.5``, about that of the circle through three vertices), at a
    pointwise curvature error about twice the raw M's.
    """
    return _cbs_arrays(
        poly.xy,
        poly.real,
        step.length,
        step.M,
        step.theta_start,
        step.theta_out,
        step.theta_end,
        step.direction,
        poly.closed,
        math.nan if h0 is None else h0,
    )


@numba.njit(cache=True)
def _cbs_arrays(
    xy: FloatArray,
    real: np.ndarray,
    length: FloatArray,
    M: FloatArray,
    theta_start: FloatArray,
    theta_out: FloatArray,
    theta_end: FloatArray,
    direction: FloatArray,
    closed: bool,
    h0: float,
) -> tuple[FloatArray, ...]:
    """s, x, y, heading (unwrapped; the turn nearest ``h0`` at the start unless that is NaN),
    curvature at the vertices and the real vertices' indices (see :func:`_cbs_samples`; the
    closing vertex of a closed polygon repeated)."""
    nsec = len(length)
    P = len(M)
    ratio = np.empty(nsec)
    s = np.empty(nsec + 1)
    s[0] = 0.0
    for m in range(nsec):
        ell = length[m]
        dM = (M[(m + 1) % P] - M[m]) / (2 * ell)
        acc = 0.0
        for g in range(4):
            xq = ell * _GX[g]
            th = theta_start[m] + M[m] * xq + dM * xq**2
            acc += math.sqrt(1 + th * th) * _GW[g]
        arc = acc * ell
        ratio[m] = ell / arc
        s[m + 1] = s[m] + arc
    kap = np.empty(nsec + 1)
    for v in range(P):
        if closed:
            at_vertex = 0.5 * (ratio[(v - 1) % nsec] + ratio[v])
        elif v == 0:
            at_vertex = ratio[0]
        elif v == nsec:
            at_vertex = ratio[nsec - 1]
        else:
            at_vertex = 0.5 * (ratio[v - 1] + ratio[v])
        kap[v] = M[v] * at_vertex
    if closed:
        kap[nsec] = kap[0]
    head = np.empty(nsec + 1)
    head[0] = prev = direction[0] + theta_out[0]
    turned = 0.0  # unwrap: the wrapped changes summed
    for v in range(1, nsec + 1):
        here = direction[v] + theta_out[v] if v < nsec else direction[nsec - 1] + theta_end[nsec - 1]
        turned += wrap(here - prev)
        head[v] = head[0] + turned
        prev = here
    if not math.isnan(h0):
        shift = 2 * math.pi * round((h0 - head[0]) / (2 * math.pi))
        for v in range(nsec + 1):
            head[v] += shift
    x, y = np.empty(nsec + 1), np.empty(nsec + 1)
    for v in range(nsec + 1):
        x[v], y[v] = xy[v % P, 0], xy[v % P, 1]
    return s, x, y, head, kap, real_indices(real[:P])


def _clothoid_limit(
    poly: Polygon,
    cbs_curve: tuple[FloatArray, ...],
    conds: tuple[str, str],
    h0: float | None,
    h1: float | None,
    closed: bool,
    measured: FloatArray,
    k: FloatArray | None,
) -> _clothoid.ClothoidSpline:
    """Newton-polish the converged CBS into its exact limit (G2 piecewise clothoid; with
    elastic supports, stiffness ``k`` not None, the real points' normal offsets are unknowns too)."""
    s, _, _, heading, kappa, ridx = cbs_curve
    pts = poly.xy[ridx]
    phi0 = heading[ridx]
    if conds[0] == "clamped":
        phi0[0] = h0
    if conds[1] == "clamped":
        phi0[-1] += wrap(h1 - phi0[-1])
    turning = round((heading[-1] - heading[0]) / (2 * math.pi)) if closed else 0
    springs = {}
    if k is not None:
        normal = np.column_stack([-np.sin(phi0), np.cos(phi0)])
        springs = dict(stiffness=k, offsets0=np.einsum("ij,ij->i", pts - measured, normal))
        pts = measured
    kappa0, lengths0 = _span_line_kappa(s, kappa, ridx, closed)
    return _clothoid.fit(
        pts, phi0, kappa0, lengths0, closed=closed, start=conds[0], end=conds[1], turning=turning, **springs
    )


@numba.njit(cache=True)
def _span_line_kappa(s: FloatArray, kappa: FloatArray, ridx: np.ndarray, closed: bool) -> tuple[FloatArray, FloatArray]:
    """Curvature at the real points (sample indices ``ridx``) from a least-squares line kappa(s)
    over each span, and the span lengths.

    The limit's curvature is linear in s on a span, the CBS vertex values scatter about it
    by O(h^2) (most at the span ends, where a vertex has one section); the line fitted to
    all vertices of the span (trapezoid weights) is a better Newton start. At an interior
    real point the two adjacent spans' values are averaged.
    """
    nspan = len(ridx) if closed else len(ridx) - 1
    bounds = np.empty(nspan + 1, dtype=np.int64)  # span j: samples bounds[j] .. bounds[j + 1]
    bounds[: len(ridx)] = ridx
    bounds[nspan] = len(s) - 1 if closed else ridx[nspan]
    lengths = np.empty(nspan)
    k_start = np.empty(nspan)
    k_end = np.empty(nspan)
    for j in range(nspan):
        base = s[bounds[j]]
        S0 = S1 = S2 = T0 = T1 = 0.0
        for m in range(bounds[j], bounds[j + 1]):  # the span's sections, trapezoid weights
            h = s[m + 1] - s[m]
            sa, sb = s[m] - base, s[m + 1] - base
            ka, kb = kappa[m], kappa[m + 1]
            w = 0.5 * h
            S0 += h
            S1 += w * (sa + sb)
            S2 += w * (sa * sa + sb * sb)
            T0 += w * (ka + kb)
            T1 += w * (ka * sa + kb * sb)
        slope = (S0 * T1 - S1 * T0) / (S0 * S2 - S1 * S1)
        k_start[j] = (T0 - slope * S1) / S0
        lengths[j] = s[bounds[j + 1]] - s[bounds[j]]
        k_end[j] = k_start[j] + slope * lengths[j]
    if closed:
        out = np.empty(nspan)
        for j in range(nspan):
            out[j] = 0.5 * (k_start[j] + k_end[(j - 1) % nspan])
        return out, lengths
    out = np.empty(nspan + 1)
    out[0], out[nspan] = k_start[0], k_end[nspan - 1]
    for j in range(1, nspan):
        out[j] = 0.5 * (k_start[j] + k_end[j - 1])
    return out, lengths


@numba.njit(cache=True)
def _energy(s: FloatArray, k: FloatArray) -> float:
    """int kappa^2 ds for curvature linear between samples (exact for that)."""
    total = 0.0
    for i in range(len(s) - 1):
        total += (s[i + 1] - s[i]) * (k[i] ** 2 + k[i] * k[i + 1] + k[i + 1] ** 2)
    return total / 3.0
