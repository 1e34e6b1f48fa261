"""The design input of the hot-blade job: a mesh or stations of design points, and its section profiles.

Frame and units (HB conventions): the block frame, mm and radians CCW from +x; the block's footprint
is [0, Bx] × [0, By] in x-y, and the section at feed f is the design cut by the plane z_block = f.

* :func:`load_design_mesh` reads an STL, OBJ or PLY design surface (block frame, mm).
* :func:`section_polylines` / :func:`section_profiles`: the design's sections at the given feeds,
  clipped to the footprint, each one piece running from the footprint's boundary to its boundary,
  oriented by one rule (:func:`forward`: from the end of smaller x to the end of larger x; ends
  at the same x, within ``edge_tolerance``, from smaller to larger y). The "left"/"right" part side
  of the configs refers to this direction.
  A profile is the least-squares cubic B-spline (:class:`planner.curves.bspline.BSpline`) of the
  section polyline, sampled uniformly along it (every ``spacing / 2`` or finer, parameter = the
  polyline's arc length), with knots every ``knot_step`` mm of arc length (default: 4 mean segments
  of the polyline, at least 2·spacing; the two end spans twice as long, where the fit has data on one
  side only): a mesh's section is piecewise linear, with a kink at every facet, and a fit over a few
  facets averages them out where an interpolating spline would turn at each (its curvature would be
  noise). On a sheet known in closed form (the tests) the fitted profile stays within the mesh's
  chord error of the designed surface, and its ends within that of the polyline's ends on the
  footprint's boundary (the fit does not pin them, which bends its end spans: curvature errors
  of 13 % there instead of 4 %); features shorter than the knot spacing are smoothed, which a
  blade (its smallest bending radius is tens of mm) could not cut anyway. The profile is sampled at
  equal steps of arc length ``spacing`` or just under, with the spline's exact headings and curvatures.
* :class:`Station`, :func:`station_profiles`, :func:`stations_mesh`: the input without CAD. Each
  station is a feed and design points in x-y; its profile is the CBS curve through them
  (:func:`planner.cbs.solve`); :func:`stations_mesh` lofts the profiles into a design mesh (corresponding
  points at equal normalised arc length, joined across the stations by a natural cubic spline in f),
  so both inputs reach the rest of the job as a mesh, sliced by :func:`section_profiles`.
* :func:`offset_profile`: the normal offset of a profile (the kerf), refused where it would cusp.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline as ScipyBSpline
from scipy.interpolate import CubicSpline, make_lsq_spline

from planner import cbs, validate
from planner.curves.bspline import BSpline
from planner.errors import InfeasibleError, InputError
from planner.geometry import Curve, ParametricCurve, arc_length_parametric, parametric_curvature
from planner.jobs.hotblade._slice import clip_to_rectangle, plane_sections
from planner.jobs.hotblade._surface import check_mesh, resample_polyline, resample_sections, strip_mesh
from planner.types import FloatArray

#: The mesh formats :func:`load_design_mesh` reads (by suffix).
MESH_SUFFIXES = (".stl", ".obj", ".ply")
#: Default sample spacing of the profiles and feed step of a lofted design, mm.
SPACING = 0.5
#: Default distance within which a section's end counts as on the footprint's boundary, mm.
EDGE_TOLERANCE = 1e-3
#: Default knot spacing of a section's spline, in mean segments of the section polyline.
KNOT_SEGMENTS = 4.0
#: Exceptions trimesh's readers raise on a malformed file (beside OSError for an unreadable one).
_PARSE_ERRORS = (ValueError, KeyError, IndexError, TypeError, AttributeError, EOFError, UnicodeDecodeError)


def _range(name: str, feed_range: tuple[float, float]) -> tuple[float, float]:
    lo, hi = (validate.number(f"{name}[{i}]", v, kind="feed") for i, v in enumerate(feed_range))
    if lo > hi:
        raise InputError(f"{name} must be (low, high) with low <= high, got ({lo:g}, {hi:g})")
    return lo, hi


def check_spans(mesh: trimesh.Trimesh, feed_range: tuple[float, float], name: str = "the design mesh") -> None:
    """Refuse a mesh whose z extent does not cover ``feed_range`` (mm): some sections would be missing."""
    lo, hi = _range("feed_range", feed_range)
    z = np.asarray(mesh.vertices, dtype=np.float64)[:, 2]
    if float(z.min()) > lo or float(z.max()) < hi:
        raise InputError(
            f"{name} spans z_block from {float(z.min()):g} to {float(z.max()):g} mm, not the feed range "
            f"[{lo:g}, {hi:g}] mm: it must cover every section cut"
        )


def load_design_mesh(path: str | os.PathLike[str], feed_range: tuple[float, float]) -> trimesh.Trimesh:
    """The design surface read from ``path`` (STL, OBJ or PLY, block frame, mm), vertices merged and
    degenerate triangles dropped. Raises :class:`InputError` (one line) for a missing or unreadable
    file, a mesh without triangles or with non-finite vertices, and one whose z extent does not cover
    ``feed_range`` (the block's feeds, mm)."""
    target = Path(path)
    if target.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(f"design mesh {str(target)!r}: use one of {', '.join(MESH_SUFFIXES)}")
    if not target.is_file():
        raise InputError(f"design mesh {str(target)!r} does not exist or is not a file")
    try:
        loaded = trimesh.load(target, force="mesh", process=True, validate=True)
    except OSError as exc:
        raise InputError(f"cannot read design mesh {str(target)!r}: {exc.strerror or exc}") from exc
    except _PARSE_ERRORS as exc:
        raise InputError(f"design mesh {str(target)!r} is not a readable {target.suffix[1:].upper()} file") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise InputError(f"design mesh {str(target)!r} has no triangles (empty or not a mesh file)")
    if not np.isfinite(loaded.vertices).all():
        raise InputError(f"design mesh {str(target)!r} has vertices that are not finite")
    check_spans(loaded, feed_range, f"design mesh {str(target)!r}")
    return loaded


def forward(start: FloatArray, end: FloatArray, tolerance: float) -> bool:
    """Whether a profile from ``start`` to ``end`` (x, y) runs the way of the rule: toward larger x, or,
    with both ends at the same x (within ``tolerance``), toward larger y."""
    dx = float(end[0] - start[0])
    return dx > 0.0 if abs(dx) > tolerance else float(end[1] - start[1]) >= 0.0


def _footprint(footprint: tuple[float, float]) -> tuple[float, float]:
    bx, by = (validate.number(f"footprint[{i}]", v, positive=True, kind="length") for i, v in enumerate(footprint))
    return bx, by


def _feeds(feeds: ArrayLike) -> FloatArray:
    f = np.atleast_1d(validate.array("feeds", feeds))
    if f.ndim != 1 or not len(f):
        raise InputError(f"feeds must be a non-empty list of feed positions (mm), got shape {f.shape}")
    return f


def _named(feeds: list[float]) -> str:
    shown = ", ".join(f"{f:g}" for f in feeds[:6])
    return f"feed {shown} mm" if len(feeds) == 1 else f"feeds {shown}{', …' if len(feeds) > 6 else ''} mm"


def section_polylines(
    mesh: trimesh.Trimesh,
    feeds: ArrayLike,
    footprint: tuple[float, float],
    *,
    edge_tolerance: float = EDGE_TOLERANCE,
) -> list[FloatArray]:
    """The sections of ``mesh`` by the planes z_block = f for each of ``feeds`` (mm), clipped to the
    ``footprint`` (Bx, By) and oriented by :func:`forward`: each an (n, 2) polyline of the mesh's own
    section points (mm). Raises :class:`InputError`, naming the feeds, where a section is empty inside
    the footprint, splits into several pieces, is a closed loop, or ends inside the footprint
    (farther than ``edge_tolerance`` from its boundary)."""
    mesh = check_mesh("mesh", mesh)
    f = _feeds(feeds)
    bx, by = _footprint(footprint)
    tol = validate.number("edge_tolerance", edge_tolerance, positive=True, kind="length")
    clean = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True, validate=True)
    problems: dict[str, list[float]] = {}
    out = []
    for feed, chains in zip(f.tolist(), plane_sections(clean, f)):
        pieces = []
        for points, closed in chains:
            if closed:  # start the loop outside the footprint, if it leaves it, so no piece wraps round
                x, y = points[:, 0], points[:, 1]
                outside = np.flatnonzero((x < 0) | (x > bx) | (y < 0) | (y > by))
                if not outside.size:
                    problems.setdefault("is a closed loop inside the footprint", []).append(feed)
                    continue
                points = np.vstack([points[outside[0] : -1], points[: outside[0] + 1]])
            pieces.extend(clip_to_rectangle(points, bx, by))
        if len(pieces) != 1:
            kind = "is empty inside the footprint" if not pieces else "splits into several pieces inside the footprint"
            problems.setdefault(kind, []).append(feed)
            continue
        piece = pieces[0]
        inside = [min(p[0], bx - p[0], p[1], by - p[1]) > tol for p in (piece[0], piece[-1])]
        if any(inside):
            problems.setdefault("ends inside the footprint, not on its boundary", []).append(feed)
            continue
        out.append(piece if forward(piece[0], piece[-1], tol) else piece[::-1].copy())
    if problems:
        kind, where = next(iter(problems.items()))
        raise InputError(
            f"the design's section {kind} at {_named(where)}: a design surface must cross the block's "
            f"footprint [0, {bx:g}] x [0, {by:g}] mm in one piece at every feed"
        )
    return out


