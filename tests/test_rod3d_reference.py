"""rod3d against the independent shooting reference (tests/rod3d_shooting.py: body-frame
Kirchhoff equations, Euler parameters, DOP853 at 1e-12, scipy root on the six start costates)
on 40 random non-planar clamped–clamped configurations.

Each configuration is made by the reference: a random start pose, random stiffnesses
(round or anisotropic), random start costates, some with a dead load or a natural curvature;
the end pose is where its shot ends. rod3d solves between the two poses cold. The reference
then solves the same problem by its own root finding, started from rod3d's start reactions
(it converges to the equilibrium nearest them, to 1e-13): energy to 1e-7 relative, shape to
1e-6·L, all four reactions to 1e-6 of their scale. The stability verdict is checked against
the reference's conjugate-point test.

In space one pair of poses often has several stable equilibria; the cold start must return
the one of least potential (``docs/rod3d.md``, §4). The reference's equilibria of each
configuration: the shot's own, the root from rod3d's cold reactions, and the roots from the
reactions of every other equilibrium rod3d's search reaches whose potential is within 1 % of
the cold one's (each re-solved and its energy and stability measured by the reference alone).
No stable one of them may have a lower potential than the cold result (1e-7 relative).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import rod3d_shooting as rs
from scipy.spatial.transform import Rotation

from planner import rod3d
from planner.rod3d import Pose3, _cold, _guess
from planner.rod3d._model import rod_of


@dataclass(frozen=True)
class Case:
    ref: rs.Rod
    p0: np.ndarray
    R0: np.ndarray
    a: np.ndarray
    p1: np.ndarray
    R1: np.ndarray


def _cases(count: int, seed: int = 20261217) -> list[Case]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        L = float(rng.uniform(50.0, 200.0))
        EI = float(rng.uniform(100.0, 2000.0))
        K = EI * np.array([rng.uniform(0.3, 1.5), 1.0 if i % 3 == 0 else rng.uniform(0.4, 3.0), 1.0])
        gravity = rng.normal(size=3) * 2.0 * EI / L**3 if i % 4 == 1 else np.zeros(3)
        u0 = rng.normal(size=3) * 1.5 / L if i % 5 == 2 else np.zeros(3)
        ref = rs.Rod(L, K, gravity, u0)
        p0 = rng.normal(size=3) * 50.0
        R0 = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
        a = np.concatenate([rng.normal(size=3) * 2.0, rng.normal(size=3) * 5.0])
        end = ref.shoot(p0, R0, a)
        out.append(Case(ref, p0, R0, a, end.positions[-1], end.rotations[-1]))
    return out


CASES = _cases(40)
FAST = (3, 9, 14)
#: Configurations where the first lift does not converge and the search finds the shot's own
#: equilibrium (before the search: a stable one of 4.7 and 1.4 times its energy).
SEARCHED = (4, 10)


def _solve(case: Case) -> rod3d.Rod3DResult:
    ref = case.ref
    return rod3d.solve(
        Pose3(case.p0, case.R0),
        Pose3(case.p1, case.R1),
        ref.length,
        EI_y=ref.stiffness[1],
        EI_z=ref.stiffness[2],
        GJ=ref.stiffness[0],
        gravity=ref.gravity,
        natural_curvature=ref.u0,
    )


def _costates(case: Case, r: rod3d.Rod3DResult) -> np.ndarray:
    """rod3d's start reactions as the reference's costates (start frame, nondimensional)."""
    L, EI = case.ref.length, case.ref.stiffness[2]
    return np.concatenate([case.R0.T @ -r.start_moment * L / EI, case.R0.T @ -r.start_force * L**2 / EI])


def _check(case: Case) -> tuple[bool, rod3d.Rod3DResult, rs.Shot]:
    """rod3d's cold equilibrium against the reference's root from its reactions; whether it
    is the shot's own equilibrium, the result and the reference solution."""
    r = _solve(case)
    ref = case.ref
    L = ref.length
    shot = ref.solve(case.p0, case.R0, case.p1, case.R1, _costates(case, r))
    at = ref.shoot(case.p0, case.R0, shot.a, r.s / L)
    assert r.elastic_energy == pytest.approx(shot.energy, rel=1e-7)
    assert np.abs(r.positions - at.positions).max() <= 1e-6 * L
    assert np.abs(r.rotations - at.rotations).max() <= 1e-6
    force = max(np.abs(at.force).max(), shot.energy / L)
    moment = max(np.abs(at.moment).max(), shot.energy)
    assert np.abs(r.start_force + at.force[0]).max() <= 1e-6 * force
    assert np.abs(r.end_force - at.force[-1]).max() <= 1e-6 * force
    assert np.abs(r.start_moment + at.moment[0]).max() <= 1e-6 * moment
    assert np.abs(r.end_moment - at.moment[-1]).max() <= 1e-6 * moment
    same = bool(np.abs(shot.a - case.a).max() <= 1e-6 * max(1.0, np.abs(case.a).max()))
    return same, r, shot


