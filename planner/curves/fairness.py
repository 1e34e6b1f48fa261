"""Fairness metrics of planar curves: bending energy, curvature variation, comparisons.

* :func:`bending_energy` E = int kappa^2 ds (EI = 1; seed 000 eq. (1)), the strain energy
  of a thin elastic beam bent into the curve (times 2/EI);
* :func:`curvature_variation` int (d kappa / ds)^2 ds;
* :func:`reduced_quality` E / E_reference (seed 000 divides by the ideal circle's energy,
  :func:`arc_reference` gives it for two poses);
* :func:`stiffness_functional` alpha int |x''|^2 dt + beta int |x'''|^2 dt (seed 003
  eq. 3.4), which depends on the parametrisation;
* :func:`compare` one :class:`FairnessRow` per curve for JSON (``as_dict``) and
  :func:`format_table`.

What is integrated
------------------
A curve may be given as a :class:`planner.geometry.ParametricCurve` or as a
:class:`planner.geometry.Curve`.

* Exact derivatives (a ParametricCurve, or a Curve whose ``source`` is one): the integrand
  in the parameter, e.g. kappa^2 |x'| = (x' x x'')^2 / |x'|^5, is integrated by vectorised
  adaptive Gauss-Kronrod (G7/K15) quadrature on each smooth piece between
  ``breakpoints``, until the sum of |K15 - G7| estimates (pessimistic: the K15 value is far
  more accurate than that) is below 1e-10 of the result, or below an absolute floor of
  1e-15 / length for (nearly) straight curves. A Curve that covers only part of its
  source's domain is integrated over its own parameter range.
* Samples only (a plain Curve): a quadrature rule on (s_i, kappa_i). The rule is the
  curve's ``curvature_interpolation`` attribute (a class attribute a Curve subclass may
  set), overridable with ``rule=``:

  - ``"cubic"`` (default): kappa(s) is interpolated by a not-a-knot cubic spline on the
    (non-uniform) samples and its square (and its derivative's square) integrated exactly;
    error O(h^4) for a smooth curvature.
  - ``"linear"``: kappa is piecewise linear in s between samples, as in CBS results
    (the bending moment is linear between imaginary points). Then the rule is exact:
    E = sum h (k_i^2 + k_i k_{i+1} + k_{i+1}^2) / 3 and int kappa'^2 = sum (dk)^2 / h.

  Repeated arc lengths (h = 0) split the samples into separately integrated runs.

Curvature jumps at breakpoints (C1 joints, e.g. Hermite pieces with free tangents) make
int kappa'^2 infinite; :func:`curvature_variation` integrates within the smooth pieces only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from planner import validate
from planner.errors import ConvergenceError, InputError, InputTypeError
from planner.geometry import Curve, ParametricCurve, Pose, wrap_angle
from planner.pose import require_pose
from planner.types import FloatArray

RTOL = 1e-10
_RULES = ("cubic", "linear")

# Gauss-Kronrod 7/15 nodes on [-1, 1] (QUADPACK qk15), Kronrod and Gauss weights.
_XK_HALF = np.array(
    [
        0.991455371120812639206854697526329,
        0.949107912342758524526189684047851,
        0.864864423359769072789712788640926,
        0.741531185599394439863864773280788,
        0.586087235467691130294144845693013,
        0.405845151377397166906606412076961,
        0.207784955007898467600689403773245,
        0.0,
    ]
)
_WK_HALF = np.array(
    [
        0.022935322010529224963732008058970,
        0.063092092629978553290700663189204,
        0.104790010322250183839876322541518,
        0.140653259715525918745189590510238,
        0.169004726639267902826583426598550,
        0.190350578064785409913256402421014,
        0.204432940075298892414161999234649,
        0.209482141084727828012999174891714,
    ]
)
_WG_HALF = np.array(
    [
        0.0,
        0.129484966168869693270611432679082,
        0.0,
        0.279705391489276667901467771423780,
        0.0,
        0.381830050505118944950369775488975,
        0.0,
        0.417959183673469387755102040816327,
    ]
)
_XK = np.concatenate([-_XK_HALF[:-1], _XK_HALF[::-1]])
_WK = np.concatenate([_WK_HALF[:-1], _WK_HALF[::-1]])
_WG = np.concatenate([_WG_HALF[:-1], _WG_HALF[::-1]])
_GL4_X, _GL4_W = np.polynomial.legendre.leggauss(4)
_MAX_LEVELS = 50
_MAX_INTERVALS = 20_000


def _adaptive(f: Callable[[FloatArray], FloatArray], edges: FloatArray, rtol: float, atol: float) -> float:
    """Integrate the vectorised ``f`` over [edges[0], edges[-1]], splitting at ``edges``.

    All unfinished intervals are refined together (one call of ``f`` per level). An
    interval is accepted when |K15 - G7| <= its length's share of max(rtol |I|, atol).
    """
    a, b = edges[:-1].astype(float), edges[1:].astype(float)
    span = float(edges[-1] - edges[0])
    done = 0.0
    for level in range(_MAX_LEVELS):  # noqa: B007 - the last level is reported after the loop
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        x = mid[:, None] + half[:, None] * _XK[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            fx = f(x.ravel()).reshape(x.shape)
        if not np.all(np.isfinite(fx)):
            bad = float(x[~np.isfinite(fx)][0])
            raise InputError(
                f"the integrand is not finite at t = {bad:.6g}: the curve has a singular point "
                "(zero parametric speed) there"
            )
        k15 = half * (fx @ _WK)
        err = np.abs(k15 - half * (fx @ _WG))
        tol = max(rtol * abs(done + k15.sum()), atol)
        ok = err <= tol * (2.0 * half) / span
        done += float(k15[ok].sum())
        if ok.all():
            return done
        a, b, m = a[~ok], b[~ok], mid[~ok]
        if 2 * len(a) > _MAX_INTERVALS:
            break
        a, b = np.concatenate([a, m]), np.concatenate([m, b])
    raise ConvergenceError(
        "adaptive quadrature did not reach its tolerance (is the curve singular, e.g. a cusp "
        f"with zero parametric speed, near t = {float(a[0]):.6g}?)",
        iterations=level + 1,
        residual=float(err[~ok].sum()),
    )


def _source_range(c: Curve | ParametricCurve) -> tuple[ParametricCurve, FloatArray] | None:
    """The exact parametric curve behind ``c`` and its smooth pieces, or None (samples only)."""
    if isinstance(c, Curve):
        if c.source is None:
            return None
        pc = c.source
        if c.parameter is not None:
            lo, hi = float(c.parameter[0]), float(c.parameter[-1])
        else:
            lo, hi = pc.domain
    elif isinstance(c, ParametricCurve):
        pc = c
        lo, hi = pc.domain
    else:
        raise InputTypeError(f"expected a planner.geometry.Curve or ParametricCurve, got {type(c).__name__}")
    bps = np.asarray(pc.breakpoints, dtype=float)
    inner = bps[(bps > lo) & (bps < hi)]
    return pc, np.concatenate([[lo], inner, [hi]])


def _derivs(pc: ParametricCurve, t: FloatArray, orders: int) -> list[FloatArray]:
    return [pc.derivative(t, k) for k in range(1, orders + 1)]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _length_exact(pc: ParametricCurve, edges: FloatArray, rtol: float = 1e-13) -> float:
    return _adaptive(lambda t: np.hypot(*pc.derivative(t, 1).T), edges, rtol, 0.0)


def _floor_length(pc: ParametricCurve, edges: FloatArray) -> float:
    """Length to 1e-6, only for the absolute tolerance floor."""
    return max(_length_exact(pc, edges, 1e-6), 1e-300)


def _energy_integrand(pc: ParametricCurve) -> Callable[[FloatArray], FloatArray]:
    def f(t: FloatArray) -> FloatArray:
        d1, d2 = _derivs(pc, t, 2)
        sq = np.einsum("ij,ij->i", d1, d1)
        return _cross(d1, d2) ** 2 / (sq * sq * np.sqrt(sq))

    return f


def _variation_integrand(pc: ParametricCurve) -> Callable[[FloatArray], FloatArray]:
    def f(t: FloatArray) -> FloatArray:
        d1, d2, d3 = _derivs(pc, t, 3)
        sq = np.einsum("ij,ij->i", d1, d1)
        speed = np.sqrt(sq)
        dk_dt = _cross(d1, d3) / (sq * speed) - 3.0 * _cross(d1, d2) * np.einsum("ij,ij->i", d1, d2) / (sq * sq * speed)
        return dk_dt**2 / speed

    return f


def _runs(s: FloatArray) -> list[slice]:
    """Maximal index ranges of strictly increasing arc length."""
    cuts = np.flatnonzero(np.diff(s) <= 0) + 1
    bounds = np.concatenate([[0], cuts, [len(s)]])
    return [slice(int(i), int(j)) for i, j in zip(bounds[:-1], bounds[1:]) if j - i >= 2]


def _rule(c: Curve, rule: str | None) -> str:
    chosen = rule if rule is not None else getattr(c, "curvature_interpolation", "cubic")
    if chosen not in _RULES:
        raise InputError(f"rule must be one of {_RULES}, got {chosen!r}")
    return chosen


def _sampled(c: Curve, rule: str, variation: bool) -> float:
    for name in ("s", "curvature"):
        bad = np.flatnonzero(~np.isfinite(getattr(c, name)))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"curve {c.label or '(unlabelled)'!r} has a non-finite {name} at sample {i}: "
                f"{float(getattr(c, name)[i])!r}"
            )
    total = 0.0
    for run in _runs(c.s):
        s, k = c.s[run], c.curvature[run]
        h = np.diff(s)
        if rule == "linear":
            if variation:
                total += float(np.sum(np.diff(k) ** 2 / h))
            else:
                total += float(np.sum(h * (k[:-1] ** 2 + k[:-1] * k[1:] + k[1:] ** 2)) / 3.0)
            continue
        q = CubicSpline(s, k, bc_type="not-a-knot")
        if variation:
            q = q.derivative()
        nodes = 0.5 * (s[:-1] + s[1:])[:, None] + 0.5 * h[:, None] * _GL4_X[None, :]
        total += float(np.sum(0.5 * h * (q(nodes) ** 2 @ _GL4_W)))
    return total


def bending_energy(c: Curve | ParametricCurve, *, rule: str | None = None) -> float:
    """Bending energy int kappa^2 ds (EI = 1), in 1/length units.

    Exact derivatives are used whenever available (relative accuracy 1e-10); ``rule``
    ("cubic"/"linear") chooses the rule for a Curve without ``source`` (module docstring).
    """
    exact = _source_range(c)
    if exact is None:
        assert isinstance(c, Curve)
        return _sampled(c, _rule(c, rule), variation=False)
    pc, edges = exact
    return _adaptive(_energy_integrand(pc), edges, RTOL, 1e-15 / _floor_length(pc, edges))


def curvature_variation(c: Curve | ParametricCurve, *, rule: str | None = None) -> float:
    """int (d kappa/ds)^2 ds within smooth pieces, in 1/length^3 units (see the module docstring)."""
    exact = _source_range(c)
    if exact is None:
        assert isinstance(c, Curve)
        return _sampled(c, _rule(c, rule), variation=True)
    pc, edges = exact
    return _adaptive(_variation_integrand(pc), edges, RTOL, 1e-15 / _floor_length(pc, edges) ** 3)


def curve_length(c: Curve | ParametricCurve) -> float:
    """Arc length (exact quadrature for parametric curves, ``c.length`` for samples)."""
    exact = _source_range(c)
    if exact is None:
        assert isinstance(c, Curve)
        return c.length
    pc, edges = exact
    return _length_exact(pc, edges)


def reduced_quality(c: Curve | ParametricCurve, reference: Curve | ParametricCurve | float) -> float:
    """E(c) / E(reference); ``reference`` may be a curve or an energy value (e.g. pi/75)."""
    ref = _reference_energy(reference)
    return bending_energy(c) / ref


def _reference_energy(reference: Curve | ParametricCurve | float) -> float:
    if isinstance(reference, (Curve, ParametricCurve)):
        ref = bending_energy(reference)
    else:
        ref = validate.number("the reference energy", reference, positive=True)
    if not math.isfinite(ref) or ref <= 0.0:
        raise InputError(f"the reference energy must be finite and positive, got {ref!r}")
    return ref


def arc_reference(start: Pose, end: Pose, *, tol: float = 1e-9) -> float | None:
    """Bending energy of the circular arc from ``start`` to ``end`` honouring both headings.

    Such an arc exists when the chord makes equal angles with both headings; it turns by
    phi = 2 wrap(chord angle - start heading) and its energy is |phi| / R with
    R = chord / (2 |sin(phi / 2)|), i.e. 2 |phi sin(phi/2)| / chord (seed 000: pi/75 for
    Task 1, 0.02418 for Task 2). Returns ``None`` when no arc fits (within ``tol``
    radians) or it is a straight segment (energy 0, no use as a reference).
    """
    chord = require_pose("start", start).distance_to(require_pose("end", end))
    tol = validate.number("tol", tol, positive=True, kind="angle")
    if chord == 0.0:
        return None
    a = math.atan2(end.y - start.y, end.x - start.x)
    phi = 2.0 * float(wrap_angle(a - start.heading))
    if abs(float(wrap_angle(start.heading + phi - end.heading))) > tol or abs(phi) <= tol:
        return None
    return 2.0 * abs(phi * math.sin(0.5 * phi)) / chord


def stiffness_functional(c: ParametricCurve | Curve, alpha: float, beta: float) -> float:
    """Seed 003 eq. 3.4: alpha int |x''(t)|^2 dt + beta int |x'''(t)|^2 dt over the domain.

    ``alpha``, ``beta`` >= 0 (the seed normalises alpha + beta = 1; not enforced). The value
    depends on the parametrisation, so a Curve must carry its exact ``source``.
    """
    alpha = validate.number("alpha", alpha, low=0.0)
    beta = validate.number("beta", beta, low=0.0)
    exact = _source_range(c)
    if exact is None:
        raise InputError(
            "stiffness_functional needs exact derivatives: pass a parametric curve or a Curve with a source"
        )
    pc, edges = exact

    def f(t: FloatArray) -> FloatArray:
        _, d2, d3 = _derivs(pc, t, 3)
        return alpha * np.einsum("ij,ij->i", d2, d2) + beta * np.einsum("ij,ij->i", d3, d3)

    return _adaptive(f, edges, RTOL, 0.0) if (alpha or beta) else 0.0


@dataclass(frozen=True)
class FairnessRow:
    """One row of a fairness comparison (lengths in the curve's unit, energies EI = 1).

    ``reduced`` is energy / reference energy, ``None`` without a reference;
    ``max_abs_curvature`` is taken over the curve's samples.
    """

    label: str
    length: float
    energy: float
    reduced: float | None
    curvature_variation: float
    max_abs_curvature: float

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON output."""
        return asdict(self)


def compare(curves: Sequence[Curve], reference: Curve | ParametricCurve | float | None = None) -> list[FairnessRow]:
    """Fairness rows for ``curves`` (labels from ``Curve.label``), optionally reduced by ``reference``."""
    if not isinstance(curves, Iterable):
        raise InputTypeError(f"compare() takes a sequence of planner.geometry.Curve objects, got {curves!r}")
    ref = None if reference is None else _reference_energy(reference)
    rows = []
    for c in curves:
        if not isinstance(c, Curve):
            raise InputTypeError(f"compare() takes planner.geometry.Curve objects, got {type(c).__name__}")
        energy = bending_energy(c)
        rows.append(
            FairnessRow(
                label=c.label,
                length=curve_length(c),
                energy=energy,
                reduced=None if ref is None else energy / ref,
                curvature_variation=curvature_variation(c),
                max_abs_curvature=float(np.max(np.abs(c.curvature))),
            )
        )
    return rows


def format_table(rows: Sequence[FairnessRow]) -> str:
    """Fixed-width text table of :func:`compare` rows: curve, length, energy, reduced,
    int kappa'^2 ds, max |kappa| ("-" for a missing reduced value)."""
    header = ("curve", "length", "energy", "reduced", "curv. variation", "max |kappa|")
    body = [
        (
            r.label or f"curve {i + 1}",
            f"{r.length:.4f}",
            f"{r.energy:.6g}",
            "-" if r.reduced is None else f"{r.reduced:.5f}",
            f"{r.curvature_variation:.4g}",
            f"{r.max_abs_curvature:.6g}",
        )
        for i, r in enumerate(rows)
    ]
    widths = [max(len(line[j]) for line in [header, *body]) for j in range(len(header))]

    def fmt(line: tuple[str, ...]) -> str:
        return "  ".join(cell.ljust(w) if j == 0 else cell.rjust(w) for j, (cell, w) in enumerate(zip(line, widths)))

    return "\n".join([fmt(header), "  ".join("-" * w for w in widths), *map(fmt, body)])
