"""Export of any :class:`planner.geometry.Curve` to CSV, SVG and DXF.

* CSV: header ``s,x,y,heading,curvature`` then one row per sample (``repr``-exact floats,
  so :func:`read_csv` restores the arrays bit for bit). Units: the curve's length unit,
  heading in radians (CCW from +x, unwrapped), curvature in 1/length.
* SVG: one ``<path>`` per curve made of cubic Bézier segments, the cubic Hermite
  interpolant in arc length between samples (control points at s_i + h/3 along the
  sampled tangents), so the drawn shape is accurate to O(h⁴), not a polyline. SVG's y axis
  points down; coordinates are mirrored (y_svg = y_max - y) so the picture looks as the
  curve does in the plane. The ``viewBox`` is in the curve's length unit.
* DXF (optional extra ``dxf``: ``pip install 'wireplan[dxf]'``, ezdxf imported lazily):
  a curve whose exact ``source`` is a Bézier, rational Bézier, B-spline, NURBS or cubic
  Hermite / interpolating spline (:func:`spline_form`), sampled over the source's whole
  domain, becomes an exact SPLINE entity (control points, weights, knots); any other curve
  (CBS, GNB, synthesis results, plain samples) an LWPOLYLINE of its samples (closed when
  the curve is).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence
from pathlib import Path
from types import ModuleType
from typing import NamedTuple
from xml.sax.saxutils import escape

import numpy as np

from planner.errors import OutputError as OutputError  # raised by every writer here (re-exported)
from planner.errors import WireplanError
from planner.geometry import Curve
from planner.outputs import writing
from planner.types import FloatArray

CSV_COLUMNS = ("s", "x", "y", "heading", "curvature")
FORMATS = ("csv", "svg", "dxf")


class MissingDependencyError(WireplanError):
    """An optional dependency needed for the requested export is not installed."""


def _curves(curves: Curve | Iterable[Curve]) -> list[Curve]:
    items = [curves] if isinstance(curves, Curve) else list(curves)
    if not items or not all(isinstance(c, Curve) for c in items):
        raise ValueError("expected a planner.geometry.Curve or a non-empty sequence of them")
    return items


def to_csv(curve: Curve, path: str | Path | None = None) -> str:
    """CSV text of ``curve`` (columns :data:`CSV_COLUMNS`); also written to ``path`` if given."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in zip(curve.s, curve.x, curve.y, curve.heading, curve.curvature):
        writer.writerow([repr(float(v)) for v in row])
    text = buf.getvalue()
    if path is not None:
        with writing(path):
            Path(path).write_text(text, encoding="utf-8")
    return text


def read_csv(path: str | Path, *, closed: bool = False, label: str = "") -> Curve:
    """Read a CSV written by :func:`to_csv` back into a :class:`Curve`."""
    p = Path(path)
    with p.open(encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != CSV_COLUMNS:
            raise ValueError(f"{p}: expected the header {','.join(CSV_COLUMNS)}, got {header!r}")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            try:
                rows.append([float(v) for v in row])
            except ValueError as exc:
                raise ValueError(f"{p}:{lineno}: not a number in {row!r}") from exc
            if len(row) != len(CSV_COLUMNS):
                raise ValueError(f"{p}:{lineno}: expected {len(CSV_COLUMNS)} values, got {len(row)}")
    s, x, y, heading, curvature = np.array(rows, dtype=float).reshape(-1, len(CSV_COLUMNS)).T
    return Curve(s, x, y, heading, curvature, closed=closed, label=label or p.stem)


def _svg_path(curve: Curve, y_top: float) -> str:
    x, y = curve.x, y_top - curve.y
    tx, ty = np.cos(curve.heading), -np.sin(curve.heading)
    h = np.diff(curve.s) / 3.0
    parts = [f"M {x[0]:.6g} {y[0]:.6g}"]
    for i in range(len(h)):
        parts.append(
            f"C {x[i] + h[i] * tx[i]:.6g} {y[i] + h[i] * ty[i]:.6g} "
            f"{x[i + 1] - h[i] * tx[i + 1]:.6g} {y[i + 1] - h[i] * ty[i + 1]:.6g} "
            f"{x[i + 1]:.6g} {y[i + 1]:.6g}"
        )
    if curve.closed:
        parts.append("Z")
    return " ".join(parts)


def to_svg(
    curves: Curve | Sequence[Curve],
    path: str | Path | None = None,
    *,
    stroke: str = "black",
    stroke_width: float | None = None,
    margin: float = 0.05,
) -> str:
    """SVG document drawing ``curves`` (one ``<path>`` each, ``id`` from the label).

    ``margin`` is a fraction of the larger extent added on every side; ``stroke_width``
    defaults to 0.5 % of it. Written to ``path`` if given.
    """
    items = _curves(curves)
    xs = np.concatenate([c.x for c in items])
    ys = np.concatenate([c.y for c in items])
    extent = max(float(np.ptp(xs)), float(np.ptp(ys)), 1e-12)
    pad = margin * extent
    width, height = float(np.ptp(xs)) + 2 * pad, float(np.ptp(ys)) + 2 * pad
    y_top = float(np.max(ys)) + pad
    x0 = float(np.min(xs)) - pad
    sw = 0.005 * extent if stroke_width is None else stroke_width
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" viewBox="{x0:.6g} 0 {width:.6g} {height:.6g}" '
        f'width="{width:.6g}" height="{height:.6g}">',
    ]
    for k, c in enumerate(items):
        ident = escape(c.label or f"curve{k}", {'"': "&quot;"})
        lines.append(
            f'  <path id="{ident}" d="{_svg_path(c, y_top)}" fill="none" stroke="{escape(stroke)}" '
            f'stroke-width="{sw:.6g}"/>'
        )
    lines.append("</svg>")
    text = "\n".join(lines) + "\n"
    if path is not None:
        with writing(path):
            Path(path).write_text(text, encoding="utf-8")
    return text


