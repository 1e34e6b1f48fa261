"""Time parametrisation of a joint-space path under velocity and acceleration limits.

:func:`parametrize` turns waypoints q_k (N, dof) into a :class:`JointTrajectory` sampled at
``rate_hz`` along the not-a-knot cubic spline through them (:func:`path_spline`), starting and
ending at rest, with |q̇_j| ≤ vmax_j and |q̈_j| ≤ amax_j for every joint and, optionally, position
limits and a cap ``tool_speed`` on the path speed ṡ or, given ``tool_speed_of(q, q̇)`` (e.g.
|J(q) q̇|), on the tool's true speed. The profile is that of TOPP-RA's two reachability passes
(Pham & Pham 2018) in closed form on a grid holding every waypoint; the *sampled* output is checked
against the true limits (:func:`check_limits`), the limits are shrunk locally where a sample exceeds
them, and :class:`~planner.errors.LimitError` is raised after a few attempts.

Units: rad, rad/s, rad/s², s; ``path_s`` in its own unit (e.g. the tool's arc length, mm; by
default the cumulative joint-space distance, rad), ``tool_speed`` in that unit per second (or in
the unit of ``tool_speed_of``). Derivation and why the tool's true speed: ``docs/timing.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from planner import validate
from planner.errors import InputError, InputTypeError, LimitError
from planner.motion.trajectory import JointTrajectory
from planner.progress import Progress
from planner.types import FloatArray

__all__ = ["JointTrajectory", "parametrize", "path_spline", "check_limits", "ToolSpeed"]

ToolSpeed = Callable[[FloatArray, FloatArray], FloatArray]
"""``tool_speed_of(q, qd)``: the tool's speed for joint positions and velocities (M, dof),
shape (M,); it must be homogeneous of degree one in qd (e.g. |J(q) qd|)."""


_ATTEMPTS = 6
#: Most samples of a trajectory (and points of the TOPP grid).
MAX_SAMPLES = 10_000_000
_REL_TOL = 1e-9  # relative slack when comparing samples with the limits (round-off only)


def _per_joint(name: str, value: ArrayLike, dof: int, positive: bool = True) -> FloatArray:
    arr = validate.array(name, value, positive=positive)
    if arr.ndim == 0:
        return np.full(dof, float(arr))
    if arr.shape != (dof,):
        raise InputError(f"{name} must be a scalar or {dof} values (one per joint), got shape {arr.shape}")
    return arr


def path_spline(waypoints: ArrayLike, path_s: ArrayLike | None = None) -> CubicSpline:
    """The geometric path used by :func:`parametrize`: a not-a-knot cubic spline q(s).

    ``path_s`` (N,) must increase strictly; by default it is the cumulative joint-space
    distance between waypoints (rad). Raises ``ValueError`` for repeated waypoints."""
    W = validate.array("waypoints", waypoints)
    if W.ndim != 2 or len(W) < 2 or W.shape[1] < 1:
        raise InputError(f"waypoints must be an (N, dof) array with N >= 2, got shape {W.shape}")
    if path_s is None:
        gaps = np.linalg.norm(np.diff(W, axis=0), axis=1)
        if np.any(gaps == 0):
            i = int(np.flatnonzero(gaps == 0)[0])
            raise InputError(f"waypoints {i} and {i + 1} are equal; give path_s or remove the repeat")
        ss = np.concatenate([[0.0], np.cumsum(gaps)])
    else:
        ss = validate.array("path_s", path_s)
        if ss.shape != (len(W),):
            raise InputError(f"path_s must be {len(W)} finite values, got shape {ss.shape}")
        if np.any(np.diff(ss) <= 0):
            i = int(np.flatnonzero(np.diff(ss) <= 0)[0])
            raise InputError(
                f"path_s must increase strictly, but path_s[{i + 1}] = {ss[i + 1]!r} <= path_s[{i}] = {ss[i]!r}"
            )
    return CubicSpline(ss, W, bc_type="not-a-knot")


def _bounds(a: FloatArray, b: FloatArray, A: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rows of -A <= b x + a u <= A as u in [-w - r x, w - r x]: w = A/|a|, r = b/a; rows with
    a ≈ 0 give no bound on u (w = inf, r = 0) but x <= A/|b|, returned as the third array."""
    absa = np.abs(a)
    moving = absa > 1e-12 * max(float(np.max(absa)), 1e-300)
    safe = np.where(moving, a, 1.0)
    w = np.where(moving, A / np.abs(safe), np.inf)
    r = np.where(moving, b / safe, 0.0)
    with np.errstate(divide="ignore"):
        still = np.where(~moving & (np.abs(b) > 0), A / np.abs(b), np.inf)
    return w, r, np.min(still, axis=-1)


