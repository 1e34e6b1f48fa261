"""Production batches (planner.batch, ``wireplan batch``): pieces, content hashes, resuming, failures.

The reference for a piece's plan is ``wireplan``'s own single-piece path: the piece's config built
by text as docs/batch.md defines it (the cell's ``[job]`` replaced by the design's) and planned by
``planner.jobs.plan``. Most batches here run on a thread pool (the API takes any executor): what
is tested is the batch's bookkeeping, not the processes; the process pool runs in the CLI test,
and a worker that dies in the slow test at the end.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import batch_designs as bd
import hotblade_cells as hc
import numpy as np
import pytest

import planner.batch._run as run_module
from planner import jobs
from planner.batch import (
    BATCH_MARKER,
    PIECE_FILE,
    Piece,
    PieceResult,
    PieceTask,
    content_hash,
    default_workers,
    hand_out_order,
    plan_batch,
    plan_piece,
    read_pieces,
)
from planner.cli import main
from planner.config import load_config_text
from planner.errors import InputError, OutputError
from planner.motion.trajectory import JointTrajectory
from planner.outputs import MARKER


class CountingPool(ThreadPoolExecutor):
    """A one-thread pool that records the names of the pieces handed to it."""

    def __init__(self) -> None:
        super().__init__(max_workers=1)
        self.names: list[str] = []

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Any:
        self.names.append(args[0].name)
        return super().submit(fn, *args, **kwargs)


def batch(designs: list[Path], out: Path, cell: Path = bd.WIRE_CELL, **kwargs: Any) -> Any:
    with CountingPool() as pool:
        result = plan_batch(cell, designs, out, executor=pool, **kwargs)
    return result, pool.names


def rows(out: Path) -> dict[str, dict[str, Any]]:
    return {row["piece"]: row for row in json.loads((out / "batch.json").read_text())["pieces"]}


def piece_folders(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if p.is_dir())


def test_each_piece_is_the_plan_of_its_config(tmp_path: Path) -> None:
    designs = bd.write_wire_designs(tmp_path / "designs", (55.0, 65.0))
    result, _ = batch(designs, tmp_path / "out")
    assert result.ok and result.counts["planned"] == 2
    cell_text = bd.WIRE_CELL.read_text()
    for design, row in zip(designs, result.rows):
        config = load_config_text(bd.piece_config_text(cell_text, design.read_text()), str(design))
        plan = jobs.plan(config)
        folder = Path(row["folder"])
        written = JointTrajectory.from_json(folder / "trajectory.json")
        for name in ("t", "q", "qd", "qdd"):  # the same code on the same machine: to the bit
            assert np.array_equal(getattr(written, name), getattr(plan.trajectory, name))
        summary = jobs.summary(config, plan)
        assert row["duration_s"] == summary["duration_s"] and row["job"] == "wire"
        assert row["peak_speeds_rad_s"] == {j["name"]: j["peak_velocity_rad_s"] for j in summary["joints"]}
        assert row["min_stability_margin"] == summary["wire"]["min_stability_margin"]
        spatial = summary["wire"]["min_spatial_stability_margin"]  # the shipped cell is checked in space
        assert spatial is not None and row["min_spatial_stability_margin"] == spatial
        assert (folder / MARKER).is_file() and json.loads((folder / PIECE_FILE).read_text())["hash"] == row["hash"]
        assert folder.name == f"{design.stem}-{row['hash'][:12]}"
        # summary.json names the files where they are, not where the worker wrote them
        listed = json.loads((folder / "summary.json").read_text())["files"]
        assert listed and all(Path(f).parent == folder and Path(f).is_file() for f in listed)


def test_the_table_has_a_row_and_a_peak_speed_column_per_joint(tmp_path: Path) -> None:
    designs = bd.write_wire_designs(tmp_path / "designs", (60.0,))
    result, _ = batch(designs, tmp_path / "out")
    header, line = (tmp_path / "out" / "batch.csv").read_text().splitlines()
    joints = [j.name for j in load_config_text(bd.WIRE_CELL.read_text()).joints]
    columns = header.split(",")
    assert [c for c in columns if c.startswith("peak_")] == [f"peak_{j}_rad_s" for j in joints]
    assert {"min_stability_margin", "min_spatial_stability_margin", "figures"} <= set(columns)
    values = dict(zip(columns, line.split(",")))
    row = result.rows[0]
    assert values["status"] == "planned" and values["error"] == ""
    for j in joints:
        assert float(values[f"peak_{j}_rad_s"]) == pytest.approx(row["peak_speeds_rad_s"][j], rel=1e-9)
    assert float(values["plan_time_s"]) > 0 and values["folder"] == row["folder"]


def test_a_rerun_plans_only_what_changed(tmp_path: Path) -> None:
    designs = bd.write_wire_designs(tmp_path / "designs", (55.0, 60.0, 65.0))
    out = tmp_path / "out"
    _, first = batch(designs, out)
    assert first == ["wire_55", "wire_60", "wire_65"]
    before = rows(out)

    again, handed = batch(designs, out)
    assert handed == [] and again.ok and again.counts["reused"] == 3
    assert {n: r["plan_time_s"] for n, r in rows(out).items()} == {n: r["plan_time_s"] for n, r in before.items()}

    designs[1].write_text(bd.wire_job(60.0, steps=21))  # one design edited: a new hash, a new folder
    _, handed = batch(designs, out)
    assert handed == ["wire_60"]
    after = rows(out)
    assert after["wire_60"]["hash"] != before["wire_60"]["hash"]
    assert after["wire_55"]["status"] == "reused" and after["wire_60"]["status"] == "planned"
    assert len(piece_folders(out)) == 4  # the old folder of wire_60 is left as it was

    cell = tmp_path / "cell.toml"  # the same cell with one more comment line: every piece is new
    cell.write_text("# a comment\n" + bd.WIRE_CELL.read_text())
    new = read_pieces(cell, cell.read_bytes(), designs, out)
    assert not {p.digest for p in new} & {r["hash"] for r in after.values()}


def test_pieces_are_handed_out_the_longest_expected_first_and_tabled_in_their_order(tmp_path: Path) -> None:
    folder = tmp_path / "designs"
    (small,) = bd.write_wire_designs(folder, (60.0,))
    large = folder / "large.toml"  # more bytes: handed out first
    large.write_text(bd.wire_job(55.0) + "# a longer design\n", encoding="utf-8")
    same = folder / "a_same.toml"  # as many bytes as wire_60: after it by name
    same.write_text(bd.wire_job(65.0), encoding="utf-8")
    result, handed = batch([small, large, same], tmp_path / "out")
    assert handed == ["large", "a_same", "wire_60"]
    assert [r["piece"] for r in result.rows] == ["wire_60", "large", "a_same"] and result.ok


def test_the_hand_out_order_is_by_job_kind_then_size_then_name() -> None:
    pieces = [
        Piece(name, Path(f"{name}.toml"), kind=kind, size=size)
        for name, kind, size in (
            ("b", "blade", 900),
            ("w_small", "wire", 10),
            ("h2", "hotblade", 5),
            ("x", "another", 10**6),
            ("w_big", "wire", 500),
            ("h1", "hotblade", 5),
        )
    ]
    assert [p.name for p in hand_out_order(pieces)] == ["h1", "h2", "w_big", "w_small", "b", "x"]


class OutstandingPool(ThreadPoolExecutor):
    """A one-thread pool that records the most pieces it held at once (submitted, not done)."""

    def __init__(self) -> None:
        super().__init__(max_workers=1)
        self.held = self.most = 0
        self.lock = threading.Lock()

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Any:
        with self.lock:
            self.held += 1
            self.most = max(self.most, self.held)
        future = super().submit(fn, *args, **kwargs)
        future.add_done_callback(self._done)
        return future

    def _done(self, _: Any) -> None:
        with self.lock:
            self.held -= 1


def test_an_engine_holds_twice_its_workers_pieces(tmp_path: Path) -> None:
    """Beside the piece a worker plans, one waits for it: the worker need not wait for this
    process to write the finished piece and hand it the next (an executor given: twice the cores)."""
    window = 2 * default_workers()
    designs = bd.write_wire_designs(tmp_path / "designs", tuple(50.0 + k for k in range(window + 1)))
    with OutstandingPool() as pool:
        result = plan_batch(bd.WIRE_CELL, designs, tmp_path / "out", executor=pool)
    assert result.ok and pool.most == window


class InstantEngine:
    """An engine whose pieces are planned at once, each to an empty plan (the table's bookkeeping alone)."""

    def submit(self, fn: Any, /, task: PieceTask) -> Future[PieceResult]:
        future: Future[PieceResult] = Future()
        future.set_result(PieceResult(task.name, "planned", summary={"job": "wire"}, files={"x.txt": b""}))
        return future


def test_the_table_is_written_at_most_once_a_second_while_pieces_come_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Rewriting the whole table after each of thousands of pieces would make the batch's own
    process its bottleneck; it is written when the batch starts and ends, and between at most
    once a second."""
    designs = bd.write_wire_designs(tmp_path / "designs", tuple(40.0 + 0.5 * k for k in range(60)))
    written: list[str] = []
    real = run_module.replace_file
    monkeypatch.setattr(run_module, "replace_file", lambda path, text: (written.append(path.name), real(path, text))[1])
    start = time.monotonic()
    result = plan_batch(bd.WIRE_CELL, designs, tmp_path / "out", executor=InstantEngine())
    seconds = time.monotonic() - start
    assert result.ok and len(result.rows) == 60 and rows(tmp_path / "out")["wire_69.5"]["status"] == "planned"
    assert written[:2] == written[-2:] == ["batch.csv", "batch.json"]
    assert len(written) <= 2 * (2 + seconds / run_module.TABLE_INTERVAL_S + 1)  # the start, the end, once a second


def test_without_figures_a_piece_has_its_tables_and_a_batch_wanting_them_plans_it_again(tmp_path: Path) -> None:
    (design,) = bd.write_wire_designs(tmp_path / "designs", (60.0,))
    out = tmp_path / "out"
    bare, _ = batch([design], out, figures=False)
    (row,) = bare.rows
    folder = Path(row["folder"])
    names = {p.name for p in folder.iterdir()}
    assert row["figures"] is False and not [n for n in names if n.endswith(".png")]
    assert {"trajectory.csv", "trajectory.json", "wire_shapes.csv", "grippers.csv", "summary.json"} <= names
    listed = {Path(f).name for f in json.loads((folder / "summary.json").read_text())["files"]}
    assert listed == names - {PIECE_FILE, MARKER}
    tables = {n: (folder / n).read_bytes() for n in ("trajectory.csv", "wire_shapes.csv", "grippers.csv")}

    full, handed = batch([design], out)  # figures wanted: planned again, into the same folder
    assert handed == ["wire_60"] and full.rows[0]["figures"] is True and full.rows[0]["folder"] == str(folder)
    assert {p.name for p in folder.iterdir() if p.suffix == ".png"} == {"shapes.png", "curvature.png", "joints.png"}
    assert {n: (folder / n).read_bytes() for n in tables} == tables  # the same plan
    again, handed = batch([design], out, figures=False)  # a folder with figures serves a batch without
    assert handed == [] and again.rows[0]["status"] == "reused"


def test_the_hash_covers_the_version_the_cell_the_design_and_its_mesh() -> None:
    base = content_hash("0.1.0", b"cell", b"design", None)
    variants = [
        content_hash("0.1.1", b"cell", b"design", None),
        content_hash("0.1.0", b"cell ", b"design", None),
        content_hash("0.1.0", b"cell", b"design ", None),
        content_hash("0.1.0", b"cell", b"design", b""),
        content_hash("0.1.0", b"cel", b"ldesign", None),  # the same bytes, split elsewhere
    ]
    assert len({base, *variants}) == 6 and all(len(h) == 64 for h in variants)


def test_a_toml_design_that_names_a_mesh_is_hashed_with_the_mesh(tmp_path: Path) -> None:
    """A hot-blade [job] table naming a mesh beside it: the piece reads that mesh, so its bytes
    are part of the hash; a relative name is relative to the design file."""
    parts = tmp_path / "parts"
    parts.mkdir()
    mesh = hc.elliptical_design(parts / "sheet.stl", 4.0, points=51)
    design = parts / "coarse.toml"
    job = hc.cell_text("sheet.stl", depth=4.0, tolerance=5.0)
    design.write_text(job[job.index("[job]") :])
    (tmp_path / "own.stl").write_bytes(mesh.read_bytes())  # the cell's own design, replaced by the piece's
    cell = tmp_path / "cell.toml"
    cell.write_text(hc.cell_text("own.stl", depth=4.0))
    cell_bytes = cell.read_bytes()
    (piece,) = read_pieces(cell, cell_bytes, [design], tmp_path / "out")
    assert piece.error is None
    assert piece.kind == "hotblade" and piece.size == len(design.read_bytes()) + len(mesh.read_bytes())
    task = piece.task()
    assert task.mesh_path == str(mesh.resolve()) and task.mesh == mesh.read_bytes()
    mesh.write_bytes(mesh.read_bytes()[:-50] + bytes(50))  # the mesh changed, the design did not
    (changed,) = read_pieces(cell, cell_bytes, [design], tmp_path / "out")
    assert changed.digest != piece.digest
    with pytest.raises(InputError, match="changed while the batch ran"):  # its folder would be another's
        piece.task()


def test_pieces_that_cannot_be_planned_are_rows_not_the_end_of_the_batch(tmp_path: Path) -> None:
    folder = tmp_path / "designs"
    good = bd.write_wire_designs(folder, (60.0,))[0]
    unreachable = folder / "unreachable.toml"
    unreachable.write_text(bd.unreachable_job())
    not_toml = folder / "broken.toml"
    not_toml.write_text("[job\n")
    mesh = hc.elliptical_design(folder / "sheet.stl", 2.0, points=11)  # a mesh, but this is a wire cell
    unknown = folder / "notes.txt"
    unknown.write_text("[job]\n")
    missing = folder / "missing.toml"
    result, handed = batch([good, unreachable, not_toml, mesh, unknown, missing], tmp_path / "out")
    assert not result.ok and handed == ["unreachable", "wire_60"]  # the others fail before any work
    r = rows(tmp_path / "out")
    assert r["wire_60"]["status"] == "planned"
    assert {n: r[n]["status"] for n in r if n != "wire_60"} == dict.fromkeys(
        ["unreachable", "broken", "sheet", "notes", "missing"], "failed"
    )
    assert "880.5 mm apart" in r["unreachable"]["error"] and "not valid TOML" in r["broken"]["error"]
    assert "hot-blade cell" in r["sheet"]["error"] and "neither a mesh" in r["notes"]["error"]
    assert "cannot read" in r["missing"]["error"]
    assert all("\n" not in row["error"] for n, row in r.items() if n != "wire_60")
    assert piece_folders(tmp_path / "out") == [Path(r["wire_60"]["folder"]).name]  # a failed piece writes nothing


def test_a_worker_of_another_version_refuses_its_piece(tmp_path: Path) -> None:
    design = bd.write_wire_designs(tmp_path, (60.0,))[0]
    (piece,) = read_pieces(bd.WIRE_CELL, bd.WIRE_CELL.read_bytes(), [design], tmp_path / "out")
    other = PieceTask(**{**piece.task().__dict__, "version": "0.0.1"})
    result = plan_piece(other)
    assert result.status == "failed" and "wireplan 0.0.1" in (result.error or "") and not result.files


def test_designs_and_the_batch_folder_are_checked_before_any_work(tmp_path: Path) -> None:
    a = bd.write_wire_designs(tmp_path / "a", (60.0,))[0]
    b = bd.write_wire_designs(tmp_path / "b", (60.0,))[0]
    with pytest.raises(InputError, match="share the name 'wire_60'"):
        batch([a, b], tmp_path / "out")
    with pytest.raises(InputError, match="given twice"):
        batch([a, a], tmp_path / "out")
    assert not (tmp_path / "out").exists()
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("")
    with pytest.raises(OutputError, match="a wireplan batch did not write"):
        batch([a], foreign)
    assert sorted(p.name for p in foreign.iterdir()) == ["thesis.tex"]


def test_an_interrupted_batch_leaves_whole_pieces_and_resumes(tmp_path: Path) -> None:
    designs = bd.write_wire_designs(tmp_path / "designs", (55.0, 60.0, 65.0))
    out = tmp_path / "out"

    def interrupt(stage: str, fraction: float) -> None:
        if fraction > 0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        batch(designs, out, progress=interrupt, in_flight=1)
    table = rows(out)
    assert [r["status"] for r in table.values()] == ["planned", "pending", "pending"]
    assert sorted(os.listdir(out)) == sorted([".wireplan-batch", "batch.csv", "batch.json", *piece_folders(out)])
    (done,) = piece_folders(out)
    assert (out / done / PIECE_FILE).is_file() and (out / done / "summary.json").is_file()

    result, handed = batch(designs, out)
    assert handed == ["wire_60", "wire_65"] and [r["status"] for r in result.rows] == ["reused", "planned", "planned"]


def test_the_command_plans_on_a_process_pool_and_says_whether_every_piece_planned(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = bd.write_wire_designs(tmp_path / "designs", (60.0,))[0]
    bad = tmp_path / "designs" / "unreachable.toml"
    bad.write_text(bd.unreachable_job())
    out = tmp_path / "out"
    assert main(["batch", "wire_cell", str(good), str(bad), "--out", str(out), "--workers", "1"]) == 2
    captured = capsys.readouterr()
    assert "880.5 mm apart" in captured.out and (out / BATCH_MARKER).is_file()
    assert captured.err.splitlines()[-1] == (
        f"wireplan batch: error: 1 of 2 pieces did not plan (1 failed, 0 crashed, 0 pending); see {out / 'batch.csv'}"
    )
    assert main(["batch", "wire_cell", str(good), "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["counts"]["reused"] == 1
    (row,) = report["pieces"]
    assert row["worker"].split(":")[1] != str(os.getpid())  # planned in another process
    assert row["figures"] is True
    other = bd.write_wire_designs(tmp_path / "other", (55.0,))
    assert main(["batch", "wire_cell", str(other[0]), "--out", str(tmp_path / "bare"), "--no-figures", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)["pieces"]
    assert row["figures"] is False and not list(Path(row["folder"]).glob("*.png"))


def test_the_command_refuses_workers_with_a_scheduler(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    design = bd.write_wire_designs(tmp_path, (60.0,))[0]
    argv = ["batch", "wire_cell", str(design), "--out", str(tmp_path / "out"), "--workers", "2"]
    assert main([*argv, "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    assert "--workers sizes the local pool" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_worker_that_dies_crashes_its_piece_and_the_batch_goes_on(tmp_path: Path) -> None:
    """The pool's process is killed (SIGKILL) while it holds the second piece, and so is the
    process that plans that piece alone: the piece is "crashed", the others plan."""
    designs = bd.write_wire_designs(tmp_path / "designs", (55.0, 60.0, 65.0))
    killed: list[int] = []

    def kill_the_next_process() -> None:  # the process planning the suspect alone
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            fresh = [c.pid for c in multiprocessing.active_children() if c.pid not in killed]
            if fresh and fresh[0] is not None:
                os.kill(fresh[0], signal.SIGKILL)
                killed.append(fresh[0])
                return
            time.sleep(0.01)

    def progress(stage: str, fraction: float) -> None:
        if 0 < fraction < 0.5 and not killed:  # the first piece is back: the pool's one process is idle
            (worker,) = multiprocessing.active_children()
            assert worker.pid is not None
            os.kill(worker.pid, signal.SIGKILL)
            killed.append(worker.pid)
            threading.Thread(target=kill_the_next_process, daemon=True).start()

    result = plan_batch(bd.WIRE_CELL, designs, tmp_path / "out", workers=1, progress=progress)
    assert len(killed) == 2
    assert [r["status"] for r in result.rows] == ["planned", "crashed", "planned"]
    assert result.rows[1]["error"] == "the worker process died planning this piece, alone too (signal 9, SIGKILL)"
    assert piece_folders(tmp_path / "out") == sorted(Path(r["folder"]).name for r in result.rows if r["folder"])
