"""Geometrically nonlinear beam (GNB): the equilibrium of an elastic wire between grippers.

Transfer-matrix method of seed ``000`` ("Main equations of GNB"), made exact and fast:
the wire is cut into ``elements`` pieces; each element's *basic* solution is a circular
arc and its *smoothing* solution the linear correction (cubic Hermite moment) about
it; the six TMM parameters (x, y, θ, M, n_x, n_y) at the nodes are refined by Newton
steps on the discrete equations (the linearised element relations are the field transfer
matrices, the residuals the gap vectors C), scaled by a retardation coefficient
g ∈ (0, 1] that is halved when a step does not reduce the residual and doubled back after
success (seed eq. 18). The block system is banded and factored in O(n); the factors are
reused for chord steps and warm starts. The scheme is
fourth order in the element length; see ``docs/gnb.md`` for the derivation, the measured
order and the default element count.

Conventions: angles in radians, CCW from +x (the seed measures clockwise, see
the README's Conventions); lengths in the caller's unit; EI in force·length²; forces in EI/length².

Reactions: ``force``/``moment`` are what the **start gripper applies to the wire** (what
it must hold); the wire pulls the gripper with the opposite force. ``end_force`` /
``end_moment`` likewise for the end gripper. Moments are CCW positive.

Energies: ``bending_energy`` is the seed's "quality" ∫κ² ds (geometric, EI-free, the same
quantity as :func:`planner.curves.fairness.bending_energy`); ``elastic_energy`` is the physical
strain energy ½∫EIκ² ds.
"""

from __future__ import annotations

import contextvars
import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from planner import crossings, validate, verdicts
from planner.errors import ConvergenceError, InfeasibleError, InputError, InputTypeError
from planner.geometry import Curve, Pose
from planner.gnb import _twins
from planner.gnb._element_sampling import ROWS, sample
from planner.gnb._elements import NSTATE, ElementData, chord_positions
from planner.gnb._guess import guess_states
from planner.gnb._newton import Ends, Factor, newton
from planner.gnb._stability import SUBDIVISIONS, stability_margin
from planner.pose import require_pose
from planner.progress import Progress, as_callback
from planner.types import FloatArray

EndCondition = Literal["clamped", "pinned", "free"]
StartCondition = Literal["clamped", "pinned"]

#: The progress stage of :func:`sweep`.
SWEEP_STAGE = "GNB sweep"
#: Default number of elements (fourth-order scheme: relative energy error ≤ 1e-7 on the
#: 20 reference configurations, loops up to 2π turning included, as long as elements are
#: short against the tightest bend; see docs/gnb.md).
DEFAULT_ELEMENTS = 128
#: Stability threshold on the dimensionless criterion μ L²/EI: stable needs
#: margin − error > threshold, unstable margin + error < −threshold (:mod:`planner.verdicts`).
STABILITY_THRESHOLD = verdicts.STABILITY_THRESHOLD
#: A cold start that fails on a wire shorter than EASY_SLACK × gripper distance is retried
#: by continuation from that length.
EASY_SLACK = 1.5
#: Continuation: at most this many solves per requested length step.
MAX_CONTINUATION_SOLVES = 40
#: An extensible wire whose equilibrium reaches farther than this many lengths from the start
#: gripper (a strain over 1000) is refused: no elastic wire stretches so, and beyond it the
#: sampled geometry leaves the range the results are checked for.
MAX_STRETCH = 1e3
#: ``solve(accuracy=...)`` refines the elements up to this many; ``elements=`` is at most this.
MAX_ELEMENTS = 8192
#: Smallest ``accuracy``: the Richardson estimate bottoms out at ~1e-13 (rounding of the
#: energies and positions), so smaller requests cannot be verified.
MIN_ACCURACY = 1e-12
#: Bounds of the other integer options of ``solve`` (``winding``: extra full turns).
MAX_WINDING = 1000
MAX_SAMPLES_PER_ELEMENT = 64
MAX_ITERATIONS = 10_000
#: Most lengths in one ``sweep``.
MAX_SWEEP_LENGTHS = 10_000
#: ``GNBResult.contact_at`` tests the polyline through at most this many + 1 samples.
CONTACT_SEGMENTS = 128
#: Set while ``solve(accuracy=...)`` runs: its solves (and their retries) polish.
_POLISH: contextvars.ContextVar[bool] = contextvars.ContextVar("gnb_polish", default=False)


