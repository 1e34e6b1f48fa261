"""The 3D Kirchhoff rod between two grippers: :func:`solve`, :func:`sweep` and the result.

An inextensible, unshearable rod of length L, clamped at two :class:`Pose3` (position and
rotation; the wire leaves each gripper along the frame's x-axis and its material frame is
the gripper frame at both clamps), with stiffnesses GJ (about x), EI_y, EI_z, an optional
dead load per length (gravity) and natural curvature. Method: multiple shooting with an
exact (sixth-order Runge–Kutta) transfer matrix per segment and a banded Newton iteration on
the segments' continuity (:mod:`planner.rod3d._newton`), the 3D form of GNB's
transfer-matrix Newton; cold start: the least-potential stable equilibrium reached from
lifts of planar GNB equilibria (:mod:`planner.rod3d._cold`, :mod:`planner.rod3d._guess`);
stability from the second variation (:mod:`planner.rod3d._stability`). Derivation and
measured accuracy: ``docs/rod3d.md``.

Units: the caller's length unit (mm), stiffness in force·length² (N·mm²), loads in
force/length; forces N, moments N·mm, energies N·mm.

Reactions, as :mod:`planner.gnb`'s: ``start_force``/``start_moment`` are what the start
gripper applies to the wire (what it must hold), −n(0) and −m(0), with n(s), m(s) the force
and moment the part of the wire beyond s exerts on the part before s; ``end_force`` /
``end_moment`` the end gripper's, n(L) and m(L). Moments are about the clamp point, world
components.
"""

from __future__ import annotations

import contextvars
import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner import gnb, validate, verdicts
from planner.errors import ConvergenceError, InputError, InputTypeError
from planner.progress import Progress, as_callback
from planner.rod3d import _contact, _guess
from planner.rod3d._cold import cold_start, planar_elements
from planner.rod3d._flow import NODE, ORDER
from planner.rod3d._follow import MAX_SOLVES
from planner.rod3d._model import Rod, rod_of, rotation_between, slerp
from planner.rod3d._newton import Evaluation, Factor, Problem, newton
from planner.rod3d._pose3 import Pose3, require_pose3
from planner.rod3d._rotation import matrices, quaternions
from planner.rod3d._sampling import dimensional
from planner.rod3d._stability import stability_of
from planner.types import FloatArray

#: Default segments (multiple shooting) and integration steps per segment.
DEFAULT_SEGMENTS = 16
DEFAULT_STEPS = 4
#: Bounds of the discretisation options (``accuracy=`` refines up to MAX_STEPS per segment).
MAX_SEGMENTS = 128
MAX_STEPS = 1024
#: Smallest ``accuracy``: below it the estimate measures rounding.
MIN_ACCURACY = 1e-12
MAX_ITERATIONS = 10_000
#: The progress stage of :func:`sweep`.
SWEEP_STAGE = "rod3d sweep"
#: Most end poses in one sweep.
MAX_SWEEP_POSES = 10_000
#: Set while ``solve(accuracy=...)`` runs: its solves polish.
_POLISH: contextvars.ContextVar[bool] = contextvars.ContextVar("rod3d_polish", default=False)


