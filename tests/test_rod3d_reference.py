"""rod3d against the independent shooting reference (tests/rod3d_shooting.py: body-frame
Kirchhoff equations, Euler parameters, DOP853 at 1e-12, scipy root on the six start costates)
on 24 random non-planar clamped–clamped configurations.

Each configuration is made by the reference: a random start pose, random stiffnesses
(round or anisotropic), random start costates, some with a dead load or a natural curvature;
the end pose is where its shot ends. rod3d solves between the two poses cold. The reference
then solves the same problem by its own root finding, started from rod3d's start reactions
(it converges to the equilibrium nearest them, to 1e-13): energy to 1e-7 relative, shape to
1e-6·L, all four reactions to 1e-6 of their scale. In space one pair of poses often has
several stable equilibria; rod3d's cold start finds the shot's own, or a stable one of lower
energy, on all but a few (checked below). The stability verdict is checked against the
reference's conjugate-point test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import rod3d_shooting as rs
from scipy.spatial.transform import Rotation

from planner import rod3d
from planner.rod3d import Pose3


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


CASES = _cases(24)
FAST = (3, 9, 14)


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


@pytest.mark.parametrize("index", FAST)
def test_random_spatial_configurations_match_the_reference(index: int) -> None:
    _check(CASES[index])


@pytest.mark.slow
def test_all_random_configurations_match_the_reference_and_its_stability() -> None:
    """All 24: the equilibrium; the verdict against the conjugate-point test where the margin
    is clear of its error; and the cold start's choice: the shot's own equilibrium, or a
    stable one of lower energy, on at least 20 (measured: 13 the shot's own, 8 of lower
    energy, 3 stable or not of higher energy)."""
    as_good = same = 0
    verdicts = []
    for case in CASES:
        found, r, shot = _check(case)
        own_energy = case.ref.shoot(case.p0, case.R0, case.a).energy
        same += found
        as_good += found or (r.stable is True and r.elastic_energy < own_energy)
        if r.stability_verdict in ("stable", "unstable"):
            stable = case.ref.stable(case.p0, case.R0, shot.a)
            verdicts.append(stable)
            assert stable == (r.stability_verdict == "stable")
    assert as_good >= 20 and same >= 10
    assert len(verdicts) >= 20 and not all(verdicts)
