"""Export: CSV round trip, SVG well-formed with one path per curve, DXF read back by ezdxf."""

from __future__ import annotations

import builtins
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from planner.curves import export
from planner.curves.bspline import NURBS
from planner.curves.rational import circular_arc
from planner.curves.synthesis import spline_curve
from planner.geometry import Curve, curve_from_parametric

SVG_NS = "{http://www.w3.org/2000/svg}"


def sample_curves():
    arc = circular_arc((0.0, 0.0), 2.0, 0.0, math.pi / 2).to_curve(101, label="arc")
    phi = 2 * np.pi * np.arange(8) / 8
    closed = spline_curve(3 * np.cos(phi), 2 * np.sin(phi), samples=200, label="oval")
    plain = Curve(
        s=np.array([0.0, 1.0, 2.0]),
        x=np.array([0.0, 1.0, 2.0]),
        y=np.zeros(3),
        heading=np.zeros(3),
        curvature=np.zeros(3),
        label="line",
    )
    return arc, closed, plain


def test_csv_round_trip(tmp_path):
    for c in sample_curves():
        p = tmp_path / f"{c.label}.csv"
        text = export.to_csv(c, p)
        assert text.splitlines()[0] == "s,x,y,heading,curvature"
        back = export.read_csv(p, closed=c.closed)
        for name in export.CSV_COLUMNS:
            np.testing.assert_array_equal(getattr(back, name), getattr(c, name))
        assert back.closed == c.closed and back.label == c.label


def test_csv_bad_file(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="header"):
        export.read_csv(p)
    p.write_text("s,x,y,heading,curvature\n0,0,0,0,zero\n")
    with pytest.raises(ValueError, match=":2: not a number"):
        export.read_csv(p)


def test_svg_is_well_formed_with_a_path_per_curve(tmp_path):
    curves = sample_curves()
    p = tmp_path / "all.svg"
    export.to_svg(curves, p)
    root = ET.parse(p).getroot()
    assert root.tag == f"{SVG_NS}svg"
    paths = root.findall(f"{SVG_NS}path")
    assert [e.get("id") for e in paths] == ["arc", "oval", "line"]
    for e, c in zip(paths, curves):
        d = e.get("d")
        assert d.startswith("M ") and d.count("C ") == len(c.s) - 1
        assert d.endswith("Z") == c.closed


def test_svg_segments_lie_on_the_circle():
    # the Hermite-in-arc-length segments of a sampled circle stay on it to O(h^4)
    arc = circular_arc((0.0, 0.0), 2.0, 0.0, math.pi / 2).to_curve(41)
    text = export.to_svg(arc, margin=0.0)
    d = ET.fromstring(text.split("\n", 1)[1]).find(f"{SVG_NS}path").get("d")
    y_top = float(arc.y.max())
    nums = [float(v) for v in d.replace("M", " ").replace("C", " ").split()]
    pts = np.array(nums).reshape(-1, 2)
    start, segs = pts[0], pts[1:].reshape(-1, 3, 2)
    p0 = np.vstack([start, segs[:-1, 2]])
    u = np.linspace(0, 1, 9)[:, None, None]
    bez = (1 - u) ** 3 * p0 + 3 * u * (1 - u) ** 2 * segs[:, 0] + 3 * u**2 * (1 - u) * segs[:, 1] + u**3 * segs[:, 2]
    r = np.hypot(bez[..., 0], y_top - bez[..., 1])
    assert np.max(np.abs(r - 2.0)) < 1e-5