def _ezdxf() -> ModuleType:
    try:
        import ezdxf
    except ImportError as exc:
        raise MissingDependencyError(
            "DXF export needs the optional dependency ezdxf; install it with: pip install 'wireplan[dxf]'"
        ) from exc
    return ezdxf


class SplineForm(NamedTuple):
    """A curve as one B-spline (DXF SPLINE data): ``weights`` is ``None`` when polynomial."""

    control_points: FloatArray
    weights: FloatArray | None
    degree: int
    knots: FloatArray


def spline_form(curve: Curve) -> SplineForm | None:
    """The exact (rational) B-spline form of ``curve.source``, or ``None`` if it has none.

    Bézier and rational Bézier curves get the clamped knots (0, …, 0, 1, …, 1); B-splines and
    NURBS keep their knots; a cubic Hermite spline (also :mod:`planner.curves.spline`) is
    written as its Bézier pieces, control points P_i, P_i + h_i P'_i/3, P_{i+1} - h_i P'_{i+1}/3,
    with every interior knot tripled. ``None`` also when the samples cover only part of the
    source's domain.
    """
    from planner.curves.bezier import Bezier
    from planner.curves.bspline import NURBS, BSpline
    from planner.curves.hermite import HermiteSpline
    from planner.curves.rational import RationalBezier

    src = curve.source
    if src is None:
        return None
    if curve.parameter is not None:
        lo, hi = src.domain
        tol = 1e-12 * max(1.0, abs(lo), abs(hi))
        if abs(curve.parameter[0] - lo) > tol or abs(curve.parameter[-1] - hi) > tol:
            return None
    if isinstance(src, (Bezier, RationalBezier)):
        n = src.degree
        knots = np.array([0.0] * (n + 1) + [1.0] * (n + 1))
        return SplineForm(src.control_points, getattr(src, "weights", None), n, knots)
    if isinstance(src, (BSpline, NURBS)):
        return SplineForm(src.control_points, getattr(src, "weights", None), src.degree, src.knots)
    if isinstance(src, HermiteSpline):
        p, m, t = src.points, src.tangents, src.knots
        h = np.diff(t)[:, None] / 3.0
        inner = np.stack([p[:-1] + h * m[:-1], p[1:] - h * m[1:], p[1:]], axis=1).reshape(-1, 2)
        knots = np.concatenate([[t[0]] * 4, np.repeat(t[1:-1], 3), [t[-1]] * 4])
        return SplineForm(np.vstack([p[:1], inner]), None, 3, knots)
    return None


def to_dxf(curves: Curve | Sequence[Curve], path: str | Path, *, layer: str = "PATH", units: str = "mm") -> Path:
    """Write ``curves`` to a DXF file (R2010) at ``path``; returns the path.

    Exact SPLINE entities where :func:`spline_form` gives one, LWPOLYLINE otherwise
    (module docstring). ``units``: "mm", "m", "in" or "unitless" (the DXF $INSUNITS).
    """
    ezdxf = _ezdxf()
    unit_codes = {"unitless": 0, "in": 1, "mm": 4, "m": 6}
    if units not in unit_codes:
        raise ValueError(f"units must be one of {sorted(unit_codes)}, got {units!r}")
    doc = ezdxf.new("R2010")
    doc.units = unit_codes[units]
    msp = doc.modelspace()
    attribs = {"layer": layer}
    for c in _curves(curves):
        form = spline_form(c)
        if form is None:
            msp.add_lwpolyline(c.points.tolist(), format="xy", close=c.closed, dxfattribs=attribs)
        elif form.weights is None:
            msp.add_open_spline(
                form.control_points.tolist(), degree=form.degree, knots=form.knots.tolist(), dxfattribs=attribs
            )
        else:
            msp.add_rational_spline(
                form.control_points.tolist(),
                form.weights.tolist(),
                degree=form.degree,
                knots=form.knots.tolist(),
                dxfattribs=attribs,
            )
    out = Path(path)
    with writing(out):
        doc.saveas(out)
    return out


def write(curve: Curve | Sequence[Curve], path: str | Path, fmt: str | None = None) -> Path:
    """Write to ``path`` in ``fmt`` ("csv", "svg", "dxf"; default from the suffix).

    CSV takes a single curve; SVG and DXF accept several.
    """
    p = Path(path)
    kind = (fmt or p.suffix.lstrip(".")).lower()
    if kind not in FORMATS:
        raise ValueError(f"export format must be one of {FORMATS} (or a path ending in one), got {kind!r}")
    if kind == "csv":
        items = _curves(curve)
        if len(items) != 1:
            raise ValueError(f"CSV export takes one curve, got {len(items)}")
        to_csv(items[0], p)
    elif kind == "svg":
        to_svg(curve, p)
    else:
        to_dxf(curve, p)
    return p
