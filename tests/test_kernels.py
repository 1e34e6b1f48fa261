"""planner.kernels: a cold numba cache is detected and announced on the jobs' progress line.

The CLI runs in subprocesses with ``NUMBA_CACHE_DIR`` pointing at an empty folder: the first
``wireplan plan`` compiles the kernels (GNB for the wire cell, CBS for the blade cell) and
says so; the second, on the cache the first wrote, does not.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from planner import gnb, kernels
from planner.geometry import Pose

ROOT = Path(__file__).resolve().parents[1]


def _plan(cell: str, cache: Path, out: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "planner.cli", "plan", cell, "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        cwd=out.parent,
        timeout=400,
    )


@pytest.mark.slow
@pytest.mark.parametrize("cell, next_stage", [("wire_cell", "equilibria"), ("blade_cell", "tool poses")])
def test_cold_cache_is_announced_once(tmp_path: Path, cell: str, next_stage: str) -> None:
    """The wire job's first GNB solve and the blade job's first CBS solve compile their kernels."""
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    first = _plan(cell, cache, tmp_path / "first")
    assert first.returncode == 0, first.stderr
    lines = first.stderr.splitlines()
    assert f"wireplan: {kernels.STAGE}   0.0 %" in lines and f"wireplan: {kernels.STAGE} 100.0 %" in lines
    # announced before the next stage is reported, i.e. before the pause
    assert lines.index(f"wireplan: {kernels.STAGE}   0.0 %") < min(
        i for i, line in enumerate(lines) if next_stage in line
    )
    second = _plan(cell, cache, tmp_path / "second")
    assert second.returncode == 0, second.stderr
    assert kernels.STAGE not in second.stderr
    assert f"wireplan: {next_stage}" in second.stderr


_COMPILED_BY = """
import sys
from numba.core.registry import CPUDispatcher
from planner import kernels, {module}
from planner.geometry import Pose
{call}
print(not kernels.cold(kernels.{listed}))
print(" ".join(sorted({{name for name, module in list(sys.modules.items()) if name.startswith("planner.")
                       for value in vars(module).values()
                       if isinstance(value, CPUDispatcher) and value.__module__ == name and value.signatures}})))
"""


@pytest.mark.parametrize(
    "module, call, listed",
    [
        ("gnb", "gnb.solve(Pose(0.0, 0.0, 1.5708), Pose(100.0, 10.0, -1.0), length=150.0)", "GNB_MODULES"),
        (
            "cbs",
            "cbs.solve([Pose(0.0, 0.0, 1.0), Pose(100.0, 20.0, -0.5)]); "
            "cbs.solve([[0.0, 0.0], [50.0, 10.0], [100.0, 0.0], [100.0, 50.0]], closed=True, stiffness=0.1)",
            "CBS_MODULES",
        ),
        ("rod", "rod.integrate(Pose(0.0, 0.0, 0.0), [1.0, -2.0, 3.0], 100.0)", "ROD_MODULES"),
        (
            "rod3d",
            "rod3d.solve(rod3d.Pose3.from_planar(Pose(0.0, 0.0, 1.0)), rod3d.Pose3.from_quaternion([90.0, 20.0, 5.0], "
            "[0.9, 0.1, 0.3, 0.3] / __import__('numpy').linalg.norm([0.9, 0.1, 0.3, 0.3])), 150.0, EI_y=2.0, EI_z=1.0, "
            "GJ=0.7)",
            "ROD3D_MODULES",
        ),
        (
            "jobs",
            "import numpy as np, trimesh; from planner.jobs.hotblade import _fit, _surface; "
            "_surface.surface_distance(trimesh.creation.box(), [[0.0, 0.0, 2.0]]); "
            "c = _fit._Hermite(np.arange(3.0), np.eye(3)[:, :2], np.ones((3, 2))); c(np.zeros(2), 2); "
            "c.feet(np.zeros((2, 2)))",
            "HOTBLADE_MODULES",
        ),
    ],
)
def test_module_lists_name_every_module_whose_kernels_a_solve_compiles(module: str, call: str, listed: str) -> None:
    """In a fresh process, the kernels a solve compiles (or loads) are all in the module list
    that :func:`kernels.cold` checks, and after the solve that list is warm."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    warm, compiled = subprocess.run(
        [sys.executable, "-c", _COMPILED_BY.format(module=module, call=call, listed=listed)],
        capture_output=True,
        text=True,
        env=env,
        timeout=400,
        check=True,
    ).stdout.splitlines()
    assert warm == "True"
    assert compiled.split() and set(compiled.split()) <= set(getattr(kernels, listed))


def test_compiling_reports_nothing_when_warm() -> None:
    gnb.solve(Pose(0.0, 0.0, math.pi / 2), Pose(100.0, 0.0, -math.pi / 2), length=150.0)
    seen: list[tuple[str, float]] = []
    with kernels.compiling(lambda stage, f: seen.append((stage, f)), kernels.GNB_MODULES):
        pass
    assert seen == []