@dataclass(frozen=True, eq=False)
class GNBResult(Curve):
    """Equilibrium wire shape (a :class:`Curve`) with the mechanics around it.

    Arrays at the samples: ``axial_force`` (n·t, tension positive), ``shear_force`` (n·ν),
    ``bending_moment`` (EIκ). ``nodes`` holds the element-node states
    (x, y, θ, M, n_x, n_y), shape (elements + 1, 6), used for warm starts.
    ``self_contact``: whether the wire's centre line crosses or touches itself (e.g. both
    ends at one point); ``contact_at`` the arc lengths of the first such pair of places.

    Stability: ``stability_margin`` is the dimensionless criterion μ L²/EI_mean (> 0: stable)
    and ``stability_error`` the estimate of its discretisation error; ``stable`` is True
    only if the margin exceeds its error (verified stable), False otherwise — unstable, or
    not verified stable (within its error of zero); :attr:`stability_verdict` says which.
    """

    force: FloatArray = field(default_factory=lambda: np.zeros(2))
    moment: float = 0.0
    end_force: FloatArray = field(default_factory=lambda: np.zeros(2))
    end_moment: float = 0.0
    axial_force: FloatArray = field(default_factory=lambda: np.zeros(0))
    shear_force: FloatArray = field(default_factory=lambda: np.zeros(0))
    bending_moment: FloatArray = field(default_factory=lambda: np.zeros(0))
    bending_energy: float = 0.0
    elastic_energy: float = 0.0
    reference_length: float = 0.0
    iterations: int = 0
    residual: float = 0.0
    elements: int = 0
    end_condition: str = "clamped"
    start_condition: str = "clamped"
    stable: bool | None = None
    stability_margin: float = float("nan")
    stability_error: float = float("nan")
    max_curvature: float = 0.0
    max_strain: float | None = None
    elastic: bool | None = None
    nodes: FloatArray = field(default_factory=lambda: np.zeros((0, NSTATE)))
    _factor: Factor | None = field(default=None, repr=False)
    #: (reference EI, nondimensional EI per element) when the nodes solve load-free,
    #: inextensible element equations: these hold again at another length (scale-free).
    _unloaded_stiffness: tuple[float, FloatArray] | None = field(default=None, repr=False)

    @property
    def stability_verdict(self) -> str:
        """``"stable"`` (margin above its error), ``"unstable"`` (margin below minus its
        error), ``"not verified stable"`` (within its error of zero) or ``"not checked"``
        (:func:`planner.verdicts.verdict`)."""
        return verdicts.verdict(self.stable, self.stability_margin, self.stability_error)

    @property
    def stability_report(self) -> str:
        """The verdict with the margin and its error, e.g. ``"not verified stable: margin
        0.0123 ± 2.27"``."""
        return verdicts.report(self.stable, self.stability_margin, self.stability_error)

    @functools.cached_property
    def contact_at(self) -> tuple[float, float] | None:
        """Arc lengths (s_i, s_j), s_i < s_j, where the wire first crosses or touches itself, or None.

        Tested (on first use, ~1 ms) on the polyline through at most ``CONTACT_SEGMENTS`` + 1
        of the samples by :func:`planner.crossings.self_crossing`: non-adjacent segments
        that cross, or come closer than twice the polyline's chord error bound
        max|κ|·h²/8 (h its longest segment) plus 1e-9·L of rounding — closer than that
        the wire itself may touch. The wire's radius is not included.
        """
        idx = crossings.sample_indices(len(self.s), CONTACT_SEGMENTS)
        pts = self.points[idx]
        h = float(np.max(np.hypot(*np.diff(pts, axis=0).T)))
        gap = self.max_curvature * h * h / 4.0 + 1e-9 * self.length
        hit = crossings.self_crossing(pts, self.heading[idx], gap=gap)
        if hit is None:
            return None
        i, j = hit
        return float(self.s[idx[i]]), float(self.s[idx[j + 1]])

    @property
    def self_contact(self) -> bool:
        """Whether the wire crosses or touches itself (see :attr:`contact_at`)."""
        return self.contact_at is not None


def _stiffness(EI: float | ArrayLike, elements: int) -> FloatArray:
    """EI per element from a number or one value per element (see :mod:`planner.validate`)."""
    if not isinstance(EI, (list, tuple, np.ndarray)) or np.ndim(EI) == 0:
        return np.full(elements, validate.number("EI", EI, positive=True, kind="stiffness"))
    arr = validate.array("EI", EI, positive=True)
    if arr.shape != (elements,):
        raise InputError(f"EI must be a number or one value per element ({elements}), got shape {arr.shape}")
    return arr