def _profile(points: FloatArray, step: float, knot_step: float | None, label: str) -> Curve:
    """The least-squares cubic B-spline of the polyline ``points`` (see the module doc), sampled every
    ``step`` or just under (equal steps of arc length to the accuracy of its linear interpolation
    between the data points)."""
    seg = np.hypot(*np.diff(points, axis=0).T)
    length = float(seg.sum())
    knots_every = max(2.0 * step, KNOT_SEGMENTS * length / len(seg)) if knot_step is None else knot_step
    data = resample_polyline(points, max(4, math.ceil(2.0 * length / min(step, knots_every)) + 1))
    u = np.linspace(0.0, length, len(data))
    inner = np.linspace(0.0, length, max(2, math.ceil(length / knots_every) + 1))[2:-2]  # end spans: 2 steps
    knots = np.concatenate([[0.0] * 4, inner, [length] * 4])
    fit = make_lsq_spline(u, data, knots, k=3)
    fast = _Compiled(fit)
    table = _normalised(fast, u)
    t = np.interp(np.linspace(0.0, 1.0, max(2, math.ceil(length / step) + 1)), *table)
    d1, d2 = fast.derivative(t, 1), fast.derivative(t, 2)
    xy = fast.evaluate(t)
    return Curve(
        s=arc_length_parametric(fast, t),
        x=xy[:, 0],
        y=xy[:, 1],
        heading=np.unwrap(np.arctan2(d1[:, 1], d1[:, 0])),
        curvature=parametric_curvature(d1, d2),
        label=label,
        source=BSpline(fit.c, order=4, knots=knots),
        parameter=t,
    )


