"""The wire job's planner: two arms move an elastic wire quasi-statically from one shape to another.

:func:`plan_wire` checks the start and goal, then takes ``job.steps`` quasi-static steps: each is a
GNB equilibrium (:func:`planner.gnb.solve`, warm-started by continuation) verified stable (in
the plane and, with a shear modulus in ``[wire]``, in space: :mod:`planner.jobs.wire._spatial`),
elastic, free of crossings and of snap-through jumps, with both tool poses reachable on a
continuous elbow branch. When the straight interpolation of the gripper poses fails, it searches
the chart of the wire's base costates (:mod:`planner.rod`); a candidate path with a step that is
unstable in space is given up for the next one. The joint path (with ``compensate_servo_load``,
beside it the servo commands of :mod:`planner.jobs._compensation`) is time-parametrised as one
path by :func:`planner.motion.timing.parametrize`.

Conventions: a wire pose is the clamp position and the wire's tangent there, pointing from the left
(start) gripper to the right (end) one; the tool's x-axis points into the wire at both grippers, so
the right tool pose is the wire's end pose turned by π (the one rule: :mod:`planner.clamps`).
Units: mm, rad (counter-clockwise from +x), s; EI in N·mm²; energies in N·mm (½∫EIκ²ds).
Derivation: ``docs/wire_job.md``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from planner import crossings, gnb, kernels, ties
from planner.clamps import tool_poses
from planner.config import CellConfig, WireJob, WireSpec
from planner.errors import ConfigError, ConvergenceError, InfeasibleError
from planner.geometry import Pose, poses_to_array, wrap_angle
from planner.gnb import GNBResult
from planner.jobs import _compensation, _motion
from planner.jobs.wire._reach import check_reach
from planner.jobs.wire._spatial import spatial_margin
from planner.jobs.wire._types import StepFailure, WirePlan, WireStep
from planner.motion.kinematics import PlanarArm, UnreachableError
from planner.progress import Progress
from planner.rod import RodShapes, costates_from_shape, integrate
from planner.types import FloatArray

__all__ = ["costate_search", "follow", "interpolate_poses", "plan_wire"]


#: Largest sample displacement between consecutive steps, as a fraction of the length,
#: before a step counts as a snap-through (a jump to another equilibrium branch).
MAX_JUMP = 0.05
#: Via points tried by the costate search, and how many of the best screened paths are
#: followed with GNB.
VIA_CANDIDATES = 48
VIA_ATTEMPTS = 4
#: Screened costate paths whose total gripper motions differ by less than this fraction of
#: the least tie (:func:`_attempt_order`): rounding moves a motion (a sum of ~200 RK4-integrated
#: step lengths) by ~1e-13 relative; paths that differ meaningfully differ by far more.
MOTION_TIE = 1e-9
#: Segments of the wire polyline used for the crossing tests (every k-th sample, at most this
#: many segments: chord error κh²/8 < 0.05 mm in the demo cell, below the wire's radius).
CHECK_SEGMENTS = 128
#: Largest deviation (fraction of the length) of a GNB shape from the costate chart's
#: prediction on a costate path (both are accurate to ~1e-6·L; another equilibrium is far).
BRANCH_TOL = 1e-3
#: Costate paths are first sampled this many times finer than the job's steps, then
#: re-sampled at equal increments of gripper motion.
FINE = 4
#: RK4 steps of the chart integration when screening costate paths (error ~1e-5·L, far
#: below ``BRANCH_TOL``; the margins only rank and screen, GNB decides).
SCREEN_STEPS = 64


@dataclass(frozen=True)
class _Cell:
    arms: tuple[PlanarArm, PlanarArm]
    wire: WireSpec
    EI: float
    steps: int

    @classmethod
    def from_config(cls, config: CellConfig) -> _Cell:
        if config.job_kind != "wire" or config.wire is None or not isinstance(config.job, WireJob):
            raise ConfigError(
                f'this is a {config.job_kind} cell; the wire planner needs job = "wire"',
                file=config.path,
                key="cell.job",
            )
        left, right = (PlanarArm.from_spec(a) for a in config.arms)
        return cls((left, right), config.wire, config.wire.bending_stiffness, config.job.steps)


def interpolate_poses(a: Pose, b: Pose, u: FloatArray) -> list[Pose]:
    """Poses from ``a`` (u = 0) to ``b`` (u = 1) at fractions ``u``: straight in position,
    shortest turn in heading."""
    dh = wrap_angle(b.heading - a.heading)
    return [Pose(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.heading + f * dh) for f in np.asarray(u, float)]


def _solve(cell: _Cell, left: Pose, right: Pose, guess: GNBResult | None, index: int) -> GNBResult:
    try:
        return gnb.solve(
            left,
            right,
            cell.wire.length,
            EI=cell.EI,
            guess=guess,
            radius=cell.wire.radius,
            yield_strain=cell.wire.yield_strain,
        )
    except (ConvergenceError, InfeasibleError) as exc:
        near = (
            " near the previous step's (a fold: the wire would snap through)"
            if guess is not None and isinstance(exc, ConvergenceError)
            else ""
        )
        raise StepFailure(index, cell.steps, f"no wire equilibrium{near}: {exc}") from exc


def _check_samples(w: GNBResult) -> NDArray[np.intp]:
    """Indices of the samples of the polyline the crossing tests use (at most
    ``CHECK_SEGMENTS`` segments, both ends included)."""
    return crossings.sample_indices(len(w.s), CHECK_SEGMENTS)


def _check_shape(cell: _Cell, w: GNBResult, prev: GNBResult | None, index: int) -> None:
    """Raise :class:`StepFailure` if the step's planar equilibrium ``w`` is not admissible
    (unstable in the plane, over-strained, crossing itself, or a jump from ``prev``)."""
    n = cell.steps
    if not w.stable:
        why = (
            "a conjugate point, it would snap"
            if w.stability_verdict == "unstable"
            else "within its error estimate of zero: it may snap"
        )
        raise StepFailure(
            index,
            n,
            f"the wire equilibrium is {w.stability_verdict} (stability margin "
            f"{w.stability_margin:.3g} ± {w.stability_error:.2g}: {why})",
        )
    if not w.elastic:
        raise StepFailure(
            index,
            n,
            f"bending strain {w.max_strain:.4g} exceeds the yield strain "
            f"{cell.wire.yield_strain:g} (max curvature {w.max_curvature:.4g}/mm, "
            f"radius {cell.wire.radius:g} mm): the wire would be bent permanently",
        )
    idx = _check_samples(w)
    hit = crossings.self_crossing(w.points[idx], w.heading[idx])
    if hit is not None:
        i, j = idx[hit[0]], idx[hit[1]]
        raise StepFailure(index, n, f"the wire crosses itself (near s = {w.s[i]:.1f} and {w.s[j]:.1f} mm)")
    if prev is not None:
        jump = float(np.max(np.hypot(w.x - prev.x, w.y - prev.y)))
        if jump > MAX_JUMP * cell.wire.length:
            raise StepFailure(
                index,
                n,
                f"the wire jumps {jump:.1f} mm from the previous step (snap-through "
                f"to another equilibrium); the previous shape is at a fold",
            )


def follow(
    cell: _Cell,
    left: Sequence[Pose],
    right: Sequence[Pose],
    progress: Progress | None = None,
    label: str = "",
    expected: FloatArray | None = None,
) -> tuple[list[GNBResult], FloatArray, list[float]]:
    """Continue the equilibrium along the gripper poses and check every step.

    ``expected`` (N, M, 2): the planned wire points at M equally spaced arc lengths (from
    the costate chart); each GNB shape must stay within ``BRANCH_TOL``·L of them, which
    proves the continuation stays on the planned equilibrium. Without it, a jump of more
    than ``MAX_JUMP``·L between steps counts as a snap-through. Returns the shapes, the
    joint path (N, 6) and the spatial stability margins (NaN when planar only); raises
    :class:`StepFailure` at the first inadmissible step.
    """
    shapes: list[GNBResult] = []
    margins: list[float] = []
    prev: GNBResult | None = None
    total = len(left)
    for k, (a, b) in enumerate(zip(left, right)):
        w = _continue(cell, a, b, shapes, k)
        _check_shape(cell, w, None if expected is not None else prev, k)
        if expected is not None:
            _check_planned(cell, w, expected[k], k)
        margins.append(spatial_margin(cell.wire, w, k, cell.steps))  # the costly check last
        shapes.append(w)
        prev = w
        if progress is not None and (k % 20 == 0 or k == total - 1):
            progress(f"equilibria ({label})", (k + 1) / total)
    q = _joint_path(cell, left, right, shapes)
    return shapes, q, margins


def _continue(cell: _Cell, left: Pose, right: Pose, shapes: Sequence[GNBResult], index: int) -> GNBResult:
    """The next equilibrium, warm-started from the secant predictor 2 w_k − w_(k−1) of the last
    two (steps are about equal in gripper motion; it saves a third of the Newton steps),
    else from the last shape, else cold."""
    if len(shapes) >= 2:
        last, before = shapes[-1], shapes[-2]
        if last.nodes.shape == before.nodes.shape:
            try:
                return _solve(cell, left, right, replace(last, nodes=2.0 * last.nodes - before.nodes), index)
            except StepFailure:
                pass
    return _solve(cell, left, right, shapes[-1] if shapes else None, index)


def _check_planned(cell: _Cell, w: GNBResult, planned: FloatArray, index: int) -> None:
    x, y, _, _ = w.at(np.linspace(0.0, w.length, len(planned)))
    dev = float(np.max(np.hypot(x - planned[:, 0], y - planned[:, 1])))
    if dev > BRANCH_TOL * cell.wire.length:
        raise StepFailure(
            index, cell.steps, f"the GNB continuation left the planned equilibrium (deviation {dev:.3g} mm)"
        )


def _joint_path(cell: _Cell, left: Sequence[Pose], right: Sequence[Pose], shapes: Sequence[GNBResult]) -> FloatArray:
    """Joint path of both arms on the elbow branches that keep the links off the wire."""
    lt, rt = tool_poses(left, right)
    per_arm: list[list[FloatArray]] = []
    for arm, poses in zip(cell.arms, (lt, rt)):
        options, errors = [], []
        for branch in (1, -1):
            try:
                options.append(arm.ik_path(poses, branch=branch))
            except UnreachableError as exc:
                errors.append(exc)
        if not options:
            worst = max(errors, key=lambda e: e.index or 0)
            raise StepFailure(worst.index or 0, cell.steps, f"the {arm.name} arm cannot reach its tool pose: {worst}")
        per_arm.append(options)
    failure: StepFailure | None = None
    for ql in per_arm[0]:
        for qr in per_arm[1]:
            hit = _first_collision(cell, ql, qr, shapes)
            if hit is None:
                return np.hstack([ql, qr])
            if failure is None or hit.index > failure.index:
                failure = hit
    assert failure is not None
    raise failure


def _first_collision(cell: _Cell, ql: FloatArray, qr: FloatArray, shapes: Sequence[GNBResult]) -> StepFailure | None:
    left_pts = cell.arms[0].joint_points(ql)
    right_pts = cell.arms[1].joint_points(qr)
    names = (cell.arms[0].name, cell.arms[1].name)
    for k, w in enumerate(shapes):
        arms = (left_pts[k], right_pts[k])
        idx = _check_samples(w)
        hit = crossings.wire_link_crossing(w.points[idx], arms)
        if hit is not None:
            i, a, j = int(idx[hit[0]]), hit[1], hit[2]
            return StepFailure(
                k, cell.steps, f"the wire (near s = {w.s[i]:.1f} mm) crosses link {j + 1} of the {names[a]} arm"
            )
        cross = crossings.arm_arm_crossing(arms)
        if cross is not None:
            return StepFailure(
                k,
                cell.steps,
                f"link {cross[0] + 1} of the {names[0]} arm crosses link {cross[1] + 1} of the {names[1]} arm",
            )
    return None


# --------------------------------------------------------------------------- costate search
def _costates(w: GNBResult) -> FloatArray:
    return costates_from_shape(w.start, w.s, w.x, w.y, w.curvature, w.length)


def _screen(cell: _Cell, r: RodShapes) -> tuple[float, str | None]:
    """Screen the chart shapes of a costate path: (min stability margin, first problem or None)."""
    margin = r.stability_margin
    strain = np.max(np.abs(r.curvature), axis=1) * cell.wire.radius
    bad_stab = np.flatnonzero(margin <= 0.0)
    if bad_stab.size:
        return float(np.min(margin)), f"step {int(bad_stab[0])} is unstable (a conjugate point)"
    bad_strain = np.flatnonzero(strain > cell.wire.yield_strain)
    if bad_strain.size:
        k = int(bad_strain[0])
        return float(np.min(margin)), f"step {k} exceeds the yield strain ({strain[k]:.4g})"
    for k in range(len(strain)):
        if crossings.self_crossing(np.column_stack([r.x[k], r.y[k]]), r.heading[k]) is not None:
            return float(np.min(margin)), f"step {k}: the wire crosses itself"
    return float(np.min(margin)), None


def _costate_path(a0: FloatArray, a1: FloatArray, via: FloatArray | None, lam: FloatArray) -> FloatArray:
    """Costates at path fractions ``lam``: straight from a0 to a1, or through ``via`` at 1/2."""
    u = np.asarray(lam, float)[:, None]
    if via is None:
        return a0 + u * (a1 - a0)
    first = np.minimum(u, 0.5) * 2.0
    second = np.maximum(u - 0.5, 0.0) * 2.0
    return a0 + first * (via - a0) + second * (a1 - via)


def _lerp_pose_array(a: Pose, b: Pose, lam: FloatArray) -> FloatArray:
    """(K, 3) poses of :func:`interpolate_poses` as an array."""
    d = np.array([b.x - a.x, b.y - a.y, wrap_angle(b.heading - a.heading)])
    return np.array([a.x, a.y, a.heading]) + np.asarray(lam, float)[:, None] * d


def _compose(left: FloatArray, r: RodShapes) -> tuple[FloatArray, FloatArray]:
    """World right-gripper poses (K, 3) and wire points (K, M, 2) of the chart shapes
    (integrated at the origin) placed at the left poses (K, 3)."""
    c, s = np.cos(left[:, 2:3]), np.sin(left[:, 2:3])
    px = left[:, 0:1] + c * r.x - s * r.y
    py = left[:, 1:2] + s * r.x + c * r.y
    right = np.column_stack([px[:, -1], py[:, -1], left[:, 2] + r.heading[:, -1]])
    return right, np.stack([px, py], axis=-1)


def _uniform_in_motion(
    cell: _Cell, ends: tuple[Pose, Pose], a0: FloatArray, a1: FloatArray, vias: Sequence[FloatArray | None], n: int
) -> tuple[FloatArray, FloatArray]:
    """Path fractions (V, n + 1) of ``n + 1`` steps with equal gripper motion (mm, heading
    weighted by L/4) along each costate path (one per via point), and each path's total
    gripper motion (V,)."""
    lam = np.linspace(0.0, 1.0, FINE * n + 1)
    pl = _lerp_pose_array(ends[0], ends[1], lam)
    paths = np.concatenate([_costate_path(a0, a1, via, lam) for via in vias])
    r = integrate(Pose(0.0, 0.0, 0.0), paths, cell.wire.length, steps=SCREEN_STEPS // 2, jacobian=False)
    w = np.array([1.0, 1.0, 0.25 * cell.wire.length])
    out, total = np.empty((len(vias), n + 1)), np.empty(len(vias))
    for v in range(len(vias)):
        pr, _ = _compose(pl, r.select(np.arange(v * len(lam), (v + 1) * len(lam))))
        d = np.linalg.norm(np.diff(pl, axis=0) * w, axis=1) + np.linalg.norm(np.diff(pr, axis=0) * w, axis=1)
        measure = np.concatenate([[0.0], np.cumsum(d)])
        out[v] = np.interp(np.linspace(0.0, measure[-1], n + 1), measure, lam)
        total[v] = measure[-1]
    return out, total


def _attempt_order(via: Sequence[bool], motion: Sequence[float]) -> list[int]:
    """Order in which screened costate paths are followed: those without a via point (the
    straight path) first, then the least total gripper motion (mm). Motions within
    ``MOTION_TIE`` of the least (relative) tie and go in the candidates' order (the seeded
    via points'), so rounding of the motions cannot reorder them."""
    straight = [i for i, v in enumerate(via) if not v]
    vias = [i for i, v in enumerate(via) if v]
    if not vias:
        return straight
    tol = MOTION_TIE * min(abs(motion[i]) for i in vias)
    return straight + [vias[k] for k in ties.rank([motion[i] for i in vias], tol)]