@dataclass(frozen=True, eq=False)
class Rod3DResult:
    """A 3D rod equilibrium, sampled at every integration step (``samples`` = segments ×
    steps + 1 points, equally spaced in arc length).

    Arrays at the samples: ``s`` (N,) arc length; ``positions`` (N, 3); ``rotations``
    (N, 3, 3) the material frame (columns d1 = tangent, d2, d3 in world components);
    ``internal_force`` n(s) and ``internal_moment`` m(s) (N, 3; world; the part beyond s on
    the part before s); ``curvature`` (N, 3) the body components of the curvature vector u
    (twist rate about d1, bending about d2 and about d3; 1/length).

    Reactions (3-vectors, world): ``start_force``, ``start_moment``, ``end_force``,
    ``end_moment`` (see the module). ``elastic_energy`` = ½∫(u − u0)·K(u − u0) ds.

    Strain (with ``radius``, a round wire's): bending ε = r·|u⊥ − u0⊥| (u⊥ the bending
    components), torsional (shear) γ = r·|u_x − u0_x|; ``max_strain`` the largest von Mises
    equivalent strain sqrt(ε² + 3 (G/E)² γ²) with G/E = GJ/(EI_y + EI_z) (a section whose
    torsion constant is its polar moment, J = I_y + I_z); ``elastic`` whether it stays at or
    below ``yield_strain``.

    Stability: ``stability_margin`` μ L²/EI_z, the smallest constrained Rayleigh quotient of
    the second variation (> 0 stable), ``stability_error`` its discretisation error estimate;
    ``stable`` True only if the margin exceeds its error (:attr:`stability_verdict`).
    """

    start: Pose3
    end: Pose3
    length: float
    stiffness: FloatArray
    s: FloatArray
    positions: FloatArray
    rotations: FloatArray
    internal_force: FloatArray
    internal_moment: FloatArray
    curvature: FloatArray
    start_force: FloatArray
    start_moment: FloatArray
    end_force: FloatArray
    end_moment: FloatArray
    elastic_energy: float
    max_curvature: float
    max_twist: float
    iterations: int
    residual: float
    segments: int
    steps: int
    radius: float | None = None
    max_bending_strain: float | None = None
    max_torsional_strain: float | None = None
    max_strain: float | None = None
    elastic: bool | None = None
    stable: bool | None = None
    stability_margin: float = math.nan
    stability_error: float = math.nan
    label: str = ""
    info: dict[str, Any] = field(default_factory=dict)
    #: Nondimensional states at the samples (NODE layout, positions from the start over L;
    #: the quaternions continuous along the wire).
    states: FloatArray = field(default_factory=lambda: np.zeros((0, NODE)), repr=False)
    _nodes: FloatArray = field(default_factory=lambda: np.zeros((0, NODE)), repr=False)
    _factor: Factor | None = field(default=None, repr=False)

    @property
    def x(self) -> FloatArray:
        return self.positions[:, 0]

    @property
    def y(self) -> FloatArray:
        return self.positions[:, 1]

    @property
    def z(self) -> FloatArray:
        return self.positions[:, 2]

    @property
    def tangents(self) -> FloatArray:
        """d1 at the samples (N, 3)."""
        return self.rotations[:, :, 0]

    @property
    def stability_verdict(self) -> str:
        """``"stable"``, ``"unstable"``, ``"not verified stable"`` (the margin within its
        error of zero) or ``"not checked"``: GNB's rule, :func:`planner.verdicts.verdict`."""
        return verdicts.verdict(self.stable, self.stability_margin, self.stability_error)

    @property
    def stability_report(self) -> str:
        """The verdict with the margin and its error."""
        return verdicts.report(self.stable, self.stability_margin, self.stability_error)

    @functools.cached_property
    def _contact(self) -> tuple[float, int, int]:
        return _contact.contact(self.positions, self.s, self.max_curvature)

    @property
    def contact_distance(self) -> float:
        """The least distance (length units) between parts of the centre line that are at
        least π/κ_max apart along it (:mod:`planner.rod3d._contact`); inf if none are."""
        return self._contact[0]

    @property
    def contact_at(self) -> tuple[float, float] | None:
        """Arc lengths (s_i, s_j) of the closest such pair of segments when they touch
        (:attr:`self_contact`), else None."""
        if not self.self_contact:
            return None
        _, i, j = self._contact
        return float(self.s[i]), float(self.s[j])

    @property
    def self_contact(self) -> bool:
        """Whether the wire touches itself: the contact distance below twice the radius, or
        (no radius) below the sampled polyline's chord error bound max|κ| h²/4 + 1e-9 L."""
        h = self.length / (len(self.s) - 1)
        reach = 2.0 * self.radius if self.radius is not None else 0.0
        gap = self.max_curvature * h * h / 4.0 + 1e-9 * self.length
        return self.contact_distance < max(reach, gap)


def _resampled(states: FloatArray, segments: int) -> FloatArray:
    """Node states for ``segments`` from equally spaced samples (linear interpolation,
    quaternions sign-aligned and renormalised)."""
    u = np.linspace(0.0, 1.0, len(states))
    S = states.copy()
    for i in range(1, len(S)):
        if S[i, 3:7] @ S[i - 1, 3:7] < 0.0:
            S[i, 3:7] *= -1.0
    X = np.column_stack([np.interp(np.linspace(0.0, 1.0, segments + 1), u, S[:, k]) for k in range(NODE)])
    X[:, 3:7] /= np.linalg.norm(X[:, 3:7], axis=1)[:, None]
    return X


