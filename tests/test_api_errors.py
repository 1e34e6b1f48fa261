"""Every public entry point of the Python API refuses bad values with the project's errors.

Each case below names one argument of one entry point and the kind of value it takes;
hypothesis draws bad values of that kind (NaN, ±inf, None, strings, bools, numbers too
large for the computation, zero, negative, empty, one point, identical points, ...) and
the call must raise a :class:`planner.errors.WireplanError` — never a bare ``ValueError``,
``TypeError``, ``OverflowError``, ``ZeroDivisionError`` or ``IndexError``. The same
calls with good values must still work.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner import cbs, gnb
from planner.curves import bezier, bspline, fairness, hermite, rational, spline, synthesis
from planner.errors import WireplanError
from planner.geometry import Curve, Pose, curve_from_parametric
from planner.jobs.wire import _target as wire_target
from planner.motion import path, timing
from planner.motion.kinematics import PlanarArm
from planner.validate import MAX_MAGNITUDE

S, E = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)
PTS = [[0.0, 0.0], [50.0, 30.0], [100.0, 0.0]]
RING = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
BZ = bezier.Bezier(PTS)
ARC = BZ.to_curve(41)
TARGET = cbs.solve(
    [(0.0, 0.0), (60.0, 40.0), (150.0, 0.0)], start_heading=math.radians(60), end_heading=math.radians(-70)
)
ARM = PlanarArm(
    links=(100.0, 80.0, 30.0),
    base=Pose(0.0, 0.0, 0.0),
    lower=(-3.0,) * 3,
    upper=(3.0,) * 3,
    joint_names=("a", "b", "c"),
)
PARAM = synthesis.polar_parametrisation(np.radians([0.0, 45.0, 90.0]), "xy")
WAY = np.array([[0.0, 0.0], [0.5, 0.2], [1.0, 0.3]])

text = st.text(max_size=5) | st.sampled_from(["240", "1e308", "nan", ""])
kinds = st.sampled_from([None, b"1", object(), 1j, {"x": 1}])
nan_inf = st.sampled_from([math.nan, math.inf, -math.inf, np.float64("nan")])
huge = st.floats(min_value=MAX_MAGNITUDE, exclude_min=True, allow_infinity=False) | st.sampled_from(
    [1e200, -1e308, 10**400, np.float64(1e300)]
)
#: Bad for a number or an array of numbers.
NOT_NUMBERS = nan_inf | huge | text | kinds | st.booleans()
#: Bad for a number: also a list.
NOT_A_NUMBER = NOT_NUMBERS | st.just([1.0])
#: Bad for a quantity that must be positive (length, stiffness, tolerance, ...).
NOT_POSITIVE = (
    NOT_A_NUMBER
    | st.floats(max_value=0.0, allow_nan=False, allow_infinity=False)
    | st.sampled_from([0, -1, 1e-300, 5e-324])
)
#: Bad for an integer option (element count, iterations, samples).
NOT_A_COUNT = st.sampled_from([2.5, "4", None, True, math.nan, 10**12, -3, 0, 1]) | st.floats(allow_nan=True) | text
#: Bad for a pose argument.
NOT_A_POSE = st.sampled_from([None, "0,0,0", (0.0, 0.0, 0.0), [0.0, 0.0, 0.0], 1.0, np.zeros(3)])
#: Bad for an (N, 2) point array with N >= 2 (for closed contours N >= 3 is asked too).
NOT_POINTS = st.sampled_from(
    [
        [],
        [[0.0, 0.0]],
        [[1.0, 2.0], [1.0, 2.0]],
        [[3.0, 3.0]] * 4,
        [[0.0, 0.0], [math.nan, 1.0]],
        [[0.0, 0.0], [math.inf, 0.0]],
        [[0.0, 0.0], [1e308, 1e308]],
        [[0.0, 0.0], [1e200, 0.0]],
        "abc",
        None,
        [["0", "0"], ["1", "1"]],
        [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]],
        [[True, False], [False, True]],
        5.0,
        [[0.0, 0.0], [1.0]],
        [Pose(0, 0), (1.0, 1.0)],
    ]
) | st.lists(st.tuples(nan_inf | huge | text | kinds, st.floats(-10, 10)), min_size=2, max_size=4)
#: Bad for a 2-vector (gravity, a centre).
NOT_A_VECTOR = st.sampled_from([[math.nan, 0.0], "ab", [1.0, 2.0, 3.0], [1e300, 0.0], [[1.0, 2.0]], True])
#: Bad for a curve argument.
NOT_A_CURVE = st.sampled_from([None, "curve", [[0.0, 0.0], [1.0, 1.0]], 3.0, S])
#: Bad for a name among choices.
NOT_A_CHOICE = st.sampled_from(["glued", "", None, 3, ["clamped"]])


def optional(bad: st.SearchStrategy[Any], *valid: Any) -> st.SearchStrategy[Any]:
    """``bad`` without None (an optional argument's default) and the other ``valid`` values."""
    return bad.filter(lambda v: v is not None and not any(v is w or (type(v) is type(w) and v == w) for w in valid))


# (entry point and argument, call with the bad value, kind of bad value, a good value)
Case = tuple[str, Callable[[Any], object], Any, Any]
CASES: list[Case] = [
    # geometry
    ("Pose.x", lambda v: Pose(v, 0.0, 0.0), NOT_A_NUMBER, 1.0),
    ("Pose.heading", lambda v: Pose(0.0, 0.0, v), NOT_A_NUMBER, 1.0),
    ("Pose.from_degrees", lambda v: Pose.from_degrees(0.0, v, 90.0), NOT_A_NUMBER, 2.0),
    (
        "Curve.x",
        lambda v: Curve(s=[0.0, 1.0], x=v, y=[0.0, 0.0], heading=[0.0, 0.0], curvature=[0.0, 0.0]),
        st.sampled_from(["ab", None, [["a"], ["b"]], [0.0], [True, False]]),
        [0.0, 1.0],
    ),
    ("Curve.resample(step)", lambda v: ARC.resample(step=v), NOT_POSITIVE, 1.0),
    ("Curve.resample(samples)", lambda v: ARC.resample(v), NOT_A_COUNT, 11),
    ("Curve.at", lambda v: ARC.at(v), NOT_NUMBERS, 1.0),
    ("curve_from_parametric(samples)", lambda v: curve_from_parametric(BZ, v), NOT_A_COUNT, 11),
    # gnb
    ("gnb.solve(start)", lambda v: gnb.solve(v, E, 240.0), NOT_A_POSE, S),
    ("gnb.solve(end)", lambda v: gnb.solve(S, v, 240.0), NOT_A_POSE, E),
    ("gnb.solve(length)", lambda v: gnb.solve(S, E, v), NOT_POSITIVE, 240.0),
    ("gnb.solve(EI)", lambda v: gnb.solve(S, E, 240.0, v), NOT_POSITIVE, 2.0),
    ("gnb.solve(EF)", lambda v: gnb.solve(S, E, 240.0, EF=v), optional(NOT_POSITIVE), 1e6),
    ("gnb.solve(gravity)", lambda v: gnb.solve(S, E, 240.0, gravity=v), NOT_A_VECTOR, (0.0, -1e-4)),
    ("gnb.solve(pressure)", lambda v: gnb.solve(S, E, 240.0, pressure=v), NOT_A_NUMBER, 0.0),
    ("gnb.solve(elements)", lambda v: gnb.solve(S, E, 240.0, elements=v), optional(NOT_A_COUNT | st.just(10**5)), 32),
    (
        "gnb.solve(winding)",
        lambda v: gnb.solve(S, E, 240.0, winding=v),
        st.sampled_from([0.5, "1", None, 10**6, math.nan]),
        0,
    ),
    ("gnb.solve(radius)", lambda v: gnb.solve(S, E, 240.0, radius=v, yield_strain=0.01), NOT_POSITIVE, 0.5),
    ("gnb.solve(yield_strain)", lambda v: gnb.solve(S, E, 240.0, radius=0.5, yield_strain=v), NOT_POSITIVE, 0.01),
    ("gnb.solve(tol)", lambda v: gnb.solve(S, E, 240.0, tol=v), NOT_POSITIVE | st.just(2.0), 1e-10),
    ("gnb.solve(max_iterations)", lambda v: gnb.solve(S, E, 240.0, max_iterations=v), NOT_A_COUNT, 60),
    (
        "gnb.solve(samples_per_element)",
        lambda v: gnb.solve(S, E, 240.0, samples_per_element=v),
        optional(NOT_A_COUNT, 1),
        2,
    ),
    ("gnb.solve(end_condition)", lambda v: gnb.solve(S, E, 240.0, end_condition=v), NOT_A_CHOICE, "pinned"),
    ("gnb.solve(stability)", lambda v: gnb.solve(S, E, 240.0, stability=v), st.sampled_from(["no", 0, None]), False),
    ("gnb.solve(guess)", lambda v: gnb.solve(S, E, 240.0, guess=v), st.sampled_from(["arc", 3.0, [1.0]]), ARC),
    (
        "gnb.solve(accuracy)",
        lambda v: gnb.solve(S, E, 240.0, accuracy=v),
        optional(NOT_POSITIVE | st.sampled_from([1.0, 1e-13, 1e-300])),
        1e-6,
    ),
    (
        "gnb.sweep(lengths)",
        lambda v: gnb.sweep(S, E, v),
        st.sampled_from(
            [
                "240",
                240.0,
                None,
                [],
                [240.0, math.nan],
                [240.0, -1.0],
                [[240.0]],
                [1e200],
                np.full(gnb.MAX_SWEEP_LENGTHS + 1, 240.0),
            ]
        ),
        [240.0, 250.0],
    ),
    ("gnb.sweep(progress)", lambda v: gnb.sweep(S, E, [240.0], progress=v), st.sampled_from(["yes", 1]), False),
    # cbs
    ("cbs.solve(points)", lambda v: cbs.solve(v), NOT_POINTS, PTS),
    (
        "cbs.solve(closed points)",
        lambda v: cbs.solve(v, closed=True),
        NOT_POINTS | st.just([[0.0, 0.0], [1.0, 0.0]]) | st.just(RING + RING[:1]),
        RING,
    ),
    ("cbs.solve(start_heading)", lambda v: cbs.solve(PTS, start_heading=v), optional(NOT_A_NUMBER), 0.5),
    (
        "cbs.solve(stiffness)",
        lambda v: cbs.solve(PTS, stiffness=v),
        st.sampled_from([0.0, -1.0, math.nan, "k", [1.0, 2.0], [1.0, math.nan, 1.0]]),
        [math.inf, 1.0, math.inf],
    ),
    ("cbs.solve(theta_max)", lambda v: cbs.solve(PTS, theta_max=v), NOT_POSITIVE | st.just(2.0), 0.1),
    ("cbs.solve(tol)", lambda v: cbs.solve(PTS, tol=v), optional(NOT_POSITIVE), 1e-3),
    (
        "cbs.solve(max_iter)",
        lambda v: cbs.solve(PTS, max_iter=v),
        st.sampled_from([2.5, "4", None, -1, 10**9, math.nan]),
        200,
    ),
    (
        "cbs.solve(max_points)",
        lambda v: cbs.solve(PTS, max_points=v),
        st.sampled_from([2.5, "4", -1, 10**12, math.nan]),
        50_000,
    ),
    ("cbs.solve(finish)", lambda v: cbs.solve(PTS, finish=v), NOT_A_CHOICE, "cbs"),
    ("cbs.solve(closed)", lambda v: cbs.solve(RING, closed=v), st.sampled_from(["yes", 1, None]), True),
    # curve families
    ("Bezier(control_points)", lambda v: bezier.Bezier(v), NOT_POINTS, PTS),
    ("Bezier.evaluate(t)", lambda v: BZ.evaluate(v), NOT_NUMBERS | st.just(1.5), 0.5),
    ("Bezier.derivative(order)", lambda v: BZ.derivative(0.5, v), st.sampled_from([-1, 1.5, "1", None]), 2),
    ("Bezier.subdivide(t)", lambda v: BZ.subdivide(v), NOT_A_NUMBER | st.just(1.0), 0.3),
    ("bezier.cubic_between(start)", lambda v: bezier.cubic_between(v, E, 50.0, 50.0), NOT_A_POSE, S),
    ("bezier.cubic_between(d1)", lambda v: bezier.cubic_between(S, E, v, 50.0), NOT_POSITIVE, 50.0),
    ("HermiteSpline(points)", lambda v: hermite.HermiteSpline(v, [[1.0, 0.0]] * 3), NOT_POINTS, PTS),
    ("HermiteSpline(tangents)", lambda v: hermite.HermiteSpline(PTS, v), NOT_POINTS, [[1.0, 0.0]] * 3),
    ("hermite.between(end)", lambda v: hermite.between(S, v, 1.0, 1.0), NOT_A_POSE, E),
    ("hermite.between(speed1)", lambda v: hermite.between(S, E, v, 1.0), NOT_POSITIVE, 100.0),
    ("spline.cubic_spline(points)", lambda v: spline.cubic_spline(v), NOT_POINTS, PTS),
    (
        "spline.cubic_spline(start_derivative)",
        lambda v: spline.cubic_spline(PTS, start_derivative=v),
        NOT_A_VECTOR,
        (1.0, 0.0),
    ),
    ("spline.through(points)", lambda v: spline.through(v), NOT_POINTS, PTS),
    ("spline.through(end_heading)", lambda v: spline.through(PTS, end_heading=v), optional(NOT_A_NUMBER), -0.5),
    (
        "BSpline(control_points)",
        lambda v: bspline.BSpline(v, order=2),
        NOT_POINTS.filter(lambda p: p != [[1.0, 2.0], [1.0, 2.0]] and p != [[3.0, 3.0]] * 4),
        PTS,
    ),
    ("BSpline(order)", lambda v: bspline.BSpline(PTS, order=v), st.sampled_from([1, 9, 2.5, "3", None]), 3),
    (
        "BSpline(knots)",
        lambda v: bspline.BSpline(PTS, order=2, knots=v),
        st.sampled_from([[0, 0, 1, math.nan, 2], "knots", [0, 0, 2, 1, 2], [0, 0, 0, 0, 0]]),
        [0, 0, 1, 2, 2],
    ),
    (
        "NURBS(weights)",
        lambda v: bspline.NURBS(PTS, v, order=3),
        st.sampled_from([[1, 0, 1], [1, -1, 1], [1, math.nan, 1], "w", [1, 1], None]),
        [1.0, 2.0, 1.0],
    ),
    (
        "RationalBezier(weights)",
        lambda v: rational.RationalBezier(PTS, v),
        st.sampled_from([[1, 0, 1], [1, math.inf, 1], "w", None]),
        [1.0, 0.5, 1.0],
    ),
    (
        "rational.circular_arc(center)",
        lambda v: rational.circular_arc(v, 1.0, 0.0, 1.0),
        NOT_A_VECTOR | st.none(),
        (0.0, 0.0),
    ),
    ("rational.circular_arc(radius)", lambda v: rational.circular_arc((0.0, 0.0), v, 0.0, 1.0), NOT_POSITIVE, 2.0),
    (
        "rational.circular_arc(sweep)",
        lambda v: rational.circular_arc((0.0, 0.0), 1.0, 0.0, v),
        NOT_A_NUMBER | st.sampled_from([0.0, math.pi, 4.0]),
        1.0,
    ),
    # fairness
    ("fairness.bending_energy", lambda v: fairness.bending_energy(v), NOT_A_CURVE, ARC),
    ("fairness.curvature_variation", lambda v: fairness.curvature_variation(v), NOT_A_CURVE, ARC),
    ("fairness.curve_length", lambda v: fairness.curve_length(v), NOT_A_CURVE, ARC),
    ("fairness.reduced_quality(reference)", lambda v: fairness.reduced_quality(ARC, v), NOT_POSITIVE, 0.5),
    ("fairness.arc_reference(start)", lambda v: fairness.arc_reference(v, E), NOT_A_POSE, S),
    ("fairness.arc_reference(tol)", lambda v: fairness.arc_reference(S, E, tol=v), NOT_POSITIVE, 1e-6),
    (
        "fairness.stiffness_functional(alpha)",
        lambda v: fairness.stiffness_functional(BZ, v, 0.5),
        NOT_A_NUMBER | st.floats(max_value=-1e-9),
        0.5,
    ),
    ("fairness.compare(curves)", lambda v: fairness.compare(v), st.sampled_from([None, 3.0, [BZ], ["c"]]), [ARC]),
    ("fairness.compare(reference)", lambda v: fairness.compare([ARC], reference=v), optional(NOT_POSITIVE), 0.5),
    # synthesis (seed 001)
    (
        "synthesis.polar_parametrisation(angles)",
        lambda v: synthesis.polar_parametrisation(v, "xy"),
        st.sampled_from([[math.nan], "a", None, [0.0], [2.0]]),
        np.radians([0.0, 45.0, 90.0]),
    ),
    (
        "synthesis.polar_parametrisation(center)",
        lambda v: synthesis.polar_parametrisation([0.0, 0.8], "xy", v),
        NOT_A_VECTOR,
        (1.0, 2.0),
    ),
    ("synthesis.ellipse_radii(a)", lambda v: synthesis.ellipse_radii([0.0, 1.0], v, 1.0), NOT_POSITIVE, 2.0),
    (
        "synthesis.synthesize(target)",
        lambda v: synthesis.synthesize(PARAM, v, [1.0, 1.0, 1.0]),
        st.sampled_from([[math.nan], "k", None, [1.0, 2.0], [1e300]]),
        [1.0, 1.1, 1.0],
    ),
    (
        "synthesis.synthesize(z0)",
        lambda v: synthesis.synthesize(PARAM, 1.0, v),
        st.sampled_from([[math.nan] * 3, "z", None, [1.0], [1e300] * 3]),
        [1.0, 1.0, 1.0],
    ),
    ("synthesis.synthesize(tol)", lambda v: synthesis.synthesize(PARAM, 1.0, [1.0] * 3, tol=v), NOT_POSITIVE, 1e-6),
    (
        "synthesis.synthesize(max_iterations)",
        lambda v: synthesis.synthesize(PARAM, 1.0, [1.0] * 3, max_iterations=v),
        NOT_A_COUNT,
        30,
    ),
    (
        "synthesis.synthesize(samples)",
        lambda v: synthesis.synthesize(PARAM, 1.0, [1.0] * 3, samples=v),
        NOT_A_COUNT | st.just(10**8),
        101,
    ),
    (
        "synthesis.spline_curve(x)",
        lambda v: synthesis.spline_curve(v, [0.0, 1.0, 0.0, -1.0]),
        st.sampled_from([[1.0, 0.0, -1.0, math.nan], "x", None, [1.0]]),
        [1.0, 0.0, -1.0, 0.0],
    ),
    (
        "synthesis.curvature_sensitivity(y)",
        lambda v: synthesis.curvature_sensitivity([1.0, 0.0, -1.0, 0.0], v),
        st.sampled_from([[0.0, 1.0, 0.0, math.inf], "y", None, [0.0, 1.0]]),
        [0.0, 1.0, 0.0, -1.0],
    ),
    (
        "synthesis.parameter_sensitivity(z)",
        lambda v: synthesis.parameter_sensitivity(v, PARAM.v, PARAM.w),
        st.sampled_from([[math.nan] * 3, "z", None, [1.0]]),
        [1.0, 1.0, 1.0],
    ),
    # target-shape fit
    ("wire_target.fit_target(target)", lambda v: wire_target.fit_target(v, 240.0), NOT_A_CURVE, TARGET),
    (
        "wire_target.fit_target(length)",
        lambda v: wire_target.fit_target(TARGET, v),
        optional(NOT_POSITIVE) | st.sampled_from([50.0, 150.0]),
        None,
    ),
    ("wire_target.fit_target(EI)", lambda v: wire_target.fit_target(TARGET, 240.0, EI=v), NOT_POSITIVE, None),
    ("wire_target.fit_target(samples)", lambda v: wire_target.fit_target(TARGET, samples=v), NOT_A_COUNT, None),
    # kinematics
    (
        "PlanarArm(links)",
        lambda v: PlanarArm(links=v, base=Pose(0, 0), lower=(-1.0,) * 3, upper=(1.0,) * 3, joint_names=("a", "b", "c")),
        st.sampled_from([(1.0, 0.0, 1.0), (1.0, math.nan, 1.0), "abc", None, (1.0,), (1e300, 1.0, 1.0)]),
        (1.0, 1.0, 1.0),
    ),
    (
        "PlanarArm(base)",
        lambda v: PlanarArm(links=(1.0, 1.0), base=v, lower=(-1.0,) * 2, upper=(1.0,) * 2, joint_names=("a", "b")),
        NOT_A_POSE,
        Pose(0, 0),
    ),
    ("PlanarArm.ik(pose)", lambda v: ARM.ik(v), NOT_A_POSE, Pose(120.0, 50.0, 0.3)),
    (
        "PlanarArm.ik_path(poses)",
        lambda v: ARM.ik_path(v),
        st.sampled_from([[], [[0.0, 0.0]], [[math.nan, 0.0, 0.0]], "p", None, [[1e300, 0.0, 0.0]]]),
        [[120.0, 50.0, 0.3]],
    ),
    (
        "PlanarArm.ik_path(q_start)",
        lambda v: ARM.ik_path([[120.0, 50.0, 0.3]], q_start=v),
        st.sampled_from([[0.0], "q", [math.nan] * 3]),
        [0.0, 0.5, 0.0],
    ),
    (
        "PlanarArm.ik_path(singular_tol)",
        lambda v: ARM.ik_path([[120.0, 50.0, 0.3]], singular_tol=v),
        optional(NOT_POSITIVE),
        1e-6,
    ),
    ("PlanarArm.fk(q)", lambda v: ARM.fk(v), st.sampled_from([[0.0], "q", None, [[math.nan] * 3]]), [0.1, 0.2, 0.3]),
    # timing
    (
        "timing.parametrize(waypoints)",
        lambda v: timing.parametrize(v, 1.0, 1.0),
        st.sampled_from(
            [
                [],
                [[0.0]],
                [[0.0, 0.0], [0.0, 0.0]],
                [[0.0, math.nan], [1.0, 1.0]],
                "w",
                None,
                [[0.0, 0.0], [1e300, 0.0]],
            ]
        ),
        WAY,
    ),
    ("timing.parametrize(vmax)", lambda v: timing.parametrize(WAY, v, 1.0), NOT_POSITIVE, 2.0),
    ("timing.parametrize(amax)", lambda v: timing.parametrize(WAY, 1.0, v), NOT_POSITIVE, [1.0, 2.0]),
    ("timing.parametrize(rate_hz)", lambda v: timing.parametrize(WAY, 1.0, 1.0, v), NOT_POSITIVE, 50.0),
    (
        "timing.parametrize(path_s)",
        lambda v: timing.parametrize(WAY, 1.0, 1.0, path_s=v),
        st.sampled_from([[0.0, 1.0, 1.0], [0.0, math.nan, 2.0], "s", [0.0, 1.0]]),
        [0.0, 1.0, 2.0],
    ),
    (
        "timing.parametrize(tool_speed)",
        lambda v: timing.parametrize(WAY, 1.0, 1.0, path_s=[0.0, 1.0, 2.0], tool_speed=v),
        optional(NOT_POSITIVE),
        0.5,
    ),
    (
        "timing.parametrize(gridpoints)",
        lambda v: timing.parametrize(WAY, 1.0, 1.0, gridpoints=v),
        optional(NOT_A_COUNT),
        200,
    ),
    (
        "timing.parametrize(joint_names)",
        lambda v: timing.parametrize(WAY, 1.0, 1.0, joint_names=v),
        st.sampled_from([["a"], "ab", 3, [1, 2]]),
        ["a", "b"],
    ),
    (
        "timing.parametrize(margin)",
        lambda v: timing.parametrize(WAY, 1.0, 1.0, margin=v),
        NOT_A_NUMBER | st.sampled_from([-0.1, 0.9]),
        0.01,
    ),
    # path discretisation
    ("path.discretize(curve)", lambda v: path.discretize(v, 0.1), NOT_A_CURVE, ARC),
    (
        "path.discretize(max_chord_error)",
        lambda v: path.discretize(ARC, v),
        NOT_POSITIVE | st.sampled_from([1e-12, 1e-9]),
        0.1,
    ),
    (
        "path.discretize(max_step)",
        lambda v: path.discretize(ARC, 0.1, max_step=v),
        optional(NOT_POSITIVE | st.just(1e-4)),
        5.0,
    ),
]
SLOW = {
    "wire_target.fit_target(target)",
    "wire_target.fit_target(length)",
    "wire_target.fit_target(EI)",
    "wire_target.fit_target(samples)",
}


def _expect_project_error(call: Callable[[Any], object], value: Any) -> None:
    try:
        call(value)
    except WireplanError:
        return
    except Exception as exc:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{type(exc).__name__} (not a WireplanError) for {value!r}: {exc}")
    pytest.fail(f"{value!r} was accepted")


@pytest.mark.parametrize("name, call, bad, good", CASES, ids=[c[0] for c in CASES])
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_bad_values_raise_the_projects_errors(
    name: str, call: Callable[[Any], object], bad: Any, good: Any, data: st.DataObject
) -> None:
    value = data.draw(bad, label=name)
    _expect_project_error(call, value)


@pytest.mark.parametrize(
    "name, call, bad, good", [c for c in CASES if c[0] not in SLOW], ids=[c[0] for c in CASES if c[0] not in SLOW]
)
def test_good_values_still_work(name: str, call: Callable[[Any], object], bad: Any, good: Any) -> None:
    call(good)


def test_good_values_still_work_for_the_target_fit() -> None:
    fit = wire_target.fit_target(TARGET, 240.0, EI=2.0, samples=41)
    assert fit.length == 240.0 and fit.shape.length == pytest.approx(240.0)


def test_the_errors_are_also_the_builtin_kinds() -> None:
    """Code that caught ValueError (bad value) or TypeError (wrong kind) keeps working."""
    with pytest.raises(ValueError):
        gnb.solve(S, E, math.nan)
    with pytest.raises(TypeError):
        gnb.solve(S, E, None)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        gnb.solve(S, E, "240")  # type: ignore[arg-type]


EXTREME = st.sampled_from([1e-49, 1e-20, 1.0, 1e20, 1e49])


@settings(max_examples=30, deadline=None)
@given(L=EXTREME, EI=EXTREME, load=st.sampled_from([0.0, 1e-49, 1e49]), slack=st.sampled_from([0.0, 0.5, 0.99]))
def test_values_at_the_bounds_give_results_or_the_projects_errors(
    L: float, EI: float, load: float, slack: float
) -> None:
    """Inside the bounds nothing overflows into a bare error: a solution, or a WireplanError
    (typically ConvergenceError for loads of 1e49 against a stiffness of 1e-49)."""
    for call in (
        lambda: gnb.solve(Pose(0.0, 0.0, 0.0), Pose(slack * L, 0.0, 0.0), L, EI, pressure=load),
        lambda: gnb.solve(Pose(0.0, 0.0, 0.0), Pose(slack * L, 0.0, 0.0), L, EI, EF=EI, gravity=(0.0, -load)),
        lambda: cbs.solve([(1e49, 0.0), (1e49 + L, L), (1e49 + 2 * L, 0.0)]),
        lambda: path.discretize(cbs.solve([(0.0, 0.0), (L, L), (2 * L, 0.0)]), 1e-3 * L),
    ):
        try:
            call()
        except WireplanError:
            pass