def costate_search(
    cell: _Cell, ends: tuple[Pose, Pose], start: GNBResult, goal: GNBResult, progress: Progress | None = None
) -> tuple[list[GNBResult], FloatArray, list[float], list[Pose], list[Pose], str]:
    """Plan in the base-costate chart from the start shape to the goal shape.

    ``ends``: the left gripper's start and goal wire poses (it moves straight between
    them). The straight costate path and ``VIA_CANDIDATES`` paths through random via
    points (seeded: plans are reproducible) are screened in one vectorised integration;
    the straight one, then the screened ones with the least gripper motion
    (:func:`_attempt_order`), are followed with GNB (at most ``VIA_ATTEMPTS``; the chart is
    planar, so a path unstable in space is found out by following it, and the next one tried).
    Returns shapes, joint path, spatial stability margins, left and right gripper poses and a
    description of the path used;
    raises :class:`InfeasibleError` listing why each candidate failed.
    """
    n = cell.steps
    a0, a1 = _costates(start), _costates(goal)
    rng = np.random.default_rng(20140101)
    spread = max(float(np.linalg.norm(a1 - a0)), 1.0)
    mid = 0.5 * (a0 + a1)
    vias: list[FloatArray | None] = [None] + [
        mid + 0.5 * spread * rng.standard_normal(3) for _ in range(VIA_CANDIDATES)
    ]
    lams, motion = _uniform_in_motion(cell, ends, a0, a1, vias, n)
    paths = np.concatenate([_costate_path(a0, a1, via, lam) for via, lam in zip(vias, lams)])
    shapes_all = integrate(Pose(0.0, 0.0, 0.0), paths, cell.wire.length, steps=SCREEN_STEPS)
    reasons: list[str] = []
    screened = []
    for v, via in enumerate(vias):
        r = shapes_all.select(np.arange(v * (n + 1), (v + 1) * (n + 1)))
        _, problem = _screen(cell, r)
        what = (
            "the straight costate path"
            if via is None
            else ("the costate path via (m0, nx, ny) = (" + ", ".join(f"{c:.3g}" for c in via) + ")")
        )
        if problem is None:
            screened.append((via is not None, float(motion[v]), what, lams[v], r))
        elif via is None:
            reasons.append(f"{what}: {problem}")
    if not screened:
        reasons.append(f"none of {VIA_CANDIDATES} via points gives a stable, elastic costate path")
        raise InfeasibleError("; ".join(reasons))
    order = _attempt_order([c[0] for c in screened], [c[1] for c in screened])
    for _, _, what, lam, r in (screened[i] for i in order[:VIA_ATTEMPTS]):
        left = interpolate_poses(ends[0], ends[1], lam)
        pr, planned = _compose(poses_to_array(left), r)
        # the chart's end poses carry its integration error (~1e-8 L): use the exact requested ones
        right = [start.end] + [Pose(*p) for p in pr[1:-1]] + [goal.end]
        try:
            shapes, q, margins = follow(cell, left, right, progress, what, expected=planned)
        except StepFailure as exc:
            reasons.append(f"{what}: {exc}")
            continue
        return shapes, q, margins, left, right, what
    raise InfeasibleError("; ".join(reasons))