def test_dxf_read_back(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    arc_pc = circular_arc((0.0, 0.0), 2.0, 0.0, math.pi / 2)
    nurbs = NURBS(
        np.array([[0, 0], [1, 2], [3, 2], [4, 0], [5, -1.0]]),
        np.array([1, 0.8, 1.5, 0.9, 1.0]),
        order=4,
        knots=[0, 0, 0, 0, 0.5, 1, 1, 1, 1],
    )
    curves = [arc_pc.to_curve(50), curve_from_parametric(nurbs, 100), sample_curves()[1]]
    p = export.to_dxf(curves, tmp_path / "out.dxf")
    doc = ezdxf.readfile(p)
    assert doc.units == 4
    ents = list(doc.modelspace())
    assert [e.dxftype() for e in ents] == ["SPLINE", "SPLINE", "LWPOLYLINE"]
    np.testing.assert_allclose(np.array(ents[0].control_points)[:, :2], arc_pc.control_points)
    np.testing.assert_allclose(ents[0].weights, arc_pc.weights)
    np.testing.assert_allclose(ents[1].knots, nurbs.knots)
    np.testing.assert_allclose(ents[1].weights, nurbs.weights)
    # ezdxf's own NURBS evaluation of the written spline reproduces our curve
    t = np.linspace(0, 1, 7)
    theirs = np.array([(v.x, v.y) for v in ents[1].construction_tool().points(t)])
    np.testing.assert_allclose(theirs, nurbs.evaluate(t), atol=1e-9)
    poly = ents[2]
    assert poly.closed
    np.testing.assert_allclose(np.array(poly.get_points("xy")), curves[2].points)


def test_dxf_missing_dependency_is_a_clear_error(tmp_path, monkeypatch):
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "ezdxf":
            raise ImportError("No module named 'ezdxf'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(export.MissingDependencyError, match=r"wireplan\[dxf\]"):
        export.to_dxf(sample_curves()[0], tmp_path / "x.dxf")


def test_write_dispatch(tmp_path):
    arc = sample_curves()[0]
    assert export.write(arc, tmp_path / "a.csv").read_text().startswith("s,x,y")
    assert "<svg" in export.write([arc], tmp_path / "a.svg").read_text()
    with pytest.raises(ValueError, match="format"):
        export.write(arc, tmp_path / "a.png")
    with pytest.raises(ValueError, match="one curve"):
        export.write(list(sample_curves()), tmp_path / "b.csv")


# --- every curve family -------------------------------------------------------------------


def every_family():
    """One Curve per family (label = family); the parametric ones keep their exact source."""
    from planner import cbs
    from planner.curves import hermite, spline
    from planner.curves.bezier import Bezier, cubic_between
    from planner.curves.bspline import BSpline
    from planner.curves.rational import RationalBezier
    from planner.geometry import Pose

    pts = [(0, 0), (1, 2), (3, 2.5), (4, 0.5), (6, 1)]
    parametric = {
        "bezier": Bezier(pts),
        "bz": cubic_between(Pose(0, 0, math.pi / 2), Pose(150, 0, -math.pi / 2), 110, 110),
        "rational": RationalBezier(pts, [1, 2, 0.5, 1.5, 1]),
        "bspline": BSpline(pts, order=3),
        "nurbs": NURBS(pts, [1, 2, 0.5, 1.5, 1], order=4),
        "hermite": hermite.HermiteSpline(pts, [(1, 0), (1, 1), (0, 1), (1, -1), (1, 0)], knots=[0, 1, 2.5, 3, 4]),
        "spline": spline.cubic_spline(pts),
        "closed spline": spline.cubic_spline(pts, closed=True),
        "arc": circular_arc((0.0, 0.0), 2.0, 0.0, 1.0),
    }
    curves = {name: pc.to_curve(60, label=name) for name, pc in parametric.items()}
    curves["cbs"] = cbs.solve(
        np.array([[0.0, 0.0], [60.0, 40.0], [150.0, 0.0]]), start_heading=math.pi / 4, end_heading=-math.pi / 4
    )
    phi = 2 * np.pi * np.arange(8) / 8
    curves["synthesis"] = spline_curve(3 * np.cos(phi), 2 * np.sin(phi), samples=80, label="synthesis")
    return parametric, curves


def test_every_family_exports_to_csv_and_svg(tmp_path):
    _, curves = every_family()
    for name, c in curves.items():
        back = export.read_csv(export.write(c, tmp_path / f"{name}.csv"), closed=c.closed)
        for col in export.CSV_COLUMNS:
            np.testing.assert_array_equal(getattr(back, col), getattr(c, col), err_msg=name)
    root = ET.parse(export.write(list(curves.values()), tmp_path / "all.svg")).getroot()
    paths = root.findall(f"{SVG_NS}path")
    assert len(paths) == len(curves)
    y_top = max(float(c.y.max()) for c in curves.values()) + 0.05 * max(
        float(np.ptp(np.concatenate([c.x for c in curves.values()]))),
        float(np.ptp(np.concatenate([c.y for c in curves.values()]))),
    )
    for e, c in zip(paths, curves.values()):
        nums = np.array(e.get("d").replace("M", " ").replace("C", " ").replace("Z", " ").split(), float)
        ends = np.vstack([nums[:2], nums[2:].reshape(-1, 3, 2)[:, 2]])  # on-curve points of the segments
        expected = np.column_stack([c.x, y_top - c.y])  # SVG's y axis points down
        # six significant digits are written
        assert np.max(np.abs(ends - expected)) <= 1e-5 * (1 + np.max(np.abs(expected))), c.label


def test_every_family_exports_to_dxf_exactly_where_it_can(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    parametric, curves = every_family()
    doc = ezdxf.readfile(export.to_dxf(list(curves.values()), tmp_path / "all.dxf"))
    ents = dict(zip(curves, doc.modelspace()))
    for name, pc in parametric.items():
        assert ents[name].dxftype() == "SPLINE", name
        lo, hi = pc.domain
        t = np.linspace(lo, hi, 13)
        theirs = np.array([(v.x, v.y) for v in ents[name].construction_tool().points(t)])
        scale = 1 + float(np.max(np.abs(pc.evaluate(t))))
        np.testing.assert_allclose(theirs, pc.evaluate(t), atol=1e-9 * scale, err_msg=name)
    for name in ("cbs", "synthesis"):
        assert ents[name].dxftype() == "LWPOLYLINE"
        np.testing.assert_allclose(np.array(ents[name].get_points("xy")), curves[name].points)
        assert ents[name].closed == curves[name].closed


def test_partial_curve_is_not_exported_as_its_whole_source(tmp_path):
    full = circular_arc((0.0, 0.0), 2.0, 0.0, 1.0).to_curve(21)
    part = Curve(
        s=full.s[:11],
        x=full.x[:11],
        y=full.y[:11],
        heading=full.heading[:11],
        curvature=full.curvature[:11],
        source=full.source,
        parameter=full.parameter[:11],
    )
    assert export.spline_form(full) is not None
    assert export.spline_form(part) is None


def test_unwritable_targets_raise_output_error_naming_the_path(tmp_path):
    from planner import plots

    arc = sample_curves()[0]
    target = tmp_path / "missing-folder" / "out"
    writers = {
        "csv": lambda p: export.to_csv(arc, p),
        "svg": lambda p: export.to_svg(arc, p),
        "png": lambda p: plots.plot_curves([arc], p),
    }
    for suffix, write in writers.items():
        with pytest.raises(export.OutputError, match=f"cannot write .*missing-folder.*{suffix}"):
            write(target.with_suffix(f".{suffix}"))
    pytest.importorskip("ezdxf")
    with pytest.raises(export.OutputError, match="missing-folder"):
        export.to_dxf(arc, target.with_suffix(".dxf"))
