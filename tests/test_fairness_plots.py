"""Plots (PNG files) and the comparison table."""

import math

import matplotlib.image as mpimg
import pytest

from planner import plots
from planner.curves import fairness as F
from planner.curves.bezier import cubic_between
from planner.geometry import Pose


@pytest.fixture
def curves():
    return [
        cubic_between(Pose(0, 0, math.radians(60)), Pose(150, 0, math.radians(-60)), d, d).to_curve(
            101, label=f"BZ {d}"
        )
        for d in (67, 80, 120)
    ]


@pytest.mark.parametrize("fn", [plots.plot_curves, plots.plot_curvature, plots.plot_comparison])
def test_plots_write_png(tmp_path, curves, fn):
    path = tmp_path / f"{fn.__name__}.png"
    assert fn(curves, path, title="Task 2") == path
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mpimg.imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert img[..., :3].std() > 0.05  # something was drawn


def test_plot_errors(tmp_path):
    with pytest.raises(ValueError, match="empty"):
        plots.plot_curves([], tmp_path / "x.png")
    with pytest.raises(TypeError, match="Curve"):
        plots.plot_curvature([object()], tmp_path / "x.png")


def test_format_table(curves):
    rows = F.compare(curves, reference=0.02418)
    text = F.format_table(rows)
    lines = text.splitlines()
    assert lines[0].split()[:4] == ["curve", "length", "energy", "reduced"]
    assert len(lines) == 2 + len(curves)
    assert lines[2].startswith("BZ 67") and "0.0241457" in lines[2]
    assert F.format_table(F.compare(curves[:1])).splitlines()[2].split()[4] == "-"