# --------------------------------------------------------------------------- the job
def plan_wire(config: CellConfig, progress: Progress | None = None) -> WirePlan:
    """Plan the wire job of ``config`` (see the module docstring).

    ``progress(stage, fraction)`` (:data:`planner.progress.Progress`) is called now and then.
    Raises :class:`~planner.errors.ConfigError` (not a wire cell) and
    :class:`~planner.errors.InfeasibleError` when the start or goal poses are out of reach,
    the start (or, if needed, goal) equilibrium is unstable or over-strained, or no
    admissible motion is found (naming the step and the reason of every attempt); nothing
    is written in those cases.
    """
    cell = _Cell.from_config(config)
    job = config.job
    assert isinstance(job, WireJob)
    say = progress if progress is not None else (lambda stage, fraction: None)
    clock: dict[str, float] = {}
    t0 = time.perf_counter()
    n = job.steps
    u = np.linspace(0.0, 1.0, n + 1)
    left = interpolate_poses(job.start[0], job.goal[0], u)
    right = interpolate_poses(job.start[1], job.goal[1], u)
    say("end states", 0.0)
    for which, a, b in (("start", left[0], right[0]), ("goal", left[-1], right[-1])):
        _check_end_poses(cell, a, b, which)
    spatial = cell.wire.torsional_stiffness is not None
    with kernels.compiling(say, kernels.ROD3D_MODULES if spatial else kernels.GNB_MODULES):  # the first solves
        start = _admissible_end(cell, left[0], right[0], None, 0, "start")
    attempts: tuple[str, ...] = ()
    try:
        shapes, q, margins = follow(cell, left, right, say, "straight gripper interpolation")
        method = "straight interpolation of the gripper poses"
    except StepFailure as first:
        failed = f"the straight interpolation of the gripper poses fails at {first}"
        attempts = (failed,)
        goal = _admissible_end(cell, left[-1], right[-1], start, n, "goal", failed)
        try:
            with kernels.compiling(say, kernels.ROD_MODULES):  # the first chart integration
                shapes, q, margins, left, right, method = costate_search(cell, (left[0], left[-1]), start, goal, say)
        except InfeasibleError as exc:
            raise InfeasibleError(
                f"no admissible wire motion: {failed}; the search in the wire's base "
                f"costates found no alternative: {exc}"
            ) from exc
    clock["equilibria"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    say("time parametrisation", 0.0)
    plan = _assemble(config, cell, left, right, shapes, q, margins, method, attempts)
    clock["time_parametrisation"] = time.perf_counter() - t1
    clock["total"] = time.perf_counter() - t0
    say("done", 1.0)
    return WirePlan(
        config=plan.config,
        steps=plan.steps,
        trajectory=plan.trajectory,
        method=plan.method,
        attempts=plan.attempts,
        info={**plan.info, "timing_s": clock},
    )


def _check_end_poses(cell: _Cell, left: Pose, right: Pose, which: str) -> None:
    """Raise :class:`InfeasibleError` if the grippers are too far apart for the wire, or an
    arm cannot take its tool pose, at the start or goal."""
    d = left.distance_to(right)
    if d >= cell.wire.length:
        raise InfeasibleError(
            f"the {which} state is not admissible: the grippers are {d:.1f} mm apart but the "
            f"wire is {cell.wire.length:g} mm long (it must be longer than the distance)"
        )
    check_reach(cell.arms, left, right, f"the {which} state is not admissible: ", "its gripper there")


def _admissible_end(
    cell: _Cell, left: Pose, right: Pose, other: GNBResult | None, index: int, which: str, context: str = ""
) -> GNBResult:
    """The equilibrium at the start or goal poses (cold start, else warm from ``other``), checked."""
    extra = f" ({context})" if context else ""
    try:
        try:
            w = _solve(cell, left, right, None, index)
        except StepFailure:
            if other is None:
                raise
            w = _solve(cell, left, right, other, index)
        _check_shape(cell, w, None, index)
        spatial_margin(cell.wire, w, index, cell.steps)
    except StepFailure as exc:
        raise InfeasibleError(f"the {which} state is not admissible: {exc.reason}{extra}") from exc
    return w


def _assemble(
    config: CellConfig,
    cell: _Cell,
    left: Sequence[Pose],
    right: Sequence[Pose],
    shapes: Sequence[GNBResult],
    q: FloatArray,
    margins: Sequence[float],
    method: str,
    attempts: tuple[str, ...],
) -> WirePlan:
    """Steps and the trajectory to stream: with ``compensate_servo_load`` the commands are
    ``q − τ_ext/kp`` (:mod:`planner.jobs._compensation`), time-parametrised together with the
    joint path the arms will follow (both within the joint limits, all four grippers —
    commanded and real — within ``max_gripper_speed``), and lead the arms by
    :func:`~planner.jobs._compensation.command_lead`; the steps' ``time`` is when the arms
    pass them."""
    job = config.job
    assert isinstance(job, WireJob)
    joints = config.joints
    if job.compensate_servo_load:
        command = q - _compensation.load_corrections(cell.arms, _compensation.joint_stiffness(joints), q, shapes)
        lead = _compensation.command_lead(joints, job.rate_hz)
        path = np.hstack([command, q])
    else:
        command, lead, path = q, 0.0, q
    both = _motion.parametrize(joints, cell.arms, path, rate_hz=job.rate_hz, max_gripper_speed=job.max_gripper_speed)
    times = _motion.waypoint_times(both, path) + lead
    traj = _compensation.hold_at_end(_motion.columns(both, len(joints), tuple(j.name for j in joints)), lead)
    steps = tuple(
        WireStep(
            index=k,
            time=float(times[k]),
            left=left[k],
            right=right[k],
            shape=w,
            q=q[k],
            command=command[k],
            energy=float(w.elastic_energy),
            max_strain=float(w.max_strain or 0.0),
            stability_margin=float(w.stability_margin),
            spatial_stability_margin=float(margins[k]),
        )
        for k, w in enumerate(shapes)
    )
    servo = {
        "compensated": job.compensate_servo_load,
        "lead_s": lead,
        "max_correction_rad": float(np.max(np.abs(command - q))),
    }
    return WirePlan(
        config=config,
        steps=steps,
        trajectory=traj,
        method=method,
        attempts=attempts,
        info={"EI": cell.EI, "length": cell.wire.length, "servo_compensation": servo},
    )