def _potential(ref: rs.Rod, shot: rs.Shot) -> float:
    """E − ∫ f·r ds of a shot sampled at 201 points (Simpson's rule)."""
    work = shot.positions @ ref.gravity
    h = ref.length / (len(work) - 1)
    return shot.energy - h / 3.0 * (work[0] + work[-1] + 4.0 * work[1:-1:2].sum() + 2.0 * work[2:-1:2].sum())


def _own(case: Case) -> rs.Shot:
    return case.ref.shoot(case.p0, case.R0, case.a, np.linspace(0.0, 1.0, 201))


@pytest.mark.parametrize("index", FAST)
def test_random_spatial_configurations_match_the_reference(index: int) -> None:
    _check(CASES[index])


@pytest.mark.parametrize("index", SEARCHED)
def test_the_cold_start_finds_the_least_energy_equilibrium_where_the_first_lift_fails(index: int) -> None:
    case = CASES[index]
    _, r, shot = _check(case)
    own = _own(case)
    assert r.stable is True
    assert r.elastic_energy <= own.energy * (1.0 + 1e-7)
    assert case.ref.stable(case.p0, case.R0, shot.a)


def _search(case: Case) -> tuple[list[_cold.Candidate], float]:
    """The distinct equilibria rod3d's cold search reaches, and the scale EI_z/L of their
    (nondimensional) potentials."""
    ref = case.ref
    rod = rod_of(ref.length, ref.stiffness[1], ref.stiffness[2], ref.stiffness[0], ref.gravity, ref.u0)
    start, end = Pose3(case.p0, case.R0), Pose3(case.p1, case.R1)
    prob = rod.problem(start, end, rod3d.DEFAULT_SEGMENTS, rod3d.DEFAULT_STEPS)
    first = _guess.planar_start(start, end, rod, _cold.planar_elements(prob.segments))
    found, _ = _cold.search(first, None, start, end, rod, prob, 1e-9, 60, False)
    return found, rod.EI_ref / rod.length


@pytest.mark.slow
def test_all_random_configurations_match_the_reference_and_its_stability() -> None:
    """All 40: the equilibrium and the verdict against the conjugate-point test where the
    margin is clear of its error; the cold result is stable and of least potential among the
    reference's equilibria (see the module; measured: the shot's own on 28, one of lower
    potential on 12)."""
    verdicts = []
    same = 0
    for index, case in enumerate(CASES):
        found, r, shot = _check(case)
        same += found
        ref = case.ref
        L = ref.length
        cold = _potential(ref, shot)
        assert r.stable is True, index
        assert ref.stable(case.p0, case.R0, shot.a), index
        pool = [_own(case)]
        candidates, scale = _search(case)
        # rod3d's potentials take the start as the origin of r (the reference's the world's)
        work = (r.positions - case.p0) @ ref.gravity
        h = L / (len(work) - 1)
        mine = r.elastic_energy - h / 3.0 * (work[0] + work[-1] + 4.0 * work[1:-1:2].sum() + 2.0 * work[2:-1:2].sum())
        for c in candidates:
            if c.potential * scale <= mine + 0.01 * abs(mine) and abs(c.potential * scale - mine) > 1e-6 * abs(mine):
                costates = np.concatenate([case.R0.T @ c.ev.X[0, 10:13], case.R0.T @ c.ev.X[0, 7:10]])
                pool.append(ref.solve(case.p0, case.R0, case.p1, case.R1, costates))
        for other in pool:
            lower = _potential(ref, other) < cold - 1e-7 * abs(cold)
            assert not (lower and ref.stable(case.p0, case.R0, other.a)), index
        if r.stability_verdict in ("stable", "unstable"):
            stable = ref.stable(case.p0, case.R0, shot.a)
            verdicts.append(stable)
            assert stable == (r.stability_verdict == "stable")
    assert same >= 20
    assert len(verdicts) >= 30