def _warm_nodes(guess: Rod3DResult | Any, start: Pose3, segments: int) -> FloatArray:
    """Node states from a previous result or chart shape (its nondimensional states turned
    rigidly from its start gripper onto ``start``)."""
    nodes = getattr(guess, "_nodes", None)
    X = nodes.copy() if nodes is not None and len(nodes) == segments + 1 else _resampled(guess.states, segments)
    Q = rotation_between(guess.start.rotation, start.rotation)
    for k in (0, 7, 10):
        X[:, k : k + 3] = X[:, k : k + 3] @ Q.T
    X[:, 3:7] = quaternions(np.einsum("ab,ibc->iac", Q, matrices(np.ascontiguousarray(X[:, 3:7]))))
    return X


def _result(
    ev: Evaluation,
    start: Pose3,
    end: Pose3,
    rod: Rod,
    prob: Problem,
    iterations: int,
    factor: Factor | None,
    stability: bool,
    radius: float | None,
    yield_strain: float | None,
    label: str,
    prior: float,
    known: tuple[float, float] | None = None,
) -> Rod3DResult:
    L, EI = rod.length, rod.EI_ref
    g_over_e = float(rod.stiffness[0] / (rod.stiffness[1] + rod.stiffness[2]))
    S, R, u, force, moment, peaks = dimensional(ev.samples, prob.kinv, prob.u0, L, EI, g_over_e)
    X = ev.X.copy()
    X[-1, :7] = prob.end  # the end node: the end pose, the last segment's force and moment
    X[-1, 7:] = ev.ends[-1, 7:13]
    margin_, error = math.nan, math.nan
    stable = None
    if stability:
        margin_, error = known if known is not None else stability_of(ev.samples, prob, rod, prior)
        stable = verdicts.is_stable(margin_, error)
    eb = et = eq = None
    elastic = None
    if radius is not None:
        eb, et, eq = float(peaks[2]) * radius, float(peaks[3]) * radius, float(peaks[4]) * radius
        elastic = None if yield_strain is None else bool(eq <= yield_strain)
    return Rod3DResult(
        start=start,
        end=end,
        length=L,
        stiffness=rod.stiffness,
        s=np.arange(len(S), dtype=float) * (L / (len(S) - 1)),
        positions=start.position + L * S[:, 0:3],
        rotations=R,
        internal_force=force,
        internal_moment=moment,
        curvature=u,
        start_force=-force[0],
        start_moment=-moment[0],
        end_force=force[-1].copy(),
        end_moment=moment[-1].copy(),
        elastic_energy=float(ev.ends[:, 13].sum()) * EI / L,
        max_curvature=float(peaks[0]),
        max_twist=float(peaks[1]),
        iterations=iterations,
        residual=ev.norm,
        segments=prob.segments,
        steps=prob.steps,
        radius=radius,
        max_bending_strain=eb,
        max_torsional_strain=et,
        max_strain=eq,
        elastic=elastic,
        stable=stable,
        stability_margin=margin_,
        stability_error=error,
        label=label or f"rod3d {L:g}",
        info={"method": "rod3d multiple shooting/Newton", "iterations": iterations, "residual": ev.norm},
        states=S,
        _nodes=X,
        _factor=factor,
    )