def _grid(knots: FloatArray, M: int) -> FloatArray:
    """About ``M`` points with spacing at most (s_end - s_0) / (M - 1) that include every knot of
    the spline and at least two intervals between knots, so q'' (linear between knots) is resolved:
    where ṡ is constant (e.g. held at
    the tool speed) the acceleration is then linear across each grid interval and meeting the
    limits at both of its ends meets them all along it."""
    h = (knots[-1] - knots[0]) / (M - 1)
    pieces = np.maximum(2, np.ceil(np.diff(knots) / h * (1 - 1e-12))).astype(int)
    parts = [np.linspace(a, b, n, endpoint=False) for a, b, n in zip(knots[:-1], knots[1:], pieces)]
    return np.concatenate(parts + [knots[-1:]])


def _limit_curves(
    grid: FloatArray, d1: FloatArray, d2: FloatArray, V: FloatArray, A: FloatArray, tool_cap: FloatArray | None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Constraint rows of each grid interval i, on (x_i, u_i): the acceleration limits ``A`` at s_i
    (with x_i) and at s_{i+1} (with x_{i+1} = x_i + 2 Δ u_i, "interpolation" discretisation),
    as u in [-w - r x, w - r x] (w, r of shape (M - 1, 2 dof)), and the largest x_i for which
    these u-intervals intersect and the velocity limits and ``tool_cap`` (a bound on x at
    each grid point, or None) hold at s_i. ``V`` and ``A`` are given per grid point and joint,
    shape (M, dof)."""
    two = 2.0 * np.diff(grid)[:, None]
    w0, r0, x0 = _bounds(d1[:-1], d2[:-1], A[:-1])
    w1, r1, x1 = _bounds(d1[1:] + two * d2[1:], d2[1:], A[1:])
    w, r = np.concatenate([w0, w1], axis=1), np.concatenate([r0, r1], axis=1)
    absd = np.abs(d1[:-1])
    with np.errstate(divide="ignore"):
        xlim = np.min((V[:-1] / absd) ** 2, axis=1)
    xlim = np.minimum(xlim, np.minimum(x0, x1))
    diff = r[:, None, :] - r[:, :, None]  # [i, j, k] = r_k - r_j: lower bound j below upper bound k
    with np.errstate(invalid="ignore"):
        wsum = w[:, None, :] + w[:, :, None]
        pair = np.where(diff > 0, wsum / np.where(diff > 0, diff, 1.0), np.inf)
    xlim = np.minimum(xlim, np.min(pair, axis=(1, 2)))
    if tool_cap is not None:
        xlim = np.minimum(xlim, tool_cap[:-1])
    return w, r, xlim


def _passes(ds: FloatArray, w: FloatArray, r: FloatArray, xlim: FloatArray) -> FloatArray:
    """Backward (controllable sets) then forward (greedy) pass; returns x = ṡ² on the grid."""
    M = len(xlim) + 1
    W, R, X, D = w.tolist(), r.tolist(), xlim.tolist(), ds.tolist()
    K = [0.0] * M
    for i in range(M - 2, -1, -1):
        two = 2.0 * D[i]
        bound, nxt = X[i], K[i + 1]
        for wj, rj in zip(W[i], R[i]):
            if wj == math.inf:
                continue
            c = 1.0 - two * rj
            if c > 0.0:
                bound = min(bound, (nxt + two * wj) / c)  # lowest u still reaches x <= K_{i+1}
            elif c < 0.0:
                bound = min(bound, two * wj / -c)  # highest u still keeps x_{i+1} >= 0
        K[i] = max(bound, 0.0)
    x = [0.0] * M
    for i in range(M - 1):
        xi = x[i]
        umax = min((wj - rj * xi for wj, rj in zip(W[i], R[i]) if wj != math.inf), default=math.inf)
        x[i + 1] = max(0.0, min(xi + 2.0 * D[i] * umax, K[i + 1]))
    x[-1] = 0.0
    return np.array(x)


def check_limits(
    traj: JointTrajectory,
    vmax: ArrayLike,
    amax: ArrayLike,
    *,
    qmin: ArrayLike | None = None,
    qmax: ArrayLike | None = None,
) -> None:
    """Raise :class:`LimitError` naming the joint, time, value and limit of the first sample of
    ``traj`` outside |qd| ≤ vmax, |qdd| ≤ amax or qmin ≤ q ≤ qmax."""
    dof = traj.dof
    checks = [
        ("velocity", np.abs(traj.qd), _per_joint("vmax", vmax, dof), "rad/s"),
        ("acceleration", np.abs(traj.qdd), _per_joint("amax", amax, dof), "rad/s^2"),
    ]
    for what, values, limit, unit in checks:
        bad = values > limit * (1.0 + _REL_TOL)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise LimitError(
                f"joint '{traj.joint_names[j]}' {what} {values[k, j]:.6g} {unit} at t = {traj.t[k]:.3f} s "
                f"exceeds its limit {limit[j]:.6g} {unit}"
            )
    for what, bound, sign in (("below its lower", qmin, -1.0), ("above its upper", qmax, 1.0)):
        if bound is None:
            continue
        b = _per_joint("qmin" if sign < 0 else "qmax", bound, dof, positive=False)
        bad = sign * (traj.q - b) > 1e-12
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise LimitError(
                f"joint '{traj.joint_names[j]}' position {math.degrees(traj.q[k, j]):.4f} deg at "
                f"t = {traj.t[k]:.3f} s is {what} limit {math.degrees(b[j]):.4f} deg"
            )


def _tool_rate(tool_speed_of: ToolSpeed, q: FloatArray, d1: FloatArray) -> FloatArray:
    """ρ = tool_speed_of(q, q'): the tool's speed per unit path speed, checked."""
    rho = np.asarray(tool_speed_of(q, d1), dtype=float)
    if rho.shape != (len(q),) or not np.all(np.isfinite(rho)) or np.any(rho < 0):
        raise InputError(f"tool_speed_of must return {len(q)} finite non-negative speeds, got shape {rho.shape}")
    return rho


def _interval_max_rate(tool_speed_of: ToolSpeed, spline: CubicSpline, grid: FloatArray) -> FloatArray:
    """At each grid point, the largest ρ found on the grid intervals next to it (at their ends
    and midpoints). Capping x_i ≤ (tool_speed / ρ̂_i)² at both ends of an interval caps the
    tool speed all along it (x is monotone across an interval, ρ² x ≤ max ρ² · max(x_i, x_{i+1})),
    up to the variation of ρ between the three points where it is evaluated."""
    mid = 0.5 * (grid[:-1] + grid[1:])
    rho = _tool_rate(tool_speed_of, spline(grid), spline(grid, 1))
    rho_mid = _tool_rate(tool_speed_of, spline(mid), spline(mid, 1))
    per_interval = np.maximum(np.maximum(rho[:-1], rho[1:]), rho_mid)
    out = rho.copy()
    out[:-1] = np.maximum(out[:-1], per_interval)
    out[1:] = np.maximum(out[1:], per_interval)
    return out


def _check_tool_speed(traj: JointTrajectory, speed: FloatArray, tool_speed: float) -> None:
    """Raise :class:`LimitError` at the first sample whose tool speed exceeds ``tool_speed``."""
    bad = speed > tool_speed * (1.0 + _REL_TOL)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise LimitError(f"tool speed {speed[k]:.6g} at t = {traj.t[k]:.3f} s exceeds tool_speed {tool_speed:.6g}")


def _shrink_locally(shrink: FloatArray, grid: FloatArray, s: FloatArray, ratio: FloatArray) -> FloatArray:
    """Grow the per-grid-point ``shrink`` at both ends of the grid intervals holding samples
    (at path parameters ``s``) whose ``ratio`` of value to limit exceeds 1: by twice the
    excess, and at least doubled where it had been grown before."""
    bad = ratio > 1.0 + _REL_TOL
    i = np.clip(np.searchsorted(grid, s[bad], side="right") - 1, 0, len(grid) - 2)
    excess = ratio[bad] - 1.0
    out = shrink.copy()
    for ends in (i, i + 1):
        grown = np.minimum(0.5, np.maximum(2.0 * shrink[ends], shrink[ends] + 2.0 * excess))
        np.maximum.at(out, ends, grown)
    return out


def parametrize(
    waypoints: ArrayLike,
    vmax: ArrayLike,
    amax: ArrayLike,
    rate_hz: float = 100.0,
    *,
    path_s: ArrayLike | None = None,
    tool_speed: float | None = None,
    tool_speed_of: ToolSpeed | None = None,
    joint_names: Sequence[str] | None = None,
    gridpoints: int | None = None,
    qmin: ArrayLike | None = None,
    qmax: ArrayLike | None = None,
    margin: float = 2e-3,
    progress: Progress | None = None,
) -> JointTrajectory:
    """Near time-optimal trajectory along the spline through ``waypoints`` (N, dof), rad.

    ``vmax`` (rad/s) and ``amax`` (rad/s²): scalars or one per joint. ``rate_hz``: output
    sample rate. ``path_s`` (N,): path parameter of each waypoint (e.g. the tool's arc length,
    mm). ``tool_speed``: a cap on the tool's speed: on the tool speed ``tool_speed_of(q, qd)``
    when that is given (e.g. :meth:`planner.motion.kinematics.PlanarArm.tool_speed`, mm/s), else on
    the path speed ṡ (then ``path_s`` must be given). ``gridpoints``: size of the uniform part
    of the TOPP grid, which also contains every waypoint (default max(1000, 4 (N - 1) + 1)).
    ``qmin``/``qmax``: position limits also checked on the samples. ``margin``: initial
    relative shrink of the joint limits (grown automatically, on the grid intervals where a
    sample would exceed the true limits; the tool-speed cap starts unshrunk and is shrunk
    likewise only where a sample exceeds it). Returns a :class:`JointTrajectory` whose ``info`` holds the path parameter
    ``path_s``, the path speed ``path_speed`` and (with ``tool_speed``) the ``tool_speed``
    at each sample, the peak |qd| and |qdd| per joint and how the profile was computed.
    """
    spline = path_spline(waypoints, path_s)
    dof = spline.c.shape[-1]
    V, A = _per_joint("vmax", vmax, dof), _per_joint("amax", amax, dof)
    rate_hz = validate.number("rate_hz", rate_hz, positive=True, kind="rate")
    if tool_speed is not None:
        if path_s is None and tool_speed_of is None:
            raise InputError("tool_speed needs path_s (the tool's arc length at each waypoint) or tool_speed_of")
        tool_speed = validate.number("tool_speed", tool_speed, positive=True, kind="speed")
    elif tool_speed_of is not None:
        raise InputError("tool_speed_of is given but no tool_speed to cap it at")
    if tool_speed_of is not None and not callable(tool_speed_of):
        raise InputTypeError(f"tool_speed_of must be a callable, got {tool_speed_of!r}")
    if joint_names is not None and not isinstance(joint_names, (list, tuple)):
        raise InputTypeError(f"joint_names must be a list of {dof} names, got {joint_names!r}")
    names = tuple(joint_names) if joint_names is not None else tuple(f"j{i}" for i in range(dof))
    if len(names) != dof or not all(isinstance(n, str) for n in names):
        raise InputError(f"joint_names must name {dof} joints (strings), got {names!r}")
    margin = validate.number("margin", margin, low=0.0, high=0.5)
    n_way = len(spline.x)
    M = (
        validate.integer("gridpoints", gridpoints, low=2, high=MAX_SAMPLES)
        if gridpoints is not None
        else max(1000, 4 * (n_way - 1) + 1)
    )
    grid = _grid(spline.x, M)
    d1, d2 = spline(grid, 1), spline(grid, 2)
    rho = None if tool_speed_of is None else _interval_max_rate(tool_speed_of, spline, grid)
    # Relative shrink of the limits per grid point, grown only where a sample exceeds them.
    shrink = np.full(len(grid), float(margin))
    tool_shrink = np.zeros(len(grid))
    for attempt in range(1, _ATTEMPTS + 1):
        if progress is not None:
            progress("time parametrisation", (attempt - 1) / _ATTEMPTS)
        cap = None
        if tool_speed is not None:
            with np.errstate(divide="ignore"):
                cap = (tool_speed * (1 - tool_shrink) / (1.0 if rho is None else rho)) ** 2
        keep = (1 - shrink)[:, None]
        w, r, xlim = _limit_curves(grid, d1, d2, V * keep, A * keep, cap)
        if not np.all(np.isfinite(xlim)):
            raise InputError("the path does not move any joint somewhere and no tool_speed bounds it")
        x = _passes(np.diff(grid), w, r, xlim)
        traj = _sample(spline, grid, x, rate_hz, names)
        s_samples = np.asarray(traj.info["path_s"])
        tool = None
        if tool_speed is not None:
            tool = (
                np.asarray(traj.info["path_speed"])
                if tool_speed_of is None
                else np.asarray(tool_speed_of(traj.q, traj.qd), dtype=float)
            )
        try:
            check_limits(traj, V, A, qmin=qmin, qmax=qmax)
            if tool is not None and tool_speed is not None:
                _check_tool_speed(traj, tool, tool_speed)
        except LimitError as exc:
            if "position" in str(exc) or attempt == _ATTEMPTS:
                raise
            joint_ratio = np.maximum(np.max(np.abs(traj.qd) / V, axis=1), np.max(np.abs(traj.qdd) / A, axis=1))
            shrink = _shrink_locally(shrink, grid, s_samples, joint_ratio)
            if tool is not None and tool_speed is not None:
                tool_shrink = _shrink_locally(tool_shrink, grid, s_samples, tool / tool_speed)
            continue
        if progress is not None:
            progress("time parametrisation", 1.0)
        info = dict(traj.info)
        if tool is not None:
            info["tool_speed"] = tool
        info.update(
            method="TOPP reachability passes on a uniform grid",
            gridpoints=M,
            margin=float(np.max(shrink)),
            tool_margin=float(np.max(tool_shrink)),
            attempts=attempt,
            vmax=V.tolist(),
            amax=A.tolist(),
            tool_speed_limit=tool_speed,
            peak_velocity=np.max(np.abs(traj.qd), axis=0).tolist(),
            peak_acceleration=np.max(np.abs(traj.qdd), axis=0).tolist(),
        )
        return JointTrajectory(traj.t, traj.q, traj.qd, traj.qdd, names, rate_hz, info)
    raise AssertionError("unreachable")  # the loop returns or raises


def _sample(
    spline: CubicSpline, grid: FloatArray, x: FloatArray, rate_hz: float, names: tuple[str, ...]
) -> JointTrajectory:
    """Integrate s(t) from x = ṡ² (constant s̈ per interval) and sample q, qd, qdd at rate_hz."""
    v = np.sqrt(x)
    ds = np.diff(grid)
    speed_sum = v[:-1] + v[1:]
    if np.any(speed_sum <= 0):
        k = int(np.flatnonzero(speed_sum <= 0)[0])
        raise LimitError(f"the path cannot be traversed: the speed profile is zero on [{grid[k]:g}, {grid[k + 1]:g}]")
    dt = 2.0 * ds / speed_sum
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    T = np.concatenate([[0.0], np.cumsum(dt)])
    duration = float(T[-1])
    if not duration * rate_hz < MAX_SAMPLES:
        raise InputError(
            f"the trajectory lasts {duration:.6g} s: at {rate_hz:g} Hz that is more than "
            f"{MAX_SAMPLES} samples (raise the velocity/acceleration limits or lower rate_hz)"
        )
    steps = max(1, math.ceil(duration * rate_hz - 1e-9))
    t_out = np.arange(steps + 1) / rate_hz
    tau = np.minimum(t_out, duration)
    i = np.clip(np.searchsorted(T, tau, side="right") - 1, 0, len(dt) - 1)
    dtau = tau - T[i]
    s = np.clip(grid[i] + v[i] * dtau + 0.5 * u[i] * dtau**2, grid[i], grid[i + 1])
    sd = np.maximum(v[i] + u[i] * dtau, 0.0)
    sdd = u[i].copy()
    rest = t_out >= duration  # the path ends between two samples: wait there at rest
    rest[-1] = True
    s[rest], sd[rest], sdd[rest] = grid[-1], 0.0, 0.0
    sd[0] = 0.0
    q1 = spline(s, 1)
    qd = q1 * sd[:, None]
    qdd = spline(s, 2) * (sd**2)[:, None] + q1 * sdd[:, None]
    return JointTrajectory(
        t_out, spline(s), qd, qdd, names, rate_hz, {"path_s": s, "path_speed": sd, "duration_continuous": duration}
    )
