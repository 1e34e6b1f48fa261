"""One linear CBS step (planner.cbs._tmm) against the seed's full transfer-matrix system.

The reference below is written straight from seed 000, "Short introduction to CBS": four
unknowns Z = (W, theta, M, Q) at the start of *every* section (imaginary points included,
nothing eliminated), the end state from the field matrix (7), and one point-transfer
relation per border - real points (8)-(10) and (12) (W = 0, Q jumps by the unknown support
force), imaginary points continuity up to Q with theta jumping by -psi - plus the end
conditions, or the periodic border for a closed polygon. With springs (approximation
mode) condition (12) becomes the support force -k (W + d) in the jump of Q (11). It is
solved densely with numpy. planner.cbs._tmm eliminates the imaginary points (eqs. 13-16)
and solves a banded system for the real points only; both must agree to rounding.

Signs (README, Conventions): normals are the CCW-rotated tangents, psi is the CCW angle from one
section to the next, theta = dW/ds, so a clamped end heading h gives theta = h - (chord
direction) at that end.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.cbs._tmm import EndSpec, Polygon, linear_step


def field_matrix(s: float) -> np.ndarray:
    """Seed eq. (7)."""
    return np.array([[1, s, s * s / 2, s**3 / 6], [0, 1, s, s * s / 2], [0, 0, 1, s], [0, 0, 0, 1]], float)


def dense_reference(xy, real, closed, ends=None, stiffness=None, offset=None):
    """Z at the start of every section, and at the end of the last one, by one dense solve."""
    P = len(xy)
    seg = (np.roll(xy, -1, axis=0) - xy) if closed else np.diff(xy, axis=0)
    nsec = len(seg)
    length = np.hypot(seg[:, 0], seg[:, 1])
    t = (seg[:, 0] + 1j * seg[:, 1]) / length
    direction = np.angle(t)
    ridx = np.flatnonzero(real)
    k = np.full(len(ridx), np.inf) if stiffness is None else np.asarray(stiffness, float)
    d = np.zeros(len(ridx)) if offset is None else np.asarray(offset, float)
    k_at = dict(zip(ridx, k))
    d_at = dict(zip(ridx, d))
    n_unk = 4 * nsec
    A, b = [], []

    def row(entries, rhs):
        r = np.zeros(n_unk)
        for col, val in entries:
            r[col] += val
        A.append(r)
        b.append(rhs)

    def end_of(m):
        """Coefficients of Z_{m,1} = p(l_m) Z_{m,0}: a list of 4 rows of (col, val)."""
        p = field_matrix(length[m])
        return [[(4 * m + j, p[i, j]) for j in range(4)] for i in range(4)]

    borders = range(P) if closed else range(1, P - 1)
    for v in borders:
        prev, nxt = (v - 1) % nsec, v
        psi = float(np.angle(t[nxt] / t[prev]))
        z1 = end_of(prev)
        neg = lambda entries: [(c, -x) for c, x in entries]  # noqa: E731
        row([(4 * nxt + 0, 1.0)] + neg(z1[0]), 0.0)  # (8) W continuous
        row([(4 * nxt + 1, 1.0)] + neg(z1[1]), -psi)  # (9) theta jumps by -psi
        row([(4 * nxt + 2, 1.0)] + neg(z1[2]), 0.0)  # (10) M continuous
        if not real[v]:
            row([(4 * nxt + 3, 1.0)] + neg(z1[3]), 0.0)  # Q continuous
        elif np.isinf(k_at[v]):
            row([(4 * nxt + 0, 1.0)], 0.0)  # (12) W = 0
        else:  # (11), P = -k (W + d)
            row([(4 * nxt + 3, 1.0), (4 * nxt + 0, k_at[v])] + neg(z1[3]), -k_at[v] * d_at[v])
    if not closed:
        zl = end_of(nsec - 1)
        for side, cond, heading in (("start", ends.start, ends.start_heading), ("end", ends.end, ends.end_heading)):
            z = [[(i, 1.0)] for i in range(4)] if side == "start" else zl
            v = 0 if side == "start" else P - 1
            sign = 1.0 if side == "start" else -1.0  # Q outside the beam is 0
            if np.isinf(k_at[v]):
                row(z[0], 0.0)  # W = 0
            else:
                # support force -k (W + d) = jump of Q into / out of the beam
                row([(c, sign * x) for c, x in z[3]] + [(c, k_at[v] * x) for c, x in z[0]], -k_at[v] * d_at[v])
            m = 0 if side == "start" else nsec - 1
            if cond == "clamped":
                alpha = float(np.angle(np.exp(1j * (heading - direction[m]))))
                row(z[1], alpha)
            elif cond == "natural":
                row(z[2], 0.0)
            else:
                row(z[3], 0.0)
    sol = np.linalg.solve(np.array(A), np.array(b)).reshape(nsec, 4)
    last = field_matrix(length[-1]) @ sol[-1]
    return sol, last


def random_polygon(rng, n_real, per_span, closed, turn=0.35):
    """A wavy polygon; every (per_span + 1)-th vertex (irregular counts) is real."""
    counts = rng.integers(0, per_span + 1, n_real if closed else n_real - 1)
    P = int(counts.sum()) + (n_real if closed else n_real)
    heading = np.cumsum(rng.uniform(-turn, turn, P)) + rng.uniform(-np.pi, np.pi)
    steps = rng.uniform(2.0, 9.0, P)[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    xy = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])[:P]
    real = np.zeros(P, bool)
    real[np.concatenate(([0], np.cumsum(counts + 1)))[:n_real]] = True
    if not closed:
        real[-1] = True
    return xy, real


def compare(step, sol, last, closed):
    nsec = len(sol)
    assert np.allclose(step.W[:nsec], sol[:, 0], atol=1e-9)
    assert np.allclose(step.theta_out[:nsec], sol[:, 1], atol=1e-10)
    assert np.allclose(step.M[:nsec], sol[:, 2], atol=1e-10)
    assert np.allclose(step.Q, sol[:, 3], atol=1e-10)
    assert np.allclose(step.theta_start, sol[:, 1], atol=1e-10)
    if not closed:
        assert step.W[-1] == pytest.approx(last[0], abs=1e-9)
        assert step.theta_end[-1] == pytest.approx(last[1], abs=1e-10)
        assert step.M[-1] == pytest.approx(last[2], abs=1e-10)


CONDITIONS = [("clamped", "clamped"), ("natural", "clamped"), ("clamped", "zero_shear"), ("natural", "natural")]


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("conds", CONDITIONS)
def test_open_polygon_matches_full_system(seed, conds):
    rng = np.random.default_rng(seed)
    xy, real = random_polygon(rng, n_real=5, per_span=4, closed=False)
    ends = EndSpec(*conds, start_heading=rng.uniform(-3, 3), end_heading=rng.uniform(-3, 3))
    sol, last = dense_reference(xy, real, False, ends)
    step = linear_step(Polygon(xy, real, False), ends, np.full(real.sum(), np.inf), np.zeros(real.sum()))
    compare(step, sol, last, closed=False)
    assert np.allclose(step.W[real], 0.0, atol=1e-12)
    if conds[0] == "natural":
        assert step.M[0] == pytest.approx(0.0, abs=1e-12)
    if conds[1] == "zero_shear":
        assert step.Q[-1] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_closed_polygon_matches_full_periodic_system(seed):
    rng = np.random.default_rng(10 + seed)
    t = np.sort(rng.uniform(0, 2 * np.pi, 23))
    xy = np.column_stack([40 * np.cos(t), 25 * np.sin(t)]) + rng.normal(0, 0.3, (23, 2))
    real = np.zeros(23, bool)
    real[[0, 4, 5, 11, 17]] = True
    sol, last = dense_reference(xy, real, True)
    step = linear_step(Polygon(xy, real, True), None, np.full(5, np.inf), np.zeros(5))
    compare(step, sol, last, closed=True)


@pytest.mark.parametrize("closed", [False, True])
def test_springs_match_full_system(closed):
    rng = np.random.default_rng(4)
    if closed:
        t = np.linspace(0, 2 * np.pi, 19)[:-1]
        xy = np.column_stack([30 * np.cos(t), 30 * np.sin(t)]) + rng.normal(0, 0.5, (18, 2))
        real = np.zeros(18, bool)
        real[::3] = True
        ends = None
    else:
        xy, real = random_polygon(rng, n_real=6, per_span=3, closed=False)
        ends = EndSpec("clamped", "natural", start_heading=0.4, end_heading=None)
    n = int(real.sum())
    k = rng.uniform(0.01, 2.0, n)
    k[1] = np.inf  # a mix of fixed and elastic supports
    d = rng.normal(0, 0.2, n)
    d[1] = 0.0
    sol, last = dense_reference(xy, real, closed, ends, k, d)
    step = linear_step(Polygon(xy, real, closed), ends, k, d)
    compare(step, sol, last, closed=closed)
    assert abs(step.W[np.flatnonzero(real)[1]]) < 1e-12
    assert np.max(np.abs(step.W[real])) > 1e-3  # the elastic supports do move


def test_stiff_springs_tend_to_interpolation():
    rng = np.random.default_rng(5)
    xy, real = random_polygon(rng, n_real=5, per_span=3, closed=False)
    ends = EndSpec("clamped", "clamped", start_heading=0.2, end_heading=-0.3)
    n = int(real.sum())
    fixed = linear_step(Polygon(xy, real, False), ends, np.full(n, np.inf), np.zeros(n))
    errs = []
    for k in (1e2, 1e4, 1e6):
        soft = linear_step(Polygon(xy, real, False), ends, np.full(n, k), np.zeros(n))
        errs.append(np.max(np.abs(soft.W - fixed.W)))
    assert errs[0] > 0 and errs[2] < 1e-5 * max(1.0, np.max(np.abs(fixed.W)))
    assert errs[1] < 0.02 * errs[0] and errs[2] < 0.02 * errs[1]  # ~1/k
