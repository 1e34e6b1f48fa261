"""The cold start of the 3D rod: the least-potential stable equilibrium among the equilibria
Newton reaches from a fixed list of starts (the starts themselves: :mod:`planner.rod3d._guess`).

*Fast path.* Newton from the lifted planar equilibrium in the best plane (the *first start*).
Its equilibrium is returned at once when it is verified stable and its elastic energy is
below :data:`FAST_ENERGY` · EI_min/L (2π², a full circular loop of the wire about its weak
axis): on the reference configurations no start ever found a lower equilibrium then
(``docs/rod3d.md``, §4); beyond it (a wire bent or twisted through more than a turn) other
numbers of loops and turns of twist compete.

*Search.* Otherwise Newton (at most :data:`SEARCH_ITERATIONS` iterations) from every start of
:func:`starts`, in this order:

1. the first start's lift turned rigidly about the chord by k·π/4, k = 0 … 7, and for even k
   (the quarter turns) also with one full turn of twist more and one less (16 starts);
2. GNB's equilibria in the best plane turned about the chord by π/4, π/2, 3π/4 (the grippers'
   tangents projected into each), lifted, each with the three twists (9);
3. only if none of those is verified stable: GNB's equilibria in the best plane with one
   more and one fewer planar turn (``winding`` ±1), each with the three twists (6).

Of the equilibria that converge, the verified-stable one of least potential Π = E − ∫ f·r ds
(the elastic energy when there is no load) wins, or, when none is verified stable, the one of
least potential. Potentials within :data:`ENERGY_TIE` (relative) of the least tie — far above
rounding and the Newton tolerance's effect on one equilibrium found from two starts, far below
any difference between two equilibria that are not images of each other — and among tied
*different* shapes (positions more than :data:`SHAPE_TIE` · L apart) a geometric rule
decides (:func:`_preferred`), so that which of two twins is returned does not depend on
rounding; among tied equal shapes the earlier start. If no start converges: the homotopy
from the planar problem P(0) to the real one (:mod:`planner.rod3d._follow`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from planner import verdicts
from planner.errors import ConvergenceError
from planner.rod3d import _guess
from planner.rod3d._follow import follow
from planner.rod3d._model import Rod, slerp
from planner.rod3d._newton import Evaluation, Factor, Problem, newton
from planner.rod3d._pose3 import Pose3
from planner.rod3d._stability import stability_of
from planner.types import FloatArray

#: The fast path's energy bound, in EI_min/L: 2π², a full circular loop.
FAST_ENERGY = 2.0 * math.pi**2
#: Extra full turns of twist of a lift, in order (the first only for odd k of ROTATIONS).
TWISTS = (0, 1, -1)
#: The first start's lift is turned about the chord by 2πk/ROTATIONS, k < ROTATIONS.
ROTATIONS = 8
#: The best plane turned about the chord by these (rad) for GNB's planar equilibrium.
PLANES = (math.pi / 4, math.pi / 2, 3 * math.pi / 4)
#: The extra planar turns (GNB's ``winding``) of the last starts.
WINDINGS = (1, -1)
#: Most Newton iterations of one start of the search (on the reference configurations each
#: least-potential equilibrium is reached from some start in 6–16; the starts that fail
#: cost most of the search).
SEARCH_ITERATIONS = 16
#: Potentials within this (relative to the least) tie.
ENERGY_TIE = 1e-9
#: Tolerance (relative to L) of the tie rule's geometric keys; also: two tied shapes whose
#: positions agree to it are one.
SHAPE_TIE = 1e-6


def planar_elements(segments: int) -> int:
    """GNB elements of a planar start: about PLANAR_ELEMENTS, a multiple of ``segments``."""
    return segments * max(1, round(_guess.PLANAR_ELEMENTS / segments))


@dataclass(frozen=True)
class Candidate:
    """A converged start: its label, solution, factors, potential (nondimensional, EI_z/L),
    and its margin and error (NaN until checked)."""

    label: str
    ev: Evaluation
    factor: Factor | None
    potential: float
    margin: float = math.nan
    error: float = math.nan


def potential(ev: Evaluation, prob: Problem) -> float:
    """Π L/EI_z = E L/EI_z − ∫ f·r ds (nondimensional; Simpson's rule on the samples, the
    trapezoid on an odd last interval)."""
    work = prob.f @ ev.samples[:, 0:3].T
    n = len(work) - 1
    h = 1.0 / n
    even = n - n % 2
    simpson = h / 3.0 * (work[0] + work[even] + 4.0 * work[1:even:2].sum() + 2.0 * work[2:even:2].sum())
    return float(ev.ends[:, 13].sum()) - simpson - (0.5 * h * (work[-2] + work[-1]) if n % 2 else 0.0)


def _lifted(planar: _guess.PlanarStart, rod: Rod, segments: int, turns: int) -> FloatArray:
    """The lift of ``planar`` with its twist plus ``turns`` full turns."""
    return _guess.lift(planar, rod, segments, planar.rolls[0], _guess.twist_between(planar, turns), True, True)


def starts(
    first: _guess.PlanarStart, start: Pose3, end: Pose3, rod: Rod, segments: int, elements: int, fallback: bool
) -> Iterator[tuple[str, FloatArray]]:
    """The search's starts in order (see the module), or with ``fallback`` the windings':
    (label, node states). GNB problems that fail are skipped."""
    planes: list[tuple[str, int, float]] = []  # (label, winding, turn)
    if fallback:
        planes = [(f"winding {w:+d}", w, 0.0) for w in WINDINGS]
    else:
        for k in range(ROTATIONS):
            for turns in TWISTS if k % 2 == 0 else TWISTS[:1]:
                turn = 2.0 * math.pi * k / ROTATIONS
                X = _guess.about_chord(_lifted(first, rod, segments, turns), first.plane, turn)
                yield f"chord {k}/{ROTATIONS} turn, twist {turns:+d}", X
        planes = [(f"plane {p:.4f} rad", 0, p) for p in PLANES]
    for name, winding, turn in planes:
        try:
            planar = _guess.planar_start(start, end, rod, elements, winding, turn)
        except ConvergenceError:
            continue
        for turns in TWISTS:
            yield f"{name}, twist {turns:+d}", _lifted(planar, rod, segments, turns)


def _solved(
    label: str, X: FloatArray, start: Pose3, prob: Problem, tol: float, its: int, polish: bool
) -> tuple[Candidate | None, int]:
    """Newton from the node states X (the start pose put in node 0): the candidate, or None
    if it does not converge, and the iterations."""
    X = X.copy()
    X[0, :3] = 0.0
    X[0, 3:7] = start.quaternion
    try:
        ev, it, factor = newton(X, prob, tol, its, polish=polish)
    except ConvergenceError as exc:
        return None, exc.iterations
    return Candidate(label, ev, factor, potential(ev, prob)), it


def _checked(c: Candidate, prob: Problem, rod: Rod) -> Candidate:
    """``c`` with its stability margin and error."""
    mu, err = stability_of(c.ev.samples, prob, rod)
    return Candidate(c.label, c.ev, c.factor, c.potential, mu, err)


def _keys(ev: Evaluation, plane: _guess.Plane) -> tuple[FloatArray, FloatArray]:
    """The tie rule's keys of a shape: its mean offsets (∫ r ds / L², nondimensional) along the
    best plane's normal and its in-plane axis across the chord, and the offsets (N, 2) of its
    samples along the two."""
    r = ev.samples[:, 0:3]
    off = np.column_stack([r @ plane.normal, r @ plane.ey])
    return np.asarray(np.trapezoid(off, dx=1.0 / (len(off) - 1), axis=0)), off


def _preferred(a: Evaluation, b: Evaluation, plane: _guess.Plane) -> bool:
    """Whether the tied shape ``a`` beats ``b`` (earlier): the larger mean offset along the
    best plane's normal ν wins, then along ey = ν × chord, then the shape that, going from the
    start, is first farther along ν, then along ey (the first sample where they differ);
    tolerance SHAPE_TIE. Measured in the grippers' own frame (chord, ν), so the choice moves
    with a rigid motion or scaling of the whole problem."""
    (ma, oa), (mb, ob) = _keys(a, plane), _keys(b, plane)
    for j in (0, 1):
        if abs(ma[j] - mb[j]) > SHAPE_TIE:
            return bool(ma[j] > mb[j])
    for j in (0, 1):
        differ = np.flatnonzero(np.abs(oa[:, j] - ob[:, j]) > SHAPE_TIE)
        if differ.size:
            return bool(oa[differ[0], j] > ob[differ[0], j])
    return False


def choose(found: list[Candidate], prob: Problem, rod: Rod, plane: _guess.Plane) -> Candidate:
    """The cold start's choice among converged candidates (see the module): the candidates'
    stability is checked in order of potential until the first verified-stable one."""
    order = sorted(range(len(found)), key=lambda i: found[i].potential)
    checked: dict[int, Candidate] = {}
    least: float | None = None
    for i in order:
        c = found[i]
        if least is not None and c.potential > least + ENERGY_TIE * max(abs(least), 1.0):
            break
        checked[i] = _checked(c, prob, rod)
        if least is None and verdicts.is_stable(checked[i].margin, checked[i].error):
            least = c.potential
    pool = [i for i, c in checked.items() if verdicts.is_stable(c.margin, c.error)]
    if not pool:  # none verified stable: the least potential of all
        pool = list(checked)
        least = min(found[i].potential for i in pool)
    assert least is not None
    tied = sorted(i for i in pool if found[i].potential <= least + ENERGY_TIE * max(abs(least), 1.0))
    best = tied[0]
    for i in tied[1:]:
        if _preferred(found[i].ev, found[best].ev, plane):
            best = i
    return checked[best]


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


def _same(a: Candidate, b: Candidate) -> bool:
    """One equilibrium found from two starts: potentials tied and positions within SHAPE_TIE."""
    tied = abs(a.potential - b.potential) <= ENERGY_TIE * max(abs(a.potential), abs(b.potential), 1.0)
    return tied and float(np.abs(a.ev.samples[:, 0:3] - b.ev.samples[:, 0:3]).max()) <= SHAPE_TIE


def search(
    first: _guess.PlanarStart,
    known: Candidate | None,
    start: Pose3,
    end: Pose3,
    rod: Rod,
    prob: Problem,
    tol: float,
    its: int,
    polish: bool,
    fallback: bool = False,
) -> tuple[list[Candidate], int]:
    """The distinct equilibria reached from all :func:`starts` (the first start's already
    ``known``, or None if it did not converge; with ``fallback`` the windings' starts), in
    the order first found, and the iterations of all solves."""
    found: list[Candidate] = []
    total = 0
    elements = planar_elements(prob.segments)
    for index, (label, X) in enumerate(starts(first, start, end, rod, prob.segments, elements, fallback)):
        if index == 0 and not fallback:
            c = known
        else:
            c, it = _solved(label, X, start, prob, tol, min(its, SEARCH_ITERATIONS), polish)
            total += it
        if c is not None and not any(_same(c, d) for d in found):
            found.append(c)
    return found, total


def cold_start(
    start: Pose3, end: Pose3, rod: Rod, segments: int, steps: int, tol: float, its: int, polish: bool
) -> tuple[Evaluation, int, Factor | None, float, float]:
    """The equilibrium of a cold start (see the module and ``docs/rod3d.md``, §4). Returns
    the solution, the iterations of all solves, the factors, the margin and its error."""
    prob = rod.problem(start, end, segments, steps)
    try:
        first: _guess.PlanarStart | None = _guess.planar_start(start, end, rod, planar_elements(segments))
    except ConvergenceError:
        first = None
    total = 0
    if first is not None:
        c, total = _solved("first", _lifted(first, rod, segments, 0), start, prob, tol, its, polish)
        if c is not None:
            c = _checked(c, prob, rod)
            fast = float(c.ev.ends[:, 13].sum()) < FAST_ENERGY * float(rod.stiffness[1:].min()) / rod.EI_ref
            if fast and verdicts.is_stable(c.margin, c.error):
                return c.ev, total, c.factor, c.margin, c.error
        found, more = search(first, c, start, end, rod, prob, tol, its, polish)
        total += more
        best = choose(found, prob, rod, first.plane) if found else None
        if best is None or not verdicts.is_stable(best.margin, best.error):
            windings, more = search(first, None, start, end, rod, prob, tol, its, polish, fallback=True)
            total += more
            found += [w for w in windings if not any(_same(w, d) for d in found)]
            best = choose(found, prob, rod, first.plane) if found else None
        if best is not None:
            return best.ev, total, best.factor, best.margin, best.error
        ev, it, factor = _homotopy(first, start, end, rod, segments, steps, tol, its)
        if polish:
            ev, extra, factor = newton(ev.X, prob, tol, its, factor, polish=True)
            it += extra
        return ev, total + it, factor, *stability_of(ev.samples, prob, rod)
    raise ConvergenceError("rod3d cold start: the planar start did not converge", iterations=total, residual=math.nan)