def solve(
    start: Pose3,
    end: Pose3,
    length: float,
    *,
    EI_y: float,
    EI_z: float,
    GJ: float,
    gravity: ArrayLike | None = None,
    natural_curvature: ArrayLike | None = None,
    guess: Rod3DResult | Any | None = None,
    radius: float | None = None,
    yield_strain: float | None = None,
    segments: int | None = None,
    steps: int | None = None,
    stability: bool = True,
    tol: float = 1e-9,
    max_iterations: int = 60,
    accuracy: float | None = None,
    label: str = "",
) -> Rod3DResult:
    """The equilibrium of a rod of ``length`` clamped at ``start`` and ``end``.

    ``EI_y``, ``EI_z``: bending stiffnesses about the material y- and z-axes (planar bending
    is about z), ``GJ`` torsional stiffness about x (force·length²). ``gravity``: dead load
    per length (3,, world, e.g. (0, 0, −w)). ``natural_curvature``: u0 (3,, body: twist,
    about y, about z; 1/length), the curvature of the unloaded wire.
    ``guess``: a previous :class:`Rod3DResult` or a chart shape (:func:`from_costates`) to
    warm-start from (its branch is followed; it is turned rigidly onto ``start``), or a planar
    :class:`~planner.gnb.GNBResult` (lifted into the grippers' plane, as the cold start lifts
    its own; e.g. GNB's equilibrium of the planar poses, to follow its branch); without
    it the cold start returns the verified-stable equilibrium of least potential among those
    Newton reaches from the lifted planar GNB equilibrium in the plane that best holds both
    grippers and its turns about the chord, other planes and twists (at once if the first is
    stable below a full loop's energy; ties between twins by a geometric rule;
    :mod:`planner.rod3d._cold`, ``docs/rod3d.md`` §4).
    ``radius`` (and ``yield_strain``, which needs it): the strains and the elastic check of
    a round wire. ``segments`` (default 16) × ``steps`` (default 4): the multiple-shooting
    segments and the sixth-order Runge–Kutta steps in each. ``tol``: end residual (the
    nondimensional equations, relative to max(1, the largest nondimensional force or
    moment)). ``accuracy``: double the steps until the Richardson estimate of the error of
    the energy (relative to max(E, EI_z/L)) and of the node positions (relative to L) meets it;
    ``info["error_estimate"]`` reports it. ``stability``: compute the margin (see
    :class:`Rod3DResult`).

    Raises :class:`~planner.errors.InfeasibleError` when the grippers are at least the length
    apart, :class:`~planner.errors.ConvergenceError` when no equilibrium is found.
    """
    start, end = require_pose3("start", start), require_pose3("end", end)
    rod = rod_of(length, EI_y, EI_z, GJ, gravity, natural_curvature)
    M = validate.integer("segments", segments, low=2, high=MAX_SEGMENTS) if segments is not None else DEFAULT_SEGMENTS
    k = validate.integer("steps", steps, low=1, high=MAX_STEPS) if steps is not None else DEFAULT_STEPS
    tol = validate.number("tol", tol, positive=True, kind="tolerance")
    max_iterations = validate.integer("max_iterations", max_iterations, low=1, high=MAX_ITERATIONS)
    stability = validate.flag("stability", stability)
    if radius is not None:
        radius = validate.number("radius", radius, positive=True, kind="length")
    if yield_strain is not None:
        yield_strain = validate.number("yield_strain", yield_strain, positive=True, kind="strain")
        if radius is None:
            raise InputError("yield_strain needs radius: the strain of a wire is its curvature times its radius")
    if not isinstance(label, str):
        raise InputTypeError(f"label must be a string, got {validate.show(label)}")
    if guess is not None and not (hasattr(guess, "states") or isinstance(guess, gnb.GNBResult)):
        raise InputTypeError(
            f"guess must be a Rod3DResult, a chart shape (from_costates) or a GNBResult, got {validate.show(guess)}"
        )
    if accuracy is not None:
        return _refined(
            start, end, rod, M, k, accuracy, guess, tol, max_iterations, stability, radius, yield_strain, label
        )
    prob = rod.problem(start, end, M, k)
    prior = math.nan
    known = None
    if guess is None:
        ev, iterations, factor, *stab = cold_start(start, end, rod, M, k, tol, max_iterations, _POLISH.get())
        known = (stab[0], stab[1])
    elif isinstance(guess, gnb.GNBResult):
        planar = _guess.planar_from(guess, start, end, rod, planar_elements(M))
        X = _guess.lift(planar, rod, M, planar.rolls[0], _guess.twist_between(planar), True, True)
        X[0, 3:7] = start.quaternion
        ev, iterations, factor = newton(X, prob, tol, max_iterations, polish=_POLISH.get())
    else:
        X = _warm_nodes(guess, start, M)
        X[0, :3] = 0.0
        X[0, 3:7] = start.quaternion
        factor = getattr(guess, "_factor", None)
        ev, iterations, factor = newton(X, prob, tol, max_iterations, factor, polish=_POLISH.get())
        prior = guess.stability_margin if isinstance(guess, Rod3DResult) else math.nan
    return _result(ev, start, end, rod, prob, iterations, factor, stability, radius, yield_strain, label, prior, known)