class _Compiled:
    """A profile's cubic B-spline (scipy's, from the least squares) as a
    :class:`~planner.geometry.ParametricCurve` evaluated by scipy's compiled de Boor recursion: the
    arc-length tables of a profile evaluate its derivative at thousands of Gauss nodes. The same
    spline as the profile's :class:`~planner.curves.bspline.BSpline` source (its control points and
    knots), to rounding."""

    def __init__(self, spline: ScipyBSpline):
        self.spline = spline

    @property
    def domain(self) -> tuple[float, float]:
        k, knots = self.spline.k, self.spline.t
        return (float(knots[k]), float(knots[-k - 1]))

    @property
    def breakpoints(self) -> FloatArray:
        return np.unique(self.spline.t)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        return np.asarray(self.spline(np.asarray(t, dtype=np.float64)), dtype=np.float64)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        return np.asarray(self.spline(np.asarray(t, dtype=np.float64), nu=order), dtype=np.float64)


def _normalised(spline: ParametricCurve, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(normalised arc length, parameter) at the parameters ``t``."""
    s = arc_length_parametric(spline, t)
    return s / s[-1], t


def section_profiles(
    mesh: trimesh.Trimesh,
    feeds: ArrayLike,
    footprint: tuple[float, float],
    *,
    spacing: float = SPACING,
    knot_step: float | None = None,
    edge_tolerance: float = EDGE_TOLERANCE,
) -> list[Curve]:
    """The design's section profiles at ``feeds`` (mm): :func:`section_polylines`, each made a smooth
    :class:`Curve` (see the module doc; ``knot_step`` the spline's knot spacing, mm, default by the
    rule there) sampled at equal arc-length steps of ``spacing`` (mm) or just under, labelled
    ``"section z=<f> mm"``."""
    step = validate.number("spacing", spacing, positive=True, kind="length")
    every = None if knot_step is None else validate.number("knot_step", knot_step, positive=True, kind="length")
    polylines = section_polylines(mesh, feeds, footprint, edge_tolerance=edge_tolerance)
    return [
        _profile(poly, step, every, f"section z={feed:g} mm") for feed, poly in zip(_feeds(feeds).tolist(), polylines)
    ]


@dataclass(frozen=True)
class Station:
    """Design points of one section without CAD: at feed ``feed`` (mm, z_block), the points ``points``
    ((n, 2) x-y of the block frame, mm, in the order the profile passes them; n >= 2) and optional end
    headings (radians CCW from +x, in that order's direction of travel)."""

    feed: float
    points: ArrayLike
    start_heading: float | None = None
    end_heading: float | None = None


def station_profiles(stations: Sequence[Station], *, spacing: float = SPACING) -> list[Curve]:
    """The CBS profile (:func:`planner.cbs.solve`) through each station's points, oriented by
    :func:`forward` (a station given the other way round is reversed, its headings turned by pi), and
    resampled at equal arc-length steps of at most ``spacing`` (mm). The feeds must increase."""
    step = validate.number("spacing", spacing, positive=True, kind="length")
    items = list(stations)
    for i, st in enumerate(items):
        if not isinstance(st, Station):
            raise InputError(f"stations[{i}] must be a Station, got {type(st).__name__}")
    feeds = np.array([validate.number(f"stations[{i}].feed", st.feed, kind="feed") for i, st in enumerate(items)])
    if len(items) and (np.diff(feeds) <= 0.0).any():
        raise InputError(f"station feeds must be strictly increasing, got {np.array2string(feeds, threshold=8)}")
    out = []
    for i, st in enumerate(items):
        pts = validate.points(f"stations[{i}].points", st.points)
        h0, h1 = st.start_heading, st.end_heading
        if not forward(pts[0], pts[-1], 1e-9 * max(1.0, float(np.abs(pts).max()))):
            pts = pts[::-1].copy()
            h0, h1 = (None if h1 is None else h1 + math.pi), (None if h0 is None else h0 + math.pi)
        curve = cbs.solve(pts, start_heading=h0, end_heading=h1, label=f"station z={st.feed:g} mm")
        out.append(curve.resample(step=step))
    return out


def stations_mesh(
    stations: Sequence[Station], *, spacing: float = SPACING, feed_step: float = SPACING
) -> trimesh.Trimesh:
    """The design mesh lofted through the :func:`station_profiles` (at least 2 stations): every profile
    resampled to the same count by normalised arc length, each corresponding point carried from
    station to station by a natural cubic spline in f, and the lofted sections, at most ``feed_step``
    (mm) apart and including the stations, joined by strips of triangles
    (:func:`~planner.jobs.hotblade._surface.strip_mesh`). It spans the first to the last station's feed."""
    df = validate.number("feed_step", feed_step, positive=True, kind="length")
    items = list(stations)
    profiles = station_profiles(items, spacing=spacing)
    if len(profiles) < 2:
        raise InputError(f"a design from stations needs at least 2 stations, got {len(profiles)}")
    feeds = np.array([st.feed for st in items], dtype=float)
    rows = resample_sections(profiles)
    parts = [np.linspace(a, b, max(1, math.ceil((b - a) / df)) + 1)[:-1] for a, b in zip(feeds[:-1], feeds[1:])]
    dense = np.concatenate([*parts, feeds[-1:]])
    return strip_mesh(dense, CubicSpline(feeds, rows, axis=0, bc_type="natural")(dense))


def offset_profile(curve: Curve, distance: float, side: str) -> Curve:
    """The normal offset of the planar ``curve`` by ``distance`` (>= 0, its length unit) toward its
    ``side`` ("left" or "right" of its direction of travel): x + σ d n with n = (−sin θ, cos θ) the left
    normal and σ = +1 (left) or −1 (right); same headings, curvature κ / (1 − σ d κ), arc length
    ∫ (1 − σ d κ) ds (trapezoids: exact for curvature linear between samples). One sample per sample of
    ``curve``. Raises :class:`InfeasibleError` when ``distance`` reaches (to 1e-9) the smallest radius of
    curvature on that side at the samples: the offset would cusp there. (A curve that comes back within
    2·distance of itself elsewhere would self-intersect: not checked.)"""
    if not isinstance(curve, Curve):
        raise InputError(f"curve must be a planner.geometry.Curve, got {type(curve).__name__}")
    d = validate.number("distance", distance, low=0.0, kind="length")
    sigma = 1.0 if validate.choice("side", side, ("left", "right")) == "left" else -1.0
    kappa = np.asarray(curve.curvature, dtype=np.float64)
    bend = sigma * d * kappa
    worst = int(np.argmax(bend))
    if bend[worst] >= 1.0 - 1e-9:
        raise InfeasibleError(
            f"an offset of {d:g} toward the {side} of {curve.label or 'the profile'} would cusp: its smallest "
            f"radius of curvature on that side is {1.0 / abs(float(kappa[worst])):g} (at s = {float(curve.s[worst]):g})"
        )
    factor = 1.0 - bend
    s = curve.s[0] + np.concatenate([[0.0], np.cumsum(0.5 * (factor[1:] + factor[:-1]) * np.diff(curve.s))])
    shift = sigma * d
    return Curve(
        s=s,
        x=curve.x - shift * np.sin(curve.heading),
        y=curve.y + shift * np.cos(curve.heading),
        heading=np.array(curve.heading),
        curvature=kappa / factor,
        closed=curve.closed,
        label=f"{curve.label} offset {d:g} {side}".strip(),
    )


__all__ = [
    "EDGE_TOLERANCE",
    "MESH_SUFFIXES",
    "SPACING",
    "Station",
    "check_spans",
    "forward",
    "load_design_mesh",
    "offset_profile",
    "section_polylines",
    "section_profiles",
    "station_profiles",
    "stations_mesh",
]
