"""The cold start of the 3D rod: which lift of a planar equilibrium Newton starts from, and
the homotopy when none converges (the lifts and the planar problem: :mod:`planner.rod3d._guess`).

Newton (:mod:`planner.rod3d._newton`) starts from the lifted planar GNB equilibrium; the
result is kept if it is verified stable. Otherwise every lift of :data:`_guess.CANDIDATES`
is tried — the planar equilibria with one more or one fewer turn (GNB's ``winding``), the
twist plus or minus a full turn — and of those that converge the verified-stable one of
least energy wins (energies within 1e-9 relative tie and the earlier candidate wins:
:func:`planner.ties.rank`), or, if none is stable, the one of least energy. In space a pair
of poses often holds several stable equilibria; this rule picks one deterministically, not
necessarily the least energy one of all (``docs/rod3d.md``, §4). If no lift converges, the
homotopy from the planar problem P(0) to the real one (:mod:`planner.rod3d._follow`).
"""

from __future__ import annotations

import math

import numpy as np

from planner import ties, verdicts
from planner.errors import ConvergenceError
from planner.rod3d import _guess
from planner.rod3d._follow import follow
from planner.rod3d._model import Rod, slerp
from planner.rod3d._newton import Evaluation, Factor, Problem, newton
from planner.rod3d._pose3 import Pose3
from planner.rod3d._stability import stability_of
from planner.types import FloatArray


def planar_elements(segments: int) -> int:
    """GNB elements of a planar start: about PLANAR_ELEMENTS, a multiple of ``segments``."""
    return segments * max(1, round(_guess.PLANAR_ELEMENTS / segments))


def _homotopy(
    planar: _guess.PlanarStart, start: Pose3, end: Pose3, rod: Rod, segments: int, steps: int, tol: float, its: int
) -> tuple[Evaluation, int, Factor | None]:
    """The homotopy from the planar problem P(0) (:mod:`planner.rod3d._guess`) to the real one."""
    roll = planar.rolls[0] if rod.isotropic else 0.0
    A0, B0 = planar.frames(roll)
    f_plane = rod.gravity - (rod.gravity @ planar.plane.normal) * planar.plane.normal
    flat = Rod(rod.length, rod.stiffness, f_plane, np.zeros(3))
    X0 = _guess.lift(planar, flat, segments, roll, 0.0, False, False)
    X0[0, 3:7] = A0.quaternion
    ev, it0, factor = newton(X0, flat.problem(A0, B0, segments, steps), tol, its)
    qa0, qa1, qb0, qb1 = A0.quaternion, start.quaternion, B0.quaternion, end.quaternion

    def family(t: float) -> tuple[FloatArray, Problem]:
        rod_t = Rod(rod.length, rod.stiffness, f_plane + t * (rod.gravity - f_plane), t * rod.u0)
        end_t = Pose3.from_quaternion(end.position, slerp(qb0, qb1, t))
        return slerp(qa0, qa1, t), rod_t.problem(start, end_t, segments, steps)

    ev, it1, factor = follow(ev, family, tol, its, factor)
    return ev, it0 + it1, factor


def cold_start(
    start: Pose3, end: Pose3, rod: Rod, segments: int, steps: int, tol: float, its: int, polish: bool
) -> tuple[Evaluation, int, Factor | None, float, float]:
    """The equilibrium of a cold start (see ``docs/rod3d.md``): Newton from the lifted planar
    equilibrium, kept if it is verified stable; otherwise from each lift of
    :data:`_guess.CANDIDATES` (other planar windings, the twist ± a turn), of which the least
    energy verified-stable one wins (energies within 1e-9 relative tie, the earlier candidate
    wins), else the least energy one; if none converges, the homotopy from the planar
    problem. Returns the solution, the iterations of all solves, the factors, the margin and
    its error."""
    elements = planar_elements(segments)
    prob = rod.problem(start, end, segments, steps)
    planars: dict[int, _guess.PlanarStart | None] = {}
    found: list[tuple[Evaluation, Factor | None, float, float]] = []
    total = 0
    for index, (winding, turns) in enumerate(_guess.CANDIDATES):
        if winding not in planars:
            try:
                planars[winding] = _guess.planar_start(start, end, rod, elements, winding)
            except ConvergenceError:
                planars[winding] = None
        planar = planars[winding]
        if planar is None:
            continue
        X = _guess.lift(planar, rod, segments, planar.rolls[0], _guess.twist_between(planar, turns), True, True)
        X[0, 3:7] = start.quaternion
        try:
            ev, it, factor = newton(X, prob, tol, its, polish=polish)
        except ConvergenceError as exc:
            total += exc.iterations
            continue
        total += it
        mu, err = stability_of(ev.samples, prob, rod)
        if index == 0 and verdicts.is_stable(mu, err):
            return ev, total, factor, mu, err
        found.append((ev, factor, mu, err))
    if found:
        energies = [float(ev.ends[:, 13].sum()) for ev, *_ in found]
        tie = 1e-9 * max(energies)
        stable = [i for i, (_, _, mu, err) in enumerate(found) if verdicts.is_stable(mu, err)]
        pool = stable or list(range(len(found)))
        best = pool[ties.rank([energies[i] for i in pool], tie)[0]]
        ev, factor, mu, err = found[best]
        return ev, total, factor, mu, err
    planar = planars.get(0)
    if planar is None:
        raise ConvergenceError(
            "rod3d cold start: the planar start did not converge", iterations=total, residual=math.nan
        )
    ev, it, factor = _homotopy(planar, start, end, rod, segments, steps, tol, its)
    if polish:
        ev, extra, factor = newton(ev.X, prob, tol, its, factor, polish=True)
        it += extra
    return ev, total + it, factor, *stability_of(ev.samples, prob, rod)
