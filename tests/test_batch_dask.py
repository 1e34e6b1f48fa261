"""A batch on a Dask cluster (``distributed.LocalCluster``, two worker processes) against the same
batch on the local process pool: piece by piece, the same folders (content hashes), the same
files' trajectories to the bit and the same key figures, on this machine (the same code, the
same compiled kernels). Four hot-blade pieces of a 10 mm block (meshes) and a piece that fails.
And a piece whose worker process dies (``os._exit``) on a cluster of its own: ``crashed``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import batch_designs as bd
import hotblade_cells as hc
import numpy as np
import pytest

from planner.batch import PieceTask, plan_batch
from planner.motion.trajectory import JointTrajectory

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

pytestmark = pytest.mark.slow

FIGURES = (
    "status",
    "job",
    "duration_s",
    "samples",
    "max_deviation_mm",
    "rms_deviation_mm",
    "min_stability_margin",
    "min_spatial_stability_margin",
    "peak_speeds_rad_s",
)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def designs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    folder = tmp_path_factory.mktemp("designs")
    cell, meshes = bd.hotblade_designs(folder)
    strict = folder / "too_strict.toml"  # the elliptical sheet to 1 µm: no blade cuts it
    text = hc.cell_text("elliptical.stl", depth=10.0, tolerance=0.001)
    strict.write_text(text[text.index("[job]") :])
    return cell, [*meshes, strict]


def test_the_cluster_plans_every_piece_as_the_local_pool_does(
    client: Any, designs: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    cell, files = designs
    on_dask = plan_batch(cell, files, tmp_path / "dask", executor=client)
    local = plan_batch(cell, files, tmp_path / "local", workers=2)
    assert [r["status"] for r in on_dask.rows] == ["planned"] * 4 + ["failed"]
    assert "tolerance" in on_dask.rows[-1]["error"] and on_dask.rows[-1]["error"] == local.rows[-1]["error"]
    pids = {str(pid) for pid in client.run(os.getpid).values()}  # planned in the cluster's processes
    assert {r["worker"].split(":")[1] for r in on_dask.rows[:4]} <= pids
    for a, b in zip(on_dask.rows, local.rows):
        assert a["piece"] == b["piece"] and a["hash"] == b["hash"]
        assert {k: a.get(k) for k in FIGURES} == {k: b.get(k) for k in FIGURES}
        if a["status"] != "planned":
            continue
        fa, fb = Path(a["folder"]), Path(b["folder"])
        assert fa.name == fb.name and sorted(p.name for p in fa.iterdir()) == sorted(p.name for p in fb.iterdir())
        ta, tb = JointTrajectory.from_json(fa / "trajectory.json"), JointTrajectory.from_json(fb / "trajectory.json")
        for name in ("t", "q", "qd", "qdd"):
            assert np.array_equal(getattr(ta, name), getattr(tb, name))
        assert (fa / "cut_surface.stl").read_bytes() == (fb / "cut_surface.stl").read_bytes()
        sa, sb = (json.loads((f / "summary.json").read_text()) for f in (fa, fb))
        for margin in ("min_stability_margin", "min_spatial_stability_margin"):  # the table's, the job's
            assert a[margin] == sa["hotblade"][margin] and isinstance(a[margin], float)
        assert sa["max_deviation_mm"] == sb["max_deviation_mm"] and sa["hotblade"] == {
            **sb["hotblade"],
            "plan_time_s": sa["hotblade"]["plan_time_s"],
        }


def test_a_rerun_on_the_cluster_reuses_the_pools_pieces(
    client: Any, designs: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    """The folders are keyed by content, not by engine: the cluster takes up a pool's batch."""
    cell, files = designs
    plan_batch(cell, files[:2], tmp_path / "out", workers=1)
    result = plan_batch(cell, files[:3], tmp_path / "out", executor=client)
    assert [r["status"] for r in result.rows] == ["reused", "reused", "planned"]


class ExitingClient:
    """A Dask client whose worker process exits (``os._exit``, as a segfault would end it) on the
    piece named ``doomed``; every other piece is planned as the batch asks."""

    def __init__(self, client: Any) -> None:
        self.client = client

    def nthreads(self) -> dict[str, int]:
        return dict(self.client.nthreads())

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Any:
        def plan_or_exit(task: PieceTask) -> Any:  # a local function: Dask sends it by value
            if task.name == "doomed":
                os._exit(3)
            return fn(task)

        return self.client.submit(plan_or_exit, *args, **kwargs)


def test_a_piece_that_kills_its_dask_worker_is_crashed_and_the_batch_goes_on(tmp_path: Path) -> None:
    """With no retry allowed (``allowed-failures`` 0) the scheduler gives the piece up when its
    first worker dies: ``KilledWorker``, the piece ``crashed``; the nanny restarts the worker and
    the other pieces plan. One piece in flight at a time: a piece queued on the dying worker
    beside it would be given up too."""
    designs = bd.write_wire_designs(tmp_path / "designs", (55.0, 65.0))
    doomed = tmp_path / "designs" / "doomed.toml"
    doomed.write_text(bd.wire_job(60.0), encoding="utf-8")
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 0}),
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster,
        distributed.Client(cluster) as client,
    ):
        result = plan_batch(
            bd.WIRE_CELL,
            [designs[0], doomed, designs[1]],
            tmp_path / "out",
            executor=ExitingClient(client),
            in_flight=1,
        )
    assert [r["status"] for r in result.rows] == ["planned", "crashed", "planned"]
    error = result.rows[1]["error"]
    assert error.startswith("the worker process died planning this piece: KilledWorker: ") and "\n" not in error
    assert result.rows[1]["folder"] is None and not result.ok
    assert sorted(p.name for p in (tmp_path / "out").iterdir() if p.is_dir()) == sorted(
        Path(r["folder"]).name for r in result.rows if r["folder"]
    )
