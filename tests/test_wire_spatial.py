"""The wire job's stability check in space (a round wire as a Kirchhoff rod).

With a shear modulus (or Poisson's ratio) in ``[wire]`` every planned step's planar
equilibrium is also checked for stability in space; a step stable in the plane and unstable
in space is refused, and the costate search avoids it. Confirmed independently with a
discrete Kirchhoff rod (tests/discrete_rod.py): where the job refuses, an energy
minimisation from the planar shape turned slightly out of the plane descends far below the
planar equilibrium's energy, which the same minimisation restricted to the plane keeps; on
the shipped cell it returns to the planar energy.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from discrete_rod import DiscreteRod
from test_wire_job import CONFIG, FLIP, THIN, cell

from planner import gnb
from planner.config import load_config, load_config_text
from planner.errors import ConfigError
from planner.jobs import wire
from planner.jobs.wire._output import format_lines

WIRE_TEXT = CONFIG.read_text(encoding="utf-8")
SHEAR_LINE = re.search(r"^shear_modulus = .*$", WIRE_TEXT, flags=re.M).group(0)


def _planar_text() -> str:
    return WIRE_TEXT.replace(SHEAR_LINE, "")


@pytest.fixture(scope="module")
def shipped():
    return wire.plan_wire(load_config(CONFIG))


def test_the_arch_flip_is_refused_in_space_where_it_turns_about_the_chord_and_avoided():
    """Arch up to arch down on a thin wire: halfway (step 30 of 60) both grippers hold the
    wire along the chord, so turning the whole arch about the chord (with a constant roll of
    the round wire's frame) is an exact symmetry: the spatial margin is zero there and
    negative after, while the planar margin stays large. The straight interpolation is
    refused at that step and the costate search plans around it, stable in space throughout;
    past that step a lower energy lies out of the plane (the discrete rod)."""
    plan = wire.plan_wire(cell(*FLIP, steps=60, edits=[THIN]))
    assert len(plan.attempts) == 1
    m = re.search(
        r"fails at step (\d+) of 60: the wire equilibrium is stable in the plane \(margin ([\d.]+)\) but "
        r"(unstable|not verified stable) in space \(spatial stability margin (\S+) ± (\S+):",
        plan.attempts[0],
    )
    assert m is not None, plan.attempts[0]
    assert int(m.group(1)) == 30
    assert float(m.group(2)) > 10.0 and abs(float(m.group(4))) <= float(m.group(5))
    assert "costate path" in plan.method
    assert all(st.shape.stable and st.spatial_stability_margin > 0.0 for st in plan.steps)
    facts = wire.summary(plan)["wire"]
    assert facts["stability_check"].startswith("planar and spatial")
    assert facts["min_spatial_stability_margin"] == min(st.spatial_stability_margin for st in plan.steps)
    # independently of the code's margin: past the refused step, at step 36 of the straight
    # interpolation, the GNB continuation is stable in the plane, and the discrete rod
    # restricted to the plane keeps its energy; free in space, from the planar frames turned
    # by 0.01 rad about the chord, it descends to less than 0.6 of it (the arch turns about
    # the chord towards the arch below)
    job, spec = plan.config.job, plan.config.wire
    u = np.linspace(0.0, 1.0, job.steps + 1)[:37]
    w = None
    for a, b in zip(
        wire.interpolate_poses(job.start[0], job.goal[0], u), wire.interpolate_poses(job.start[1], job.goal[1], u)
    ):
        w = gnb.solve(a, b, spec.length, EI=spec.bending_stiffness, guess=w)
        assert w.stable
    rod = DiscreteRod(w, spec.bending_stiffness, spec.torsional_stiffness, segments=20)
    planar, _, off_plane = rod.minimum(planar=True)
    assert off_plane == 0.0
    assert planar == pytest.approx(w.elastic_energy, rel=0.02)  # the discretisation, O(h²)
    spatial, _, _ = rod.minimum(perturbation=0.01)
    assert spatial < 0.6 * planar


def test_the_shipped_cell_is_checked_in_space_and_holds(shipped, tmp_path):
    plan = shipped
    spec = plan.config.wire
    GJ = spec.shear_modulus * math.pi * spec.radius**4 / 2.0
    assert spec.torsional_stiffness == pytest.approx(GJ, rel=1e-15)
    assert spec.shear_modulus == 77500.0
    margins = [st.spatial_stability_margin for st in plan.steps]
    assert all(0.0 < m < st.stability_margin for m, st in zip(margins, plan.steps))
    files = wire.write_plan(plan, tmp_path / "plan")
    summary = json.loads((tmp_path / "plan" / "summary.json").read_text(encoding="utf-8"))
    facts = summary["wire"]
    assert facts["stability_check"] == (
        f"planar and spatial (Kirchhoff rod, EI = {spec.bending_stiffness:.4g} N·mm² about both axes, "
        f"GJ = {GJ:.4g} N·mm²)"
    )
    assert facts["min_spatial_stability_margin"] == pytest.approx(min(margins), rel=1e-12)
    assert any(line.startswith("  stability check: planar and spatial") for line in format_lines(summary))
    grip = np.genfromtxt(next(f for f in files if f.name == "grippers.csv"), delimiter=",", names=True)
    assert np.allclose(grip["spatial_stability_margin"], margins, rtol=1e-9)
    # independently: the least-margin step is a minimum in space (the discrete rod, perturbed
    # out of the plane, returns to the planar energy)
    least = plan.steps[int(np.argmin(margins))].shape
    rod = DiscreteRod(least, spec.bending_stiffness, GJ, segments=20)
    planar, _, _ = rod.minimum(planar=True)
    spatial, _, off_plane = rod.minimum(perturbation=0.01)
    assert spatial == pytest.approx(planar, rel=1e-9) and off_plane < 1e-4 * spec.length


def test_without_shear_data_the_check_is_planar_only_and_says_so(shipped):
    plan = wire.plan_wire(load_config_text(_planar_text(), "planar_wire_cell.toml"))
    assert plan.config.wire.shear_modulus is None and plan.config.wire.torsional_stiffness is None
    assert all(math.isnan(st.spatial_stability_margin) for st in plan.steps)
    facts = wire.summary(plan)["wire"]
    assert facts["stability_check"] == "planar only (no shear_modulus or poissons_ratio in [wire])"
    assert facts["min_spatial_stability_margin"] is None
    assert "  stability check: planar only (no shear_modulus or poissons_ratio in [wire])" in format_lines(
        {"wire": facts}
    )
    # the planar plan is the shipped one: the spatial check only refuses
    assert len(plan.steps) == len(shipped.steps)
    assert all(np.array_equal(a.shape.nodes, b.shape.nodes) for a, b in zip(plan.steps, shipped.steps))


def test_a_poissons_ratio_gives_the_shear_modulus():
    text = WIRE_TEXT.replace(SHEAR_LINE, "poissons_ratio = 0.29")
    spec = load_config_text(text, "nu.toml").wire
    assert spec.shear_modulus == pytest.approx(200000.0 / (2.0 * 1.29), rel=1e-15)


@pytest.mark.parametrize(
    "line, key, fragment",
    [
        (SHEAR_LINE + "\npoissons_ratio = 0.29", "wire.poissons_ratio", "not both"),
        ("shear_modulus = -77500.0", "wire.shear_modulus", "must be positive"),
        ("shear_modulus = 0.0", "wire.shear_modulus", "must be positive"),
        ("shear_modulus = 60000.0", "wire.shear_modulus", "G > E/3"),
        ('shear_modulus = "steel"', "wire.shear_modulus", "finite number"),
        ("poissons_ratio = 0.5", "wire.poissons_ratio", "below 0.5"),
        ("poissons_ratio = 0.7", "wire.poissons_ratio", "below 0.5"),
        ("poissons_ratio = -1.0", "wire.poissons_ratio", "above -1"),
        ("poissons_ratio = nan", "wire.poissons_ratio", "finite number"),
    ],
)
def test_bad_shear_data_is_a_config_error(line, key, fragment):
    with pytest.raises(ConfigError) as info:
        load_config_text(WIRE_TEXT.replace(SHEAR_LINE, line), "cell.toml")
    message = str(info.value)
    assert message.startswith("cell.toml: ") and f"[{key}]" in message and fragment in message
    assert "\n" not in message