def _refined(
    start: Pose3,
    end: Pose3,
    rod: Rod,
    segments: int,
    steps: int,
    accuracy: Any,
    guess: Any,
    tol: float,
    max_iterations: int,
    stability: bool,
    radius: float | None,
    yield_strain: float | None,
    label: str,
) -> Rod3DResult:
    """``solve`` with the steps per segment doubled until the Richardson estimate meets ``accuracy``."""
    a = validate.number("accuracy", accuracy, kind="relative error")
    if not MIN_ACCURACY <= a < 1.0:
        raise InputError(f"accuracy must be in [{MIN_ACCURACY:g}, 1), got {a:g}")
    L, EI = rod.length, rod.EI_ref
    options = dict(
        EI_y=rod.stiffness[1],
        EI_z=rod.stiffness[2],
        GJ=rod.stiffness[0],
        gravity=rod.gravity,
        natural_curvature=rod.u0,
        tol=tol,
        max_iterations=max_iterations,
        segments=segments,
        radius=radius,
        yield_strain=yield_strain,
        label=label,
    )
    token = _POLISH.set(True)
    try:
        coarse = solve(start, end, L, guess=guess, steps=steps, stability=False, **options)
        estimate = math.inf
        while 2 * steps <= MAX_STEPS:
            steps *= 2
            fine = solve(start, end, L, guess=coarse, steps=steps, stability=False, **options)
            energy = abs(fine.elastic_energy - coarse.elastic_energy) / max(fine.elastic_energy, EI / L)
            position = float(np.abs(fine.positions[::2] - coarse.positions).max()) / L
            estimate = max(energy, position) / (2**ORDER - 1)
            if estimate <= a:
                if stability:
                    fine = solve(start, end, L, guess=fine, steps=steps, stability=True, **options)
                return dataclasses.replace(fine, info={**fine.info, "error_estimate": estimate})
            coarse = fine
    finally:
        _POLISH.reset(token)
    raise ConvergenceError(
        f"rod3d accuracy {a:g} not reached: error estimate {estimate:.2g} with {steps} steps per segment (MAX_STEPS)",
        iterations=0,
        residual=estimate,
    )


def _interpolated(a: Pose3, b: Pose3, t: float) -> Pose3:
    """The pose a fraction ``t`` from ``a`` to ``b`` (position linear, rotation along the geodesic)."""
    return Pose3.from_quaternion(a.position + t * (b.position - a.position), slerp(a.quaternion, b.quaternion, t))


def sweep(
    start: Pose3,
    ends: Sequence[Pose3],
    length: float,
    *,
    progress: bool | Progress | None = False,
    **kwargs: Any,
) -> list[Rod3DResult]:
    """Equilibria along a path of end poses (continuation, the start gripper held).

    The first pose is solved cold (or from ``guess=``), each next one warm from the previous
    result; a step that does not converge is split (the end pose interpolated: position
    linearly, rotation along the geodesic) and halved again until it does (at most
    MAX_SOLVES solves per step, :mod:`planner.rod3d._follow`). ``kwargs`` go to
    :func:`solve`. ``progress`` (:mod:`planner.progress`): ``True`` prints the stage
    :data:`SWEEP_STAGE` on stderr, a callable gets ``(stage, fraction)`` after each pose.
    """
    if isinstance(ends, Pose3) or not isinstance(ends, Sequence):
        raise InputTypeError(f"ends must be a sequence of Pose3, got {validate.show(ends)}")
    poses = [require_pose3(f"ends[{i}]", p) for i, p in enumerate(ends)]
    if not poses:
        raise InputError("ends is empty: give at least one end pose")
    if len(poses) > MAX_SWEEP_POSES:
        raise InputError(f"a sweep takes at most {MAX_SWEEP_POSES} end poses, got {len(poses)}")
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise InputTypeError(f"progress must be True, False or a callable, got {progress!r}")
    report = as_callback(progress)
    guess = kwargs.pop("guess", None)
    results: list[Rod3DResult] = []
    for i, pose in enumerate(poses):
        if not results:
            results.append(solve(start, pose, length, guess=guess, **kwargs))
        else:
            results.append(_step(results[-1], start, pose, length, kwargs))
        report(SWEEP_STAGE, (i + 1) / len(poses))
    return results


def _step(prev: Rod3DResult, start: Pose3, target: Pose3, length: float, kwargs: dict[str, Any]) -> Rod3DResult:
    """From ``prev`` to the end pose ``target`` by warm solves, halving failed steps."""
    current, t, step = prev, 0.0, 1.0
    last: ConvergenceError | None = None
    for _ in range(MAX_SOLVES):
        if t >= 1.0:
            return current
        step = min(step, 1.0 - t)
        t_next = 1.0 if step >= 1.0 - t else t + step
        pose = target if t_next == 1.0 else _interpolated(prev.end, target, t_next)
        try:
            current = solve(start, pose, length, guess=current, **kwargs)
            t, step = t_next, 2.0 * step
        except ConvergenceError as exc:
            last, step = exc, 0.5 * step
    if t >= 1.0:
        return current
    raise ConvergenceError(
        f"rod3d sweep stalled at {t:.3g} of the step to the next end pose",
        iterations=MAX_SOLVES,
        residual=math.nan if last is None else last.residual,
    )