def chord_turning(start: Pose, end: Pose) -> float:
    """Default total turning (rad): end minus start heading, both measured from the chord in
    (−π, π]; a heading within ``_twins.OPPOSITE_TOL`` of −π from the chord counts as +π
    (:func:`planner.gnb._twins.from_chord`), so rounding cannot flip a wire that must turn
    back between its mirror branches (turning ±π). Coincident grippers measure from the start
    heading (:func:`planner.gnb._twins.chord_direction`)."""
    chord = math.atan2(*_twins.chord_direction(start, end)[::-1])
    return _twins.from_chord(end.heading - chord) - _twins.from_chord(start.heading - chord)


def _curve_states(guess: Curve, sigma: FloatArray, L: float) -> FloatArray:
    """Guess node states from any curve: its heading and curvature at the same arc-length
    fraction (curvature rescaled to length L; the caller multiplies by EI), zero force."""
    sg = (guess.s - guess.s[0]) / guess.length
    X = np.zeros((len(sigma), NSTATE))
    X[:, 2] = np.interp(sigma, sg, guess.heading)
    X[:, 3] = np.interp(sigma, sg, guess.curvature) * guess.length / L
    return X


def _turn(start: Pose, chord: FloatArray | None, heading0: float, guess_chord: FloatArray) -> float:
    """The rotation that turns a guess onto ``start``'s heading (its own start heading
    ``heading0``) or, given ``chord`` (a pinned start: its heading is free), that turns the
    guess's chord onto it."""
    if chord is None:
        return start.heading - heading0
    return math.atan2(chord[1], chord[0]) - math.atan2(guess_chord[1], guess_chord[0])


def _warm_states(
    guess: Curve, start: Pose, n: int, L: float, chord: FloatArray | None = None
) -> tuple[FloatArray, bool]:
    """Guess node states for n elements (dimensional moments/forces with EI = 1 for a plain
    curve) from a previous result or a curve, rotated onto ``start``'s heading (or its
    chord onto ``chord``, see :func:`_turn`) and rescaled to L; and whether the positions
    are filled in (a result with n elements: its own nondimensional positions, consistent
    with its headings and moments)."""
    if not isinstance(guess, GNBResult):
        X = _curve_states(guess, np.linspace(0.0, 1.0, n + 1), L)
        X[:, 2] += _turn(start, chord, X[0, 2], guess.points[-1] - guess.points[0])
        return X, False
    G = guess.nodes
    positioned = len(G) == n + 1
    if not positioned:  # other element count: interpolate
        sigma, sg = np.linspace(0.0, 1.0, n + 1), np.linspace(0.0, 1.0, len(G))
        G = np.column_stack([np.interp(sigma, sg, G[:, k]) for k in range(NSTATE)])
    rot = _turn(start, chord, G[0, 2], G[-1, :2] - G[0, :2])
    c, s = math.cos(rot), math.sin(rot)
    scale = guess.reference_length / L
    Rt = np.array([[c, s], [-s, c]])  # transposed rotation by rot
    X = np.empty((n + 1, NSTATE))
    if positioned:
        np.matmul(G[:, :2] - G[0, :2], Rt / guess.reference_length, out=X[:, :2])
    X[:, 2] = G[:, 2] + rot
    X[:, 3] = G[:, 3] * scale
    np.matmul(G[:, 4:], Rt * scale**2, out=X[:, 4:])
    return X, positioned


