"""Designs for the batch tests: wire jobs as TOML ``[job]`` tables, hot-blade cells and meshes.

:func:`wire_job` is the shipped wire cell's ``[job]`` with another goal heading and fewer steps
(a piece that plans in well under a second); :func:`unreachable_job` one whose grippers end
farther apart than the wire is long (the wire job refuses it). :func:`piece_config_text` builds
a piece's whole config the way docs/batch.md says, by text (the cell's ``[job]`` table replaced),
so that the tests can plan it with ``wireplan``'s own ``jobs.plan`` beside the batch.
"""

from __future__ import annotations

from pathlib import Path

import hotblade_cells as hc
import numpy as np
import trimesh

from planner.config import builtin_config_dir

WIRE_CELL = builtin_config_dir() / "wire_cell.toml"


def wire_job(heading_deg: float, steps: int = 20) -> str:
    """A ``[job]`` table of the wire cell: the shipped start, the goal's headings ±``heading_deg``."""
    return (
        "[job]\n"
        "start = [[0.0, 0.0, 90.0], [150.0, 0.0, -90.0]]\n"
        f"goal = [[20.0, 30.0, {heading_deg!r}], [160.0, 60.0, {-heading_deg!r}]]\n"
        f"steps = {steps}\n"
        "rate_hz = 100.0\n"
        "max_gripper_speed = 25.0\n"
    )


def unreachable_job() -> str:
    """A wire ``[job]`` whose goal puts the grippers 880 mm apart (the wire is 240 mm long)."""
    return wire_job(60.0).replace("[160.0, 60.0,", "[900.0, 60.0,")


def write_wire_designs(folder: Path, headings: tuple[float, ...]) -> list[Path]:
    """``wire_<heading>.toml`` in ``folder`` for each heading (degrees)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for h in headings:
        path = folder / f"wire_{h:g}.toml"
        path.write_text(wire_job(h), encoding="utf-8")
        paths.append(path)
    return paths


def piece_config_text(cell_text: str, job_table: str) -> str:
    """A cell config's text with its ``[job]`` table (the last table of the shipped cells) replaced."""
    return cell_text[: cell_text.index("\n[job]\n") + 1] + job_table


def hotblade_designs(folder: Path, depth: float = 10.0) -> tuple[Path, list[Path]]:
    """A hot-blade cell with a block ``depth`` mm deep (its own design: the cuttable mesh) and four
    mesh designs: the cuttable design shifted by 0, 1 and 2 mm along y, and the elliptical sheet."""
    folder.mkdir(parents=True, exist_ok=True)
    base = hc.cuttable_design(folder / "cuttable.stl", depth)
    designs = []
    for dy in (0.0, 1.0, 2.0):
        mesh = trimesh.load_mesh(base)
        mesh.apply_translation(np.array([0.0, dy, 0.0]))
        path = folder / f"cut_{dy:g}.stl"
        mesh.export(path)
        designs.append(path)
    designs.append(hc.elliptical_design(folder / "elliptical.stl", depth, points=201))
    cell = folder / "cell.toml"
    cell.write_text(hc.cell_text("cuttable.stl", depth=depth), encoding="utf-8")
    return cell, designs
