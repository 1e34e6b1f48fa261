"""GNB on symmetric gripper configurations: which twin it returns, on every machine and in
every frame.

A configuration symmetric under a half turn about the chord's midpoint, or a mirror in the
chord or its perpendicular bisector, has twin equilibria of equal energy. ``gnb.solve``
states a geometric rule for the one it returns (``docs/gnb.md``, "Twins"): larger signed
area to the left of the chord, then the midpoint farther towards the end; and a heading
straight back along the chord counts as +π from it. Checked here:

* covariance: the solve of a rotated, translated and scaled configuration is the rotated,
  translated and scaled solve (hypothesis) — the twin moves with the configuration instead
  of being picked by rounding in each frame (before the rule, the half-turn case picked
  either twin, the buckled wire either side and the turning-back wire either turning,
  depending on the frame);
* the chosen shape is the rule's twin of the independent shooting reference
  (tests/rod_shooting.py, its twins re-shot by tests/twin_reference.py);
* the same tie rule for the IK elbow branch and the order of the wire job's costate detours.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import rod_shooting as rs
import twin_reference
from hypothesis import given
from hypothesis import strategies as st

from planner import gnb, ties
from planner.geometry import Pose, wrap_angle
from planner.gnb import _twins as gnb_twins
from planner.jobs.wire._plan import _attempt_order
from planner.motion.kinematics import PlanarArm

# name, start, end, length / distance, winding, solve options
BASES = [
    (
        "half turn: the same heading at both ends",
        Pose.from_degrees(0, 0, 60),
        Pose.from_degrees(150, 150, 60),
        1.4,
        0,
        {},
    ),
    ("chord mirror: buckled between grippers facing each other", Pose(0, 0, 0), Pose(100, 0, 0), 1.3, 0, {}),
    ("chord mirror, pinned end", Pose(0, 0, 0), Pose(100, 0, 0), 1.3, 0, {"end_condition": "pinned"}),
    ("the wire turns back: end heading opposite to the chord", Pose(0, 0, 0), Pose(100, 0, math.pi), 1.6, 0, {}),
    ("both headings opposite to the chord", Pose(0, 0, math.pi), Pose(100, 0, math.pi), 2.0, 0, {}),
    (
        "bisector mirror: a loop between mirror-image headings",
        Pose(0, 0, math.pi / 2),
        Pose(100, 0, -math.pi / 2),
        2.0,
        1,
        {},
    ),
]
IDS = [b[0].split(":")[0] for b in BASES]


def _similar(p: Pose, turn: float, shift: tuple[float, float], scale: float) -> Pose:
    c, s = math.cos(turn), math.sin(turn)
    return Pose(scale * (c * p.x - s * p.y) + shift[0], scale * (s * p.x + c * p.y) + shift[1], p.heading + turn)


@functools.cache
def _base_solve(i: int) -> gnb.GNBResult:
    _, s, e, ratio, winding, options = BASES[i]
    return gnb.solve(s, e, ratio * s.distance_to(e), winding=winding, **options)


@given(
    i=st.integers(0, len(BASES) - 1),
    turn=st.floats(-math.pi, math.pi),
    shift=st.tuples(st.floats(-1000, 1000), st.floats(-1000, 1000)),
    log_scale=st.floats(-2.0, 2.0),
)
def test_the_chosen_twin_moves_with_the_configuration(i, turn, shift, log_scale) -> None:
    _, s, e, ratio, winding, options = BASES[i]
    k = 10.0**log_scale
    w0 = _base_solve(i)
    w1 = gnb.solve(_similar(s, turn, shift, k), _similar(e, turn, shift, k), k * w0.length, winding=winding, **options)
    c, sn = math.cos(turn), math.sin(turn)
    moved = np.column_stack([k * (c * w0.x - sn * w0.y) + shift[0], k * (sn * w0.x + c * w0.y) + shift[1]])
    x, y, heading, _ = w1.at(k * w0.s)
    # the twins are 0.1–0.5 L apart; the same equilibrium in two frames agrees to rounding
    assert np.max(np.hypot(x - moved[:, 0], y - moved[:, 1])) < 1e-6 * k * w0.length
    assert heading[-1] - heading[0] == pytest.approx(w0.heading[-1] - w0.heading[0], abs=1e-9)
    assert w1.bending_energy * k == pytest.approx(w0.bending_energy, rel=1e-7)


def _expected_turning(s: Pose, e: Pose, winding: int) -> float:
    """The stated default turning, computed here: chord-relative headings in (−π, π], one
    that points straight back along the chord counting as +π."""
    chord = math.atan2(e.y - s.y, e.x - s.x)

    def rel(a: float) -> float:
        r = math.remainder(a - chord, 2 * math.pi)
        return math.pi if abs(abs(r) - math.pi) < 1e-9 else r

    return rel(e.heading) - rel(s.heading) + 2 * math.pi * winding


@pytest.mark.slow
@pytest.mark.parametrize("i", range(len(BASES)), ids=IDS)
@pytest.mark.parametrize("turn", [0.0, 2.0])
def test_the_chosen_twin_is_the_rules_twin_of_the_shooting_reference(i, turn) -> None:
    _, s0, e0, ratio, winding, options = BASES[i]
    s, e = _similar(s0, turn, (30.0, -70.0), 1.7), _similar(e0, turn, (30.0, -70.0), 1.7)
    L = ratio * s.distance_to(e)
    pinned = options.get("end_condition") == "pinned"
    th_end = s.heading + _expected_turning(s, e, winding)
    ends = (s.x, s.y, s.heading), (e.x, e.y, e.heading)
    # a pinned end's heading is free: its guess is tilted off the straight wire (a saddle of
    # the discrete elastica the guess starts from), towards either twin — the rule decides
    found = rs.solve_clamped(*ends, L, end_theta=th_end + (0.5 if pinned else 0.0), pinned=pinned)
    candidates = twin_reference.twins(found, *ends, L, th_end, pinned=pinned)
    assert len(candidates) >= (1 if i >= 3 else 2)  # the symmetric cases do have twins
    ref = twin_reference.by_rule(candidates, L)
    w = gnb.solve(s, e, L, winding=winding, **options)
    if not pinned:
        assert w.heading[-1] == pytest.approx(th_end, abs=1e-9)
    assert w.bending_energy == pytest.approx(ref.quality, rel=1e-7)
    x, y, _, _ = w.at(ref.s)
    assert np.max(np.hypot(x - ref.x, y - ref.y)) < 1e-6 * L


@pytest.mark.parametrize("kind", ["half turn", "chord mirror", "bisector mirror"])
def test_the_twins_keys_follow_from_the_shapes(kind) -> None:
    """The rule compares a shape with its twins through key maps (area and midpoint flip or
    not); they agree with the keys measured on the mapped samples, for any sampled shape."""
    s, e = Pose(10.0, -5.0, 0.7), Pose(80.0, 40.0, -0.2)
    w = gnb.solve(s, e, 150.0)  # no symmetry: a generic shape
    points = np.column_stack([w.x, w.y])
    t = np.array([e.x - s.x, e.y - s.y]) / s.distance_to(e)
    keys = gnb_twins._area_along(w.x, w.y, s.x, s.y, *t)
    image = gnb_twins._image_points(points, s, e, kind)
    mapped = gnb_twins._area_along(image[:, 0], image[:, 1], s.x, s.y, *t)
    sign_area, sign_along, _, _ = gnb_twins._KEY_MAPS[kind]
    assert abs(keys[0]) > 1.0 and abs(keys[1]) > 0.01  # both keys are informative here
    assert mapped == pytest.approx((sign_area * keys[0], sign_along * keys[1]), rel=1e-12, abs=1e-9)


def test_a_rotated_turning_back_wire_turns_left() -> None:
    """End heading opposite to the chord in a frame where rounding puts it 4e-16 past π from
    the chord (wrapped: −π): the default turning is still +π (it was −π before the rule)."""
    s, e = Pose(0.0, 0.0, 0.9), Pose(100 * math.cos(0.9), 100 * math.sin(0.9), 0.9 + math.pi)
    chord = math.atan2(e.y - s.y, e.x - s.x)
    assert wrap_angle(e.heading - chord) < 0  # rounded to the −π side
    w = gnb.solve(s, e, 160.0)
    assert w.heading[-1] - w.heading[0] == pytest.approx(math.pi, abs=1e-9)


# --------------------------------------------------------------------------- the tie rule itself
LEVELS = [1.0, 1.5, 2.0, 7.0]


@given(
    st.lists(st.integers(0, len(LEVELS) - 1), min_size=1, max_size=8),
    st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8),
)
def test_rank_does_not_depend_on_rounding(levels, noise) -> None:
    """Costs on a few well-separated levels, each perturbed by rounding-sized noise (1e-13
    relative): the order is that of the exact values, ties in the candidates' order."""
    cost = [LEVELS[a] * (1 + 1e-13 * noise[j]) for j, a in enumerate(levels)]
    assert ties.rank(cost, 1e-9) == sorted(range(len(levels)), key=lambda j: (levels[j], j))