def solve(
    start: Pose,
    end: Pose | None = None,
    length: float = 0.0,
    EI: float | ArrayLike = 1.0,
    *,
    end_condition: EndCondition = "clamped",
    start_condition: StartCondition = "clamped",
    EF: float | None = None,
    gravity: ArrayLike | None = None,
    pressure: float = 0.0,
    elements: int | None = None,
    winding: int = 0,
    guess: Curve | None = None,
    radius: float | None = None,
    yield_strain: float | None = None,
    stability: bool = True,
    samples_per_element: int = 4,
    tol: float = 1e-12,
    max_iterations: int = 60,
    label: str = "",
    accuracy: float | None = None,
) -> GNBResult:
    """Equilibrium of an elastic wire of ``length`` held at ``start``.

    ``end_condition``: ``"clamped"`` (held at ``end``: position and heading — two grippers),
    ``"pinned"`` (position held, moment free) or ``"free"`` (cantilever; ``end`` unused).
    ``start_condition``: ``"clamped"`` (position and heading held) or ``"pinned"``
    (position held, moment free; needs a clamped or pinned end). A pinned end's heading is
    free: the heading of its pose only shapes the cold-start guess.
    ``EI``: a number or one value per element. ``EF``: axial stiffness (default:
    inextensible). ``gravity``: dead load per unit length as a vector (e.g. ``(0, -w)``).
    ``pressure``: normal pressure per unit length, positive towards the right-hand side of
    the direction of travel (it tensions a wire that turns left).
    ``winding``: extra full turns added to the default turning (other branches; default
    turning = end minus start heading, each measured from the chord in (−π, π], a heading
    straight back along the chord counting as +π: :func:`chord_turning`); only between two
    clamped ends (the turning is free otherwise).
    Twins: on a symmetric configuration (unchanged by a half turn about the chord's midpoint,
    or by the mirror in the chord or in its perpendicular bisector) equilibria come in twins
    of equal energy. A cold start returns the twin a geometric rule names, not the one
    rounding favours (:mod:`planner.gnb._twins`): the larger signed area to the left of the
    chord (seen from start towards end), then the midpoint farther along the chord towards
    the end, then the wire first farther to the left going from the start. The same input
    gives the same equilibrium on every machine, and the choice moves with a rotation,
    translation or scaling of the grippers. A warm start follows its guess's branch.
    ``guess``: a previous result to warm-start from (its branch is followed: the end heading
    is unwrapped to the value nearest the guess's), or any :class:`Curve` whose heading and
    curvature profile (over the arc-length fraction, turned to the start heading — for a
    pinned start, its chord turned onto the grippers') seed the iteration — e.g. to select
    a branch.
    ``stability``: check the second variation (``stable``, ``stability_margin``,
    ``stability_error``; see :class:`GNBResult` and ``docs/gnb.md``).
    ``radius`` and ``yield_strain`` (both or neither): report ``max_strain`` = max|κ|·r and
    ``elastic`` = max_strain ≤ yield_strain.
    ``tol``: residual tolerance, relative to the length (positions) and absolute in angle.
    ``accuracy``: wanted discretisation error — of the bending energy relative to
    max(energy, 1/length), and of the node positions relative to the length. The element
    count (from ``elements``, default 128) is doubled until the Richardson estimate
    |coarse − fine| / 15 (fourth order) meets it, at most to ``MAX_ELEMENTS``; the estimate is
    ``info["error_estimate"]`` of the result (the finer of the last two solves). These
    solves are polished (full Newton steps after convergence) so that the iteration error
    stays below the discretisation error being estimated.

    Raises :class:`InfeasibleError` if the grippers are farther apart than the wire is long
    (inextensible), :class:`~planner.errors.InputError` for bad values (see
    :mod:`planner.validate`: numbers finite, magnitudes within 1e±50; ``elements`` at most
    ``MAX_ELEMENTS``, ``accuracy`` at least ``MIN_ACCURACY``), :class:`ConvergenceError` if
    the iteration fails (with iterations and residual) or ``accuracy`` is not reached.
    """
    options: dict[str, Any] = dict(
        end_condition=end_condition,
        start_condition=start_condition,
        EF=EF,
        gravity=gravity,
        pressure=pressure,
        radius=radius,
        yield_strain=yield_strain,
        stability=stability,
        samples_per_element=samples_per_element,
        tol=tol,
        max_iterations=max_iterations,
        label=label,
    )
    if accuracy is not None:
        return _refined(start, end, length, EI, accuracy, elements, guess, dict(options, winding=winding))
    require_pose("start", start)
    L = validate.number("length", length, positive=True, kind="length")
    validate.choice("end_condition", end_condition, ("clamped", "pinned", "free"))
    if end_condition != "free":
        require_pose("end", end)
    if guess is not None and not isinstance(guess, Curve):
        raise InputTypeError(f"guess must be a GNBResult or a Curve, got {type(guess).__name__}")
    validate.choice("start_condition", start_condition, ("clamped", "pinned"))
    if start_condition == "pinned" and end_condition == "free":
        raise InputError(
            "a pinned start needs a held end (end_condition 'clamped' or 'pinned'): "
            "pinned at one end only, the wire could swing freely about the pin"
        )
    ends: Ends = (start_condition, end_condition)
    pinned_start = start_condition == "pinned"
    warm = guess if isinstance(guess, GNBResult) else None  # a previous result (not a plain curve)
    n = (
        validate.integer("elements", elements, low=2, high=MAX_ELEMENTS)
        if elements is not None
        else (len(warm.nodes) - 1 if warm is not None else DEFAULT_ELEMENTS)
    )
    EIe = _stiffness(EI, n)
    compliance = 0.0 if EF is None else 1.0 / validate.number("EF", EF, positive=True, kind="axial stiffness")
    f = np.zeros(2) if gravity is None else validate.array("gravity", gravity, shape=(2,))
    P = validate.number("pressure", pressure)
    winding = validate.integer("winding", winding, low=-MAX_WINDING, high=MAX_WINDING)
    if (radius is None) != (yield_strain is None):
        raise InputError("give both radius and yield_strain (or neither) to check the strain")
    if radius is not None:
        validate.number("radius", radius, positive=True, kind="length")
        validate.number("yield_strain", yield_strain, positive=True, kind="strain")
    validate.flag("stability", stability)
    validate.integer("samples_per_element", samples_per_element, low=1, high=MAX_SAMPLES_PER_ELEMENT)
    validate.number("tol", tol, positive=True, high=1.0, kind="tolerance")
    validate.integer("max_iterations", max_iterations, low=1, high=MAX_ITERATIONS)
    if not isinstance(label, str):
        raise InputTypeError(f"label must be a string, got {label!r}")
    if end_condition != "free":
        assert end is not None
        d = start.distance_to(end)
        if EF is None and d >= L:
            raise InfeasibleError(
                f"grippers are {d:g} apart but the wire is only {L:g} long; an inextensible wire "
                f"needs length > gripper distance"
            )

    # nondimensionalise: length 1, stiffness mean(EI), origin at the start
    EIr = float(EIe.sum()) / n
    el = ElementData(
        h=np.full(n, 1.0 / n), EI=EIe / EIr, compliance=compliance * EIr / L**2, f=f * L**3 / EIr, P=P * L**3 / EIr
    )
    th0 = start.heading
    positioned = False
    if guess is not None:
        if warm is not None and warm.nodes.shape[0] < 2:
            raise InputError("guess has no node states (not a GNBResult from gnb.solve)")
        chord = None
        if pinned_start:
            assert end is not None  # a pinned start needs a held end (checked above)
            chord = np.array([end.x - start.x, end.y - start.y])
        X, positioned = _warm_states(guess, start, n, L, chord)
        X[:, 3] *= L / EIr
        X[:, 4:] *= L**2 / EIr
        if warm is None:  # a plain curve: m = EI κ
            X[:, 3] *= np.concatenate([EIe, EIe[-1:]])
    if end_condition == "free":
        bc = np.array([0.0, 0.0, th0, 0.0, 0.0, 0.0])
        dr = None
    else:
        assert end is not None
        if guess is None:
            th_end = th0 + chord_turning(start, end) + 2.0 * math.pi * winding
        else:
            th_end = end.heading + 2.0 * math.pi * round((X[-1, 2] - end.heading) / (2.0 * math.pi))
        bc = np.array(
            [
                0.0,
                0.0,
                0.0 if pinned_start else th0,
                (end.x - start.x) / L,
                (end.y - start.y) / L,
                th_end if end_condition == "clamped" else 0.0,
            ]
        )
        dr = bc[3:5]
    if guess is None:
        if pinned_start and end_condition == "clamped":
            theta, m, nn = _reversed_guess(bc[5], bc[3:5], el)
        else:  # (a pinned start: the Ritz guess clamped at th0)
            dth = (bc[5] - th0) if end_condition == "clamped" else 0.0
            theta, m, nn = guess_states(th0, dth, dr, el.EI, el.f, end_condition == "clamped")
        X = np.column_stack([np.zeros(n + 1), np.zeros(n + 1), theta, m, nn])
    if not positioned:
        X[:, :2] = chord_positions(X[:, 2], X[:, 3], el).T
    factor = warm._factor if warm is not None else None
    if factor is not None and (factor.elements != n or factor.ends != ends):
        factor = None
    unloaded = not (el.loaded or el.P or el.compliance)
    held = warm._unloaded_stiffness if warm is not None and positioned and unloaded else None  # positioned: warm
    elements_hold = held is not None and held[0] == EIr and np.array_equal(held[1], el.EI)
    try:
        X, iterations, resid, factor = newton(
            X, el, bc, ends, tol, max_iterations, factor, elements_hold, _POLISH.get()
        )
    except ConvergenceError:
        if guess is not None or end_condition == "free" or winding or L >= EASY_SLACK * d:
            raise
        # short wire (tight boundary layers): solve at an easier length, follow the branch
        kwargs = dict(options, EI=EI, elements=n)
        easy = solve(start, end, EASY_SLACK * d, **kwargs)
        return _twin_by_rule(_continue(easy, start, end, L, kwargs), start, end, el, kwargs)
    prior = warm.stability_margin if warm is not None else math.nan
    w = _result(
        X,
        el,
        start,
        L,
        EIr,
        iterations,
        resid,
        ends,
        stability,
        samples_per_element,
        radius,
        yield_strain,
        label,
        factor,
        (EIr, el.EI) if unloaded else None,
        prior,
    )
    return w if guess is not None else _twin_by_rule(w, start, end, el, dict(options, EI=EI, elements=n))


