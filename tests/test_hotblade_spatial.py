"""The hot blade in space: its stiffnesses, the lateral-torsional check, the shipped cell.

References: the St Venant torsion series of a rectangle (Timoshenko & Goodier §109), summed
here; the closed-form sideways buckling of a pure-bending arc of an anisotropic strip
(``_arc_critical`` of tests/test_rod3d_closed_forms.py: the out-of-plane Euler–Lagrange
equations' determinant), reached through the job's own check; and ``rod3d.solve`` lifting
each GNB blade on its own, against the job's continuation.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import hotblade_cells as hc
import numpy as np
import pytest
from test_rod3d_closed_forms import _arc_critical

from planner import gnb, rod3d
from planner.config import HotBladeSpec, load_config, load_config_text
from planner.errors import InfeasibleError
from planner.geometry import Pose
from planner.jobs.hotblade import plan_hotblade
from planner.jobs.hotblade import summary as hotblade_summary
from planner.jobs.hotblade._plan import _in_space
from planner.jobs.hotblade._spatial import in_space, stiffnesses, weight
from planner.rod3d import Pose3

SHIPPED = load_config(hc.SHIPPED)


def _series_torsion(w: float, t: float) -> float:
    """J/(w t³/3) of a w × t rectangle by the series (n odd, to convergence)."""
    s = sum(math.tanh(n * math.pi * w / (2.0 * t)) / n**5 for n in range(1, 400, 2))
    return 1.0 - 192.0 / math.pi**5 * (t / w) * s


def test_the_strip_stiffnesses_are_the_thin_rectangles():
    b = SHIPPED.hotblade
    E, w, t = b.youngs_modulus, b.width, b.thickness
    assert b.shear_modulus == pytest.approx(E / (2.0 * 1.29), rel=1e-12)  # the shipped ν = 0.29
    assert b.stiff_bending_stiffness == pytest.approx(E * t * w**3 / 12.0, rel=1e-12)
    assert b.stiff_bending_stiffness / b.bending_stiffness == pytest.approx((w / t) ** 2, rel=1e-12)
    for ratio in (0.0385, 0.1, 0.3):
        spec = dataclasses.replace(b, thickness=ratio * w)
        exact = spec.shear_modulus * w * spec.thickness**3 / 3.0 * _series_torsion(w, spec.thickness)
        assert spec.torsional_stiffness == pytest.approx(exact, rel=1e-4)
    assert b.weight_per_length == pytest.approx(7850.0 * 13e-3 * 0.5e-3 * 9.81 * 1e-3, rel=1e-12)  # N/mm
    assert stiffnesses(b) == {
        "EI_y": b.stiff_bending_stiffness,
        "EI_z": b.bending_stiffness,
        "GJ": b.torsional_stiffness,
    }
    assert weight(b).tolist() == [0.0, 0.0, -b.weight_per_length]


def _strip(width: float, thickness: float) -> HotBladeSpec:
    """A weightless steel strip, 100 mm long (the arcs' closed form has no load)."""
    return HotBladeSpec(
        length=100.0,
        width=width,
        thickness=thickness,
        youngs_modulus=200000.0,
        yield_strain=0.006,
        density=0.0,
        kerf=0.5,
        shear_modulus=200000.0 / 2.58,
    )


def _arc(spec: HotBladeSpec, alpha: float) -> gnb.GNBResult:
    """The planar arc of turning α (pure bending) between clamps at its ends."""
    L = spec.length
    rho = L / alpha
    a, b = Pose(0.0, 0.0, 0.0), Pose(rho * math.sin(alpha), rho * (1 - math.cos(alpha)), alpha)
    winding = round((alpha - gnb.chord_turning(a, b)) / (2 * math.pi))
    return gnb.solve(a, b, L, EI=spec.bending_stiffness, winding=winding)


@pytest.mark.parametrize("width", [1.5, 3.0])
def test_an_arc_of_the_strip_buckles_sideways_at_the_closed_form_turning(width: float):
    """Through the job's check: the strip's (w/t)² anisotropy and its GJ, the arc planar-stable
    throughout, the spatial margin's sign change (bisection) at the closed form's turning."""
    spec = _strip(width, 1.0)
    alpha = _arc_critical((width / 1.0) ** 2, spec.torsional_stiffness / spec.bending_stiffness)

    def check(a: float):
        arc = _arc(spec, a)
        assert arc.stable
        return in_space(spec, [arc], ["arc"], [0.0], [0])

    lo, hi = 0.98 * alpha, 1.02 * alpha
    assert check(lo).blades[0].stable and check(hi).blades[0].stability_verdict == "unstable"
    assert check(hi).mode == "lateral-torsional"
    for _ in range(22):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if check(mid).margins[0] > 0.0 else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(alpha, rel=1e-5)


@pytest.fixture(scope="module")
def shipped():
    return plan_hotblade(SHIPPED)


def test_the_shipped_cell_is_stable_in_space_and_the_summary_says_so(shipped):
    plan = shipped
    space = plan.spatial
    assert len(space.blades) == 201 + 200 + 40  # stations, between them, approach and exit
    assert all(b.stable for b in space.blades) and space.margins.min() > 0.0
    # the spatial check contains the planar one: never above GNB's margin beyond their errors
    assert np.all(space.margins <= space.planar + space.errors + 1e-6)
    h = hotblade_summary(plan)["hotblade"]
    assert (
        h["min_spatial_stability_margin"] == pytest.approx(space.margins.min())
        and h["min_spatial_stability_margin"] > 0
    )
    assert h["least_margin_mode"] in ("in-plane", "lateral-torsional") and h["blades_checked_in_space"] == 441
    assert h["spatial_least_at"] == space.names[space.least] and h["spatial_stability_error"] >= 0.0
    assert h["torsional_stiffness_Nmm2"] == pytest.approx(SHIPPED.hotblade.torsional_stiffness)
    assert h["stability_checks"].startswith("in the plane (GNB) and in space")
    assert [c.spatial_margin for c in plan.sections] == pytest.approx(
        [m for m, k in zip(space.margins, space.names) if not k.startswith(("the approach", "the exit"))]
    )


def test_the_continuation_is_each_blade_lifted_on_its_own(shipped):
    """The job's cheap route (warm from the blade before) against ``rod3d.solve(guess=GNB)``."""
    b = SHIPPED.hotblade
    for st in shipped.stations[::50]:
        alone = rod3d.solve(
            Pose3.from_planar(st.shape.start),
            Pose3.from_planar(st.shape.end),
            b.length,
            **stiffnesses(b),
            gravity=weight(b),
            guess=st.shape,
        )
        assert st.spatial_margin == pytest.approx(alone.stability_margin, rel=1e-6)
        assert np.abs(st.spatial.positions - alone.positions).max() <= 1e-6 * b.length
        assert st.spatial.z.min() < 0.0  # the weight, along the width, sags the blade out of the plane


def test_the_shear_modulus_is_given_or_from_poissons_ratio_default_spring_steel(tmp_path):
    design = hc.cuttable_design(tmp_path / "none.stl", 4.0)
    text = hc.cell_text(design, depth=4.0)
    line = "poissons_ratio = 0.29"
    assert line in text
    E = 200000.0
    for replacement, G in (("", E / 2.58), ("shear_modulus = 80000.0", 80000.0), ("poissons_ratio = 0.3", E / 2.6)):
        blade = load_config_text(text.replace(line, replacement), "cell.toml").hotblade
        assert blade.shear_modulus == pytest.approx(G, rel=1e-12)


def test_blades_stable_in_the_plane_and_not_in_space_are_refused_naming_the_stations():
    """The plan's check on a feed of arcs of the strip turning through the closed-form
    threshold: the stations whose blade (or the blade between them) buckles sideways are named."""
    spec = _strip(1.5, 1.0)
    alpha = _arc_critical(2.25, spec.torsional_stiffness / spec.bending_stiffness)
    stations = [_arc(spec, alpha * (0.91 + 0.04 * k)) for k in range(6)]
    between = [(k + 0.5, np.zeros((2, 2)), k, _arc(spec, alpha * (0.93 + 0.04 * k))) for k in range(5)]
    assert all(w.stable for w in stations) and all(b[3].stable for b in between)
    cell = SimpleNamespace(blade=spec, job=SimpleNamespace(feed_step=1.0))
    names = [f"station {k} (feed {k} mm)" for k in range(6)]
    feeds = np.arange(6.0)
    with pytest.raises(InfeasibleError) as info:
        _in_space(cell, (np.zeros(0), []), (feeds, stations), between, (np.zeros(0), []), names)
    message = str(info.value)
    assert "buckles sideways" in message and "stations 2–5 (of 0–5, every 1 mm of feed)" in message
    assert "unstable in space at station 5" in message and "\n" not in message
    # the same feed stopping short of the threshold passes
    check = _in_space(cell, (np.zeros(0), []), (feeds[:3], stations[:3]), between[:2], (np.zeros(0), []), names)
    assert check.margins.min() > 0.0 and len(check.blades) == 5
