"""Planar serial arms: forward and inverse kinematics.

An arm has n revolute joints about z. Joint i turns link i (length ``links[i]``, mm);
the base pose (x_b, y_b, θ_b) places joint 1. The tool frame sits at the offset
``tool`` = (t_x, t_y, t_θ) in the frame of the last link's end (x along the link; default
zero: the tool is the end of the last link). With φ_i = θ_b + q_1 + ... + q_i the tool is

    x = x_b + Σ L_i cos φ_i + t_x cos φ_n - t_y sin φ_n,
    y = y_b + Σ L_i sin φ_i + t_x sin φ_n + t_y cos φ_n,   heading = φ_n + t_θ.

Angles in radians (CCW), lengths in the config's unit (mm).

Inverse kinematics: closed form for 2 joints (position; the heading of the request is
ignored; the forearm reaches the tool point as one effective link) and 3 joints (position
and heading, through the wrist point: the tool minus the offset and the last link, both
along φ_3 = heading - t_θ), each with two elbow branches: ``+1`` (the forearm turns
counter-clockwise from the upper arm; q_2 > 0 without a tool offset) and ``-1``.
For 4 or more joints a damped-least-squares iteration solves position and heading,
warm-started from the previous waypoint so paths stay continuous.

:meth:`PlanarArm.ik_path` solves a whole pose sequence on one branch, unwrapped
continuously (no 2π jumps, no branch switches) and inside the joint limits; a pose that
cannot be reached raises :class:`UnreachableError` (an ``InfeasibleError``) naming the
waypoint index, the pose and the reason: ``"out of reach"``, ``"joint limit"`` or
``"singular"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from planner import ties, validate
from planner.config import ArmSpec
from planner.errors import InfeasibleError, InputError
from planner.geometry import Pose, wrap_angle
from planner.pose import require_pose
from planner.types import FloatArray

TWO_PI = 2.0 * math.pi
#: Distances (rad, joint space) of the two elbow branches from ``q_start`` within this of
#: each other tie, and the tie goes to +1: far above the rounding of the closed-form angles
#: (~1e-13 rad even within 1e-6 of a singularity), so the branch does not depend on the machine.
BRANCH_TIE = 1e-9


class UnreachableError(InfeasibleError):
    """An arm cannot take a requested tool pose.

    ``index`` is the waypoint index (None for a single request), ``pose`` the (x, y, heading)
    asked for, ``reason`` one of ``"out of reach"``, ``"joint limit"``, ``"singular"``,
    ``detail`` the explanation (distances, the joint and its limits).
    """

    def __init__(self, message: str, *, index: int | None, pose: Pose, reason: str):
        where = f"waypoint {index}: " if index is not None else ""
        super().__init__(
            f"{where}pose (x={pose.x:.3f}, y={pose.y:.3f}, heading={math.degrees(pose.heading):.2f} deg) "
            f"is not reachable ({reason}): {message}"
        )
        self.index = index
        self.pose = pose
        self.reason = reason
        self.detail = message


@dataclass(frozen=True)
class PlanarArm:
    """A planar serial arm: ``links`` (mm), ``base`` pose, joint limits ``lower``/``upper`` (rad),
    ``tool`` offset in the frame of the last link's end (mm, rad)."""

    links: tuple[float, ...]
    base: Pose
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    joint_names: tuple[str, ...]
    name: str = "arm"
    tool: Pose = Pose(0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        links = validate.array("links", self.links, ndim=1, positive=True)
        n = len(links)
        if n < 2:
            raise InputError(f"a planar arm needs at least 2 joints, got {n}")
        require_pose("base", self.base)
        require_pose("tool", self.tool)
        lower = validate.array("lower", self.lower, ndim=1)
        upper = validate.array("upper", self.upper, ndim=1)
        for label, arr in (("lower", lower), ("upper", upper), ("joint_names", self.joint_names)):
            if len(arr) != n:
                raise InputError(f"{label} must have {n} entries (one per joint), got {len(arr)}")
        if not all(lo < hi for lo, hi in zip(lower, upper)):
            raise InputError(f"every lower limit must be below its upper limit, got {self.lower} / {self.upper}")

    @classmethod
    def from_spec(cls, spec: ArmSpec) -> PlanarArm:
        """Build from a config :class:`~planner.config.ArmSpec`."""
        return cls(
            links=tuple(spec.links),
            base=spec.base,
            lower=tuple(spec.lower.tolist()),
            upper=tuple(spec.upper.tolist()),
            joint_names=tuple(j.name for j in spec.joints),
            name=spec.name,
            tool=spec.tool,
        )

    @property
    def dof(self) -> int:
        return len(self.links)

    @property
    def reach(self) -> float:
        """Largest possible distance of the tool point from the base: the link lengths plus the
        length of the tool offset."""
        return float(sum(self.links)) + math.hypot(self.tool.x, self.tool.y)

    # ------------------------------------------------------------------ forward
    def joint_points(self, q: ArrayLike) -> FloatArray:
        """Positions of the base and of every link end, shape (..., n + 1, 2)."""
        q = np.asarray(q, dtype=float)
        phi = self.base.heading + np.cumsum(q, axis=-1)
        L = np.asarray(self.links)
        steps = np.stack([L * np.cos(phi), L * np.sin(phi)], axis=-1)
        start = np.broadcast_to(np.array([self.base.x, self.base.y]), steps.shape[:-2] + (1, 2))
        return np.concatenate([start, start + np.cumsum(steps, axis=-2)], axis=-2)

    def fk(self, q: ArrayLike) -> FloatArray:
        """Tool poses (x, y, heading) for configurations ``q`` of shape (..., n); result (..., 3).

        The heading is θ_b + Σ q (not wrapped)."""
        q = validate.array("q", q)
        if q.ndim == 0 or q.shape[-1] != self.dof:
            raise InputError(f"q must have {self.dof} joint values in its last axis, got shape {q.shape}")
        phi = self.base.heading + np.sum(q, axis=-1)
        tip = self.joint_points(q)[..., -1, :] + self._offset(phi)
        return np.concatenate([tip, (phi + self.tool.heading)[..., None]], axis=-1)

    def _offset(self, phi: FloatArray) -> FloatArray:
        """The tool point's offset from the last link's end for last-link angles ``phi``, (..., 2)."""
        c, s = np.cos(phi), np.sin(phi)
        return np.stack([self.tool.x * c - self.tool.y * s, self.tool.x * s + self.tool.y * c], axis=-1)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """d(x, y, heading)/dq, shape (..., 3, n)."""
        q = np.asarray(q, dtype=float)
        pts = self.joint_points(q)
        tip = pts[..., -1:, :] + self._offset(self.base.heading + np.sum(q, axis=-1))[..., None, :]
        r = tip - pts[..., :-1, :]  # joint i to tool
        return np.stack([-r[..., 1], r[..., 0], np.ones_like(r[..., 0])], axis=-2)

    def tool_speed(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Speed of the tool point |J_xy(q) q̇| (mm/s) for positions ``q`` and velocities ``qd``
        (rad, rad/s) of shape (..., n); result (...). Linear in |q̇|: with q̇ = q'(s) ṡ it is
        the tool's distance per unit path parameter times ṡ."""
        J = self.jacobian(q)[..., :2, :]
        v = np.einsum("...ij,...j->...i", J, np.asarray(qd, dtype=float))
        return np.hypot(v[..., 0], v[..., 1])

    # ------------------------------------------------------------------ inverse
    def _to_base(self, xy: FloatArray) -> FloatArray:
        c, s = math.cos(self.base.heading), math.sin(self.base.heading)
        d = xy - np.array([self.base.x, self.base.y])
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)

    def _planar_pair(self) -> tuple[float, float, float]:
        """(L1, L2, α) of the two links the closed form solves: for 3 joints the first two links
        (α = 0); for 2 joints the upper arm and the effective forearm from the elbow to the tool
        point, of length |(L_2 + t_x, t_y)| and turned by α = atan2(t_y, L_2 + t_x) from link 2."""
        L1, L2 = self.links[0], self.links[1]
        if self.dof == 3:
            return L1, L2, 0.0
        return L1, math.hypot(L2 + self.tool.x, self.tool.y), math.atan2(self.tool.y, L2 + self.tool.x)

    def _two_link(self, target: FloatArray, branch: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Closed-form (q1, q2) reaching ``target`` (N, 2, base frame) and the law-of-cosines c2."""
        L1, L2, alpha = self._planar_pair()
        r2 = np.sum(target**2, axis=-1)
        c2 = (r2 - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
        q2 = branch * np.arccos(np.clip(c2, -1.0, 1.0))
        q1 = np.arctan2(target[..., 1], target[..., 0]) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
        return q1, q2 - alpha, c2

    def _closed_form(self, poses: FloatArray, branch: int) -> tuple[FloatArray, FloatArray]:
        """Joint angles (N, n) on ``branch`` (angles wrapped to (-π, π]) and c2 per pose."""
        if self.dof == 3:
            phi3 = poses[:, 2] - self.tool.heading
            last = np.column_stack([np.cos(phi3), np.sin(phi3)])
            wrist = poses[:, :2] - self._offset(phi3) - self.links[2] * last
        else:
            wrist = poses[:, :2]
        q1, q2, c2 = self._two_link(self._to_base(wrist), branch)
        cols = [q1, q2]
        if self.dof == 3:
            cols.append(phi3 - self.base.heading - q1 - q2)
        return wrap_angle(np.column_stack(cols)), c2

    def _reach_problem(self, poses: FloatArray, c2: FloatArray, singular_tol: float) -> tuple[int, str, str] | None:
        """First waypoint out of reach or singular, as (index, reason, message), or None."""
        L1, L2, _ = self._planar_pair()
        rmin, rmax = abs(L1 - L2), L1 + L2
        r = np.sqrt(np.maximum(L1 * L1 + L2 * L2 + 2 * L1 * L2 * c2, 0.0))
        what = "wrist point (tool minus the tool offset and the last link)" if self.dof == 3 else "tool point"
        out = (r > rmax) | (r < rmin)
        near = (r > rmax - singular_tol) | (r < rmin + singular_tol) | ((rmin == 0.0) & (r < singular_tol))
        bad = np.flatnonzero(out | near)
        if bad.size == 0:
            return None
        i = int(bad[0])
        if out[i]:
            return (
                i,
                "out of reach",
                (f"the {what} is {r[i]:.3f} from the shoulder; reachable distances are {rmin:.3f} to {rmax:.3f}"),
            )
        return (
            i,
            "singular",
            (
                f"the {what} is {r[i]:.3f} from the shoulder, at the edge of the reachable "
                f"annulus [{rmin:.3f}, {rmax:.3f}] (arm stretched or folded)"
            ),
        )

    def _limit_violation(self, q: FloatArray) -> tuple[int, int] | None:
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        bad = (q < lo - 1e-12) | (q > hi + 1e-12)
        rows = np.flatnonzero(bad.any(axis=1))
        if rows.size == 0:
            return None
        i = int(rows[0])
        return i, int(np.flatnonzero(bad[i])[0])

    def _shift_into_limits(self, q: FloatArray, ref: FloatArray | None) -> FloatArray:
        """Shift each column of a continuous path by a multiple of 2π so its first value is inside
        the limits (nearest to ``ref`` when given, else nearest to the middle of the range)."""
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        target = 0.5 * (lo + hi) if ref is None else ref
        k = np.round((target - q[0]) / TWO_PI)
        for j in range(self.dof):
            inside = [c for c in (k[j], k[j] + 1, k[j] - 1) if lo[j] <= q[0, j] + TWO_PI * c <= hi[j]]
            if inside:
                k[j] = inside[0]
        return q + TWO_PI * k

    def _fmt_limit(self, j: int, value: float) -> str:
        return (
            f"joint '{self.joint_names[j]}' would be {math.degrees(value):.2f} deg, outside its limits "
            f"[{math.degrees(self.lower[j]):.2f}, {math.degrees(self.upper[j]):.2f}] deg"
        )

    def ik_path(
        self,
        poses: ArrayLike,
        *,
        q_start: ArrayLike | None = None,
        branch: int | None = None,
        singular_tol: float | None = None,
    ) -> FloatArray:
        """Joint configurations (N, n) reaching the tool poses (N, 3) continuously.

        For 2 and 3 joints the whole path is solved on one elbow branch (``branch`` = +1 or -1;
        by default the branch nearest ``q_start`` — distances within ``BRANCH_TIE`` tie and +1
        wins — or +1 first, then the other if the first leaves the joint limits), unwrapped
        without 2π jumps. For more joints, damped least squares from ``q_start`` (default: the
        middle of the joint ranges), each waypoint warm-started from the previous one, and
        accepted when its residual ‖(Δx, Δy, reach · Δheading)‖ is at most 1e-7 × reach (at a
        singular stretch it converges only linearly, so it may stop near that bound).
        ``singular_tol`` (default 1e-6 × reach): a wrist point closer than this to the edge of
        the reachable annulus counts as singular.
        Raises :class:`UnreachableError` naming the first waypoint that fails.
        """
        P = validate.array("poses", poses)
        if P.ndim != 2 or P.shape[1] != 3 or len(P) == 0:
            raise InputError(f"poses must be an (N, 3) array of (x, y, heading), got shape {P.shape}")
        if branch is not None and (isinstance(branch, bool) or branch not in (1, -1)):
            raise InputError(f"branch must be +1, -1 or None, got {branch!r}")
        ref = None if q_start is None else validate.array("q_start", q_start, shape=(self.dof,))
        tol = (
            1e-6 * self.reach
            if singular_tol is None
            else validate.number("singular_tol", singular_tol, positive=True, kind="length")
        )
        if self.dof > 3:
            return self._dls_path(P, ref)
        return self._closed_form_path(P, ref, branch, tol)

    def ik(self, pose: Pose, *, branch: int | None = None, q_start: ArrayLike | None = None) -> FloatArray:
        """One configuration (n,) reaching ``pose``; see :meth:`ik_path`."""
        require_pose("pose", pose)
        return self.ik_path(np.array([[pose.x, pose.y, pose.heading]]), q_start=q_start, branch=branch)[0]

    def _closed_form_path(self, P: FloatArray, ref: FloatArray | None, branch: int | None, tol: float) -> FloatArray:
        failures: list[tuple[int, str, str, int]] = []
        solutions: dict[int, FloatArray] = {}
        for b in (1, -1):
            q, c2 = self._closed_form(P, b)
            if b == 1:
                problem = self._reach_problem(P, c2, tol)
                if problem is not None:
                    i, reason, msg = problem
                    raise UnreachableError(msg, index=i, pose=Pose(*P[i]), reason=reason)
            solutions[b] = self._shift_into_limits(np.unwrap(q, axis=0), ref)
        if branch is not None:
            order = [branch]
        elif ref is not None:
            distance = [float(np.linalg.norm(wrap_angle(solutions[b][0] - ref))) for b in (1, -1)]
            order = [(1, -1)[i] for i in ties.rank(distance, BRANCH_TIE)]
        else:
            order = [1, -1]
        for b in order:
            q = solutions[b]
            viol = self._limit_violation(q)
            if viol is None:
                return q
            i, j = viol
            failures.append((i, self._fmt_limit(j, q[i, j]), "elbow-up (+1)" if b == 1 else "elbow-down (-1)", b))
        i, msg, name, _ = max(failures, key=lambda f: f[0])
        others = "; ".join(f"on the {n} branch already at waypoint {k}: {m}" for k, m, n, _ in failures if n != name)
        full = f"on the {name} branch {msg}" + (f" (and {others})" if others else "")
        raise UnreachableError(full, index=i, pose=Pose(*P[i]), reason="joint limit")

    def _dls_path(self, P: FloatArray, ref: FloatArray | None) -> FloatArray:
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        q = np.clip(0.5 * (lo + hi) if ref is None else ref, lo, hi)
        out = np.empty((len(P), self.dof))
        scale = self.reach  # weights a heading error (rad) like a position error of `reach` mm
        W = np.diag([1.0, 1.0, scale])
        for i, target in enumerate(P):
            q, residual = self._dls(q, target, W, lo, hi)
            if residual > 1e-7 * self.reach:
                pose = Pose(*target)
                dist = math.hypot(target[0] - self.base.x, target[1] - self.base.y)
                if dist > self.reach:
                    raise UnreachableError(
                        f"the tool point is {dist:.3f} from the base; the arm reaches {self.reach:.3f}",
                        index=i,
                        pose=pose,
                        reason="out of reach",
                    )
                jac = W @ self.jacobian(q)
                sv = np.linalg.svd(jac, compute_uv=False)
                at_limit = np.flatnonzero((q <= lo + 1e-9) | (q >= hi - 1e-9))
                if at_limit.size:
                    j = int(at_limit[0])
                    raise UnreachableError(
                        f"damped least squares stopped {residual:.3g} away with joint "
                        f"'{self.joint_names[j]}' at its limit {math.degrees(q[j]):.2f} deg",
                        index=i,
                        pose=pose,
                        reason="joint limit",
                    )
                raise UnreachableError(
                    f"damped least squares stopped {residual:.3g} away; smallest singular value "
                    f"of the Jacobian {sv[-1]:.3g}",
                    index=i,
                    pose=pose,
                    reason="singular",
                )
            out[i] = q
        return out

    def _dls(
        self, q: FloatArray, target: FloatArray, W: FloatArray, lo: FloatArray, hi: FloatArray, iterations: int = 200
    ) -> tuple[FloatArray, float]:
        damping = 1e-3 * self.reach
        residual = math.inf
        for _ in range(iterations):
            pose = self.fk(q)
            err = np.array([target[0] - pose[0], target[1] - pose[1], wrap_angle(target[2] - pose[2])])
            residual = float(np.linalg.norm(W @ err))
            if residual <= 1e-9 * self.reach:
                break
            J = W @ self.jacobian(q)
            dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(3), W @ err)
            q = np.clip(q + dq, lo, hi)
        return q, residual