def _twin_by_rule(w: GNBResult, start: Pose, end: Pose | None, el: ElementData, kwargs: dict[str, Any]) -> GNBResult:
    """The twin of a cold start's equilibrium ``w`` that the rule of :mod:`planner.gnb._twins`
    picks when the configuration is symmetric: ``w`` itself, or a warm solve (``kwargs`` for
    :func:`solve`) from the image of its node states."""
    if end is None:
        return w
    kinds = _twins.symmetries(
        start, end, float(w.heading[-1] - w.heading[0]), el.EI, el.f, el.P, w.start_condition, w.end_condition
    )
    if not kinds:
        return w
    best = _twins.pick(np.column_stack([w.x, w.y]), start, end, kinds, w.reference_length)
    if best == 0:
        return w
    twin = dataclasses.replace(
        w, nodes=_twins.image_nodes(w.nodes, start, end, kinds[best - 1]), _factor=None, _unloaded_stiffness=None
    )
    return solve(start, end, w.reference_length, guess=twin, **kwargs)


def _reversed_guess(th_end: float, dr: FloatArray, el: ElementData) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Cold-start node headings, moments and forces for a pinned start and an end clamped at
    heading ``th_end``: the Ritz guess of the reversed wire (clamped at the end gripper,
    pinned at the start one) read backwards — s → L − s turns θ by π and the moment and
    internal force change sign."""
    theta, m, nn = guess_states(th_end + math.pi, 0.0, -dr, el.EI[::-1].copy(), el.f, False)
    return theta[::-1] - math.pi, -m[::-1], -nn[::-1]


def _stability(
    X: FloatArray,
    el: ElementData,
    samples: FloatArray,
    spe: int,
    L: float,
    EIr: float,
    start: Pose,
    ends: Ends,
    prior: float,
) -> tuple[float, float]:
    """Stability margin and its error estimate (:func:`stability_margin`) from the
    samples at the element nodes and midpoints — taken from ``samples`` (``spe`` per
    element) when ``spe`` is a multiple of the grid's subdivisions, else sampled anew;
    ``prior``: the warm start's margin (where the search starts), or nan."""
    n = len(el.h)
    if spe % SUBDIVISIONS == 0:
        grid = samples[:, :: spe // SUBDIVISIONS]
    else:
        grid = np.empty((len(ROWS), SUBDIVISIONS * n + 1))
        sample(
            X,
            el.h,
            el.EI,
            el.compliance,
            el.f,
            el.P,
            SUBDIVISIONS,
            L,
            EIr,
            start.x,
            start.y,
            grid,
            np.empty(n + 1),
            np.empty(n),
        )
    s, x, y, th, _, axial = grid[:6]
    return stability_margin(
        s / L,
        th,
        axial * (L * L / EIr),
        el.EI,
        hold_start_heading=ends[0] == "clamped",
        hold_end_heading=ends[1] == "clamped",
        hold_end_position=ends[1] != "free",
        x=(x - start.x) / L,
        y=(y - start.y) / L,
        pressure=el.P,
        guess=prior,
    )


def _result(
    X: FloatArray,
    el: ElementData,
    start: Pose,
    L: float,
    EIr: float,
    iterations: int,
    resid: float,
    ends: Ends,
    stability: bool,
    spe: int,
    radius: float | None,
    yield_strain: float | None,
    label: str,
    factor: Factor | None = None,
    unloaded_stiffness: tuple[float, FloatArray] | None = None,
    prior: float = math.nan,
) -> GNBResult:
    n = len(el.h)
    reach = float(np.abs(X[:, :2]).max()) if np.isfinite(X).all() else math.inf
    if reach > MAX_STRETCH:
        raise InfeasibleError(
            f"the equilibrium found reaches {reach:.3g} wire lengths from the start gripper: "
            f"the axial stiffness EF is too small for the load (an elastic wire stretched "
            f"over {MAX_STRETCH:g} times its length is outside the model)"
        )
    samples = np.empty((len(ROWS), n * spe + 1))
    node_s, per_element = np.empty(n + 1), np.empty(n)
    sample(X, el.h, el.EI, el.compliance, el.f, el.P, spe, L, EIr, start.x, start.y, samples, node_s, per_element)
    s, x, y, th, kap_d, axial, shear, moment = samples
    nodes = X * np.array([L, L, 1.0, EIr / L, EIr / L**2, EIr / L**2])
    nodes[:, 0] += start.x
    nodes[:, 1] += start.y
    margin = error = float("nan")
    stable = None
    if stability:
        margin, error = _stability(X, el, samples, spe, L, EIr, start, ends, prior)
        stable = verdicts.is_stable(margin, error)
    kmax = float(np.abs(kap_d).max())
    max_strain = None if radius is None else kmax * float(radius)
    # radius and yield_strain come together (checked by solve)
    elastic = None if max_strain is None or yield_strain is None else bool(max_strain <= float(yield_strain))
    return GNBResult(
        s=s,
        x=x,
        y=y,
        heading=th,
        curvature=kap_d,
        label=label or f"GNB {L:g}",
        info={"method": "GNB transfer-matrix/Newton", "elements": n, "iterations": iterations, "residual": resid},
        force=-nodes[0, 4:6],
        moment=-float(nodes[0, 3]),
        end_force=nodes[-1, 4:6].copy(),
        end_moment=float(nodes[-1, 3]),
        axial_force=axial,
        shear_force=shear,
        bending_moment=moment,
        bending_energy=float(per_element.sum()) / L,
        elastic_energy=0.5 * EIr * float(per_element @ el.EI) / L,
        reference_length=L,
        iterations=iterations,
        residual=resid,
        elements=n,
        end_condition=ends[1],
        start_condition=ends[0],
        stable=stable,
        stability_margin=margin,
        stability_error=error,
        max_curvature=kmax,
        max_strain=max_strain,
        elastic=elastic,
        nodes=nodes,
        _factor=factor,
        _unloaded_stiffness=unloaded_stiffness,
    )


def _refined(
    start: Pose,
    end: Pose | None,
    length: float,
    EI: float | ArrayLike,
    accuracy: float,
    elements: int | None,
    guess: Curve | None,
    kwargs: dict[str, Any],
) -> GNBResult:
    """``solve`` with the element count doubled until the Richardson error estimate of the
    energy and the node positions meets ``accuracy`` (see :func:`solve`)."""
    a = validate.number("accuracy", accuracy, kind="relative error")
    if not MIN_ACCURACY <= a < 1.0:
        raise InputError(
            f"accuracy must be in [{MIN_ACCURACY:g}, 1), got {a:g}: below {MIN_ACCURACY:g} the "
            f"error estimate measures rounding, not discretisation"
        )
    L = validate.number("length", length, positive=True, kind="length")
    n = validate.integer("elements", elements, low=2, high=MAX_ELEMENTS) if elements is not None else DEFAULT_ELEMENTS
    first = n
    per_element = np.ndim(EI) > 0
    token = _POLISH.set(True)
    try:
        coarse = solve(start, end, L, EI, elements=n, guess=guess, **kwargs)
        estimate = math.inf
        while 2 * n <= MAX_ELEMENTS:
            if per_element:
                EI = np.repeat(np.asarray(EI, dtype=float), 2)  # the same wire, each element halved
            fine = solve(start, end, L, EI, elements=2 * n, guess=coarse, **kwargs)
            energy = abs(fine.bending_energy - coarse.bending_energy) / max(fine.bending_energy, 1.0 / L)
            position = float(np.abs(fine.nodes[::2, :2] - coarse.nodes[:, :2]).max()) / L
            estimate = max(energy, position) / 15.0
            if estimate <= a:
                return dataclasses.replace(fine, info={**fine.info, "error_estimate": estimate})
            coarse, n = fine, 2 * n
    finally:
        _POLISH.reset(token)
    doublings = round(math.log2(n / first))
    raise ConvergenceError(
        f"GNB accuracy {a:g} not reached: error estimate {estimate:.2g} with {n} elements, "
        f"the most allowed (MAX_ELEMENTS); iterations: doublings of the elements from {first}",
        iterations=doublings,
        residual=estimate,
    )


def _predict(older: GNBResult | None, current: GNBResult, L_next: float) -> GNBResult:
    """Secant predictor: node states extrapolated linearly in length from two solutions."""
    if older is None or older.nodes.shape != current.nodes.shape:
        return current
    t = (L_next - current.reference_length) / (current.reference_length - older.reference_length)
    nodes = current.nodes + t * (current.nodes - older.nodes)
    return dataclasses.replace(current, nodes=nodes, reference_length=L_next, _unloaded_stiffness=None)


def _continue(
    prev: GNBResult,
    start: Pose,
    end: Pose | None,
    target: float,
    kwargs: dict[str, Any],
    before: GNBResult | None = None,
) -> GNBResult:
    """Follow ``prev``'s branch to length ``target`` by warm-started solves.

    Each solve starts from the secant prediction through the last two solutions (``before``
    and ``prev`` at first). Tries the whole step first; a failed step is halved, a
    successful one lets the next step double (never past the target). Raises
    :class:`ConvergenceError` after ``MAX_CONTINUATION_SOLVES`` solves.
    """
    current, older = prev, before
    step = target - prev.reference_length
    last: ConvergenceError | None = None
    for _ in range(MAX_CONTINUATION_SOLVES):
        remaining = target - current.reference_length
        if remaining == 0.0:
            return current
        step = math.copysign(min(abs(step), abs(remaining)), remaining)
        L_next = target if abs(step) >= abs(remaining) else current.reference_length + step
        try:
            result = solve(start, end, L_next, guess=_predict(older, current, L_next), **kwargs)
            current, older = result, current
            step *= 2.0
        except (ConvergenceError, InfeasibleError) as exc:
            if isinstance(exc, InfeasibleError) and L_next == target:
                raise
            last = exc if isinstance(exc, ConvergenceError) else last
            step *= 0.5
    raise ConvergenceError(
        f"GNB continuation from length {prev.reference_length:g} to {target:g} stalled at {current.reference_length:g}",
        iterations=MAX_CONTINUATION_SOLVES,
        residual=float("nan") if last is None else last.residual,
    )


def sweep(
    start: Pose,
    end: Pose | None,
    lengths: Sequence[float],
    EI: float | ArrayLike = 1.0,
    *,
    progress: bool | Progress | None = False,
    **kwargs: Any,
) -> list[GNBResult]:
    """Equilibria along one branch for a sequence of wire lengths (continuation).

    The first length is solved cold (or from ``guess=``), each next one warm-started from
    the secant prediction through the previous two results, with automatic step halving
    between requested lengths when a step does not converge. ``kwargs`` are passed to
    :func:`solve`. ``progress`` (:mod:`planner.progress`): ``True`` prints the stage
    :data:`SWEEP_STAGE` on stderr, a callable gets ``(stage, fraction)`` after each length.
    Returns the results in the order of ``lengths``.
    """
    Ls = [
        validate.number("length", float(L), positive=True, kind="length")
        for L in validate.array("lengths", lengths, ndim=1)
    ]
    if not Ls:
        raise InputError("lengths is empty: give at least one wire length")
    if len(Ls) > MAX_SWEEP_LENGTHS:
        raise InputError(f"a sweep takes at most {MAX_SWEEP_LENGTHS} lengths, got {len(Ls)}")
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise InputTypeError(f"progress must be True, False or a callable, got {progress!r}")
    report = as_callback(progress)
    kwargs["EI"] = EI
    guess = kwargs.pop("guess", None)
    results: list[GNBResult] = []
    for i, L in enumerate(Ls):
        if not results:
            r = solve(start, end, L, guess=guess, **kwargs)
        else:
            r = _continue(results[-1], start, end, L, kwargs, results[-2] if len(results) > 1 else None)
        results.append(r)
        report(SWEEP_STAGE, (i + 1) / len(Ls))
    return results
