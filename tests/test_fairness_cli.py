"""``wireplan fairness`` end to end through planner.cli.main.

References: seed 000's printed Bézier rows (Tables 2 and 3 reproduce with the stated
distances; Table 1 does not, see docs/table1_bezier.md), scipy.integrate.quad of the
hand-written Bernstein form of κ²|x'|, and the semicircle's closed form π/75.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from planner.cli import main


def quad_energy(start, end, d):
    """∫κ² ds of the BZ curve between poses (x, y, heading in degrees), by scipy quad."""
    (x0, y0, h0), (x1, y1, h1) = start, end
    t0 = np.array([math.cos(math.radians(h0)), math.sin(math.radians(h0))])
    t1 = np.array([math.cos(math.radians(h1)), math.sin(math.radians(h1))])
    p = np.array([[x0, y0], np.array([x0, y0]) + d * t0, np.array([x1, y1]) - d * t1, [x1, y1]])

    def f(t):
        d1 = 3 * ((1 - t) ** 2 * (p[1] - p[0]) + 2 * t * (1 - t) * (p[2] - p[1]) + t**2 * (p[3] - p[2]))
        d2 = 6 * ((1 - t) * (p[2] - 2 * p[1] + p[0]) + t * (p[3] - 2 * p[2] + p[1]))
        return (d1[0] * d2[1] - d1[1] * d2[0]) ** 2 / math.hypot(*d1) ** 5

    return quad(f, 0, 1, epsabs=0, epsrel=1e-12, limit=200)[0]


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


# seed 000: Task 2 (clockwise -60/+60 deg -> headings +60/-60), Task 3 (-60, -60)
@pytest.mark.parametrize(
    "start, end, printed",
    [
        ((0, 0, 60), (150, 0, -60), {67: 0.0241, 80: 0.0246, 120: 0.0408}),
        ((0, 0, -60), (150, 150, -60), {120: 0.2080, 150: 0.2092, 180: 0.2173}),
    ],
)
def test_json_reproduces_seed_bezier_rows(start, end, printed, capsys):
    argv = [
        "fairness",
        "--start",
        ",".join(map(str, start)),
        "--end",
        ",".join(map(str, end)),
        "--bezier",
        *map(str, printed),
        "--json",
    ]
    code, out, err = run(argv, capsys)
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["start"]["heading_deg"] == pytest.approx(start[2])
    rows = data["curves"]
    assert [r["label"] for r in rows] == [f"BZ {d:g}" for d in printed]
    for row, (d, value) in zip(rows, printed.items()):
        assert row["energy"] == pytest.approx(quad_energy(start, end, d), rel=1e-10)
        assert round(row["energy"], 4) == value


def test_table_plot_and_cbs_row_for_task1(tmp_path, capsys):
    plot = tmp_path / "task1.png"
    code, out, err = run(
        ["fairness", "--start", "0,0,90", "--end", "150,0,-90", "--bezier", "110", "120", "--cbs", "--plot", str(plot)],
        capsys,
    )
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["curve", "length", "energy"]
    body = {
        line.split()[0] + (" " + line.split()[1] if line.startswith("BZ") else ""): line.split() for line in lines[2:]
    }
    assert set(body) == {"BZ 110", "BZ 120", "CBS"}
    # stated distances (not the printed Table 1 row, docs/table1_bezier.md)
    assert float(body["BZ 110"][3]) == pytest.approx(quad_energy((0, 0, 90), (150, 0, -90), 110), rel=1e-5)
    # CBS between these poses is the semicircle of diameter 150: E = pi/75, L = 75 pi
    assert float(body["CBS"][1]) == pytest.approx(75 * math.pi, abs=5e-4)
    assert float(body["CBS"][2]) == pytest.approx(math.pi / 75, rel=1e-5)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--bezier", "0"], "d1"),
        (["--bezier", "-5"], "d1"),
        ([], "nothing to compare"),
    ],
)
def test_user_errors_are_one_line(argv, fragment, capsys):
    code, out, err = run(["fairness", "--start", "0,0,90", "--end", "150,0,-90", *argv], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err


def test_bad_pose_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["fairness", "--start", "0,0", "--end", "150,0,-90", "--bezier", "1"])
    assert info.value.code == 2
    assert "X,Y,DEG" in capsys.readouterr().err


def test_unwritable_plot_is_one_line(tmp_path, capsys):
    target = tmp_path / "no-such-folder" / "plot.png"
    code, out, err = run(
        ["fairness", "--start", "0,0,90", "--end", "150,0,-90", "--bezier", "110", "--plot", str(target)], capsys
    )
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and str(target) in err and "Traceback" not in err