def test_rank_orders_by_cost_beyond_the_tolerance() -> None:
    assert ties.rank([3.0, 1.0 + 1e-7, 1.0, 1.0 + 2e-6], 1e-6) == [1, 2, 3, 0]
    assert ties.rank([2.0, math.nan, 1.0, math.inf], 0.0) == [2, 0, 1, 3]


def test_the_ik_branch_at_equal_distance_is_elbow_up() -> None:
    """``q_start`` midway between the two elbow branches, nudged by 1e-12 rad to either side:
    +1 both times (before, the nudge — i.e. rounding — decided)."""
    arm = PlanarArm(
        links=(100.0, 80.0), base=Pose(0, 0, 0), lower=(-3.0, -3.0), upper=(3.0, 3.0), joint_names=("a", "b")
    )
    pose = Pose(120.0, 30.0, 0.0)
    up, down = arm.ik(pose, branch=1), arm.ik(pose, branch=-1)
    middle, toward_down = 0.5 * (up + down), (down - up) / np.linalg.norm(down - up)
    for nudge in (-1e-12, 1e-12):
        np.testing.assert_allclose(arm.ik(pose, q_start=middle + nudge * toward_down), up, atol=1e-12)
    np.testing.assert_allclose(arm.ik(pose, q_start=middle + 0.1 * toward_down), down, atol=1e-12)


def test_detours_of_equal_gripper_motion_go_in_the_seeded_order() -> None:
    """Via paths whose motions differ by rounding keep their order; the straight path first;
    a real difference still orders by motion."""
    via = [True, True, False, True]
    motion = [250.0 * (1 + 1e-13), 250.0, 900.0, 120.0]
    assert _attempt_order(via, motion) == [2, 3, 0, 1]
    assert _attempt_order([True, True], [250.0 * (1 + 1e-6), 250.0]) == [1, 0]
