"""Run a batch: :func:`plan_batch` plans the pieces that are not finished on an engine, writes each
piece's folder whole as it comes back, and keeps the table (``batch.csv``, ``batch.json``) current:
written when the batch starts, at most every :data:`TABLE_INTERVAL_S` while pieces come back
(rewriting a table of thousands of rows after every piece would make this process the batch's
bottleneck), and when it ends, however it ends.

**Engines.** Anything with ``submit(fn, *args)`` returning a future with ``result()`` and
``add_done_callback(fn)``: a :class:`concurrent.futures.ProcessPoolExecutor` (the default, the
batch's own, ``workers`` processes started by ``spawn``: a forked child would inherit numba's
and BLAS's threads in whatever state the parent left them), a ``dask.distributed`` ``Client``,
any other ``concurrent.futures`` executor. At most ``in_flight`` pieces are handed to the engine
at once (default: twice the workers: the own pool's ``workers``, a Dask cluster's threads, else
the machine's cores; so that a worker that finishes a piece starts the next at once, while this
process writes the finished one), their files read as they are handed over, so a batch of
thousands holds only a few pieces' meshes in memory, and a pool that breaks had only those in
flight. The pieces are handed over the longest expected first
(:func:`~planner.batch._pieces.hand_out_order`).

**A process that dies** (a segfault, ``os._exit``, the out-of-memory killer) breaks a
``concurrent.futures`` process pool: every piece then in flight fails with it. Each of those is
planned again alone, in a process of its own (:func:`~planner.batch._worker.plan_alone`): the
one that dies alone too is ``"crashed"``, the others plan as they would have; the batch goes on
in a new pool of its own (``workers`` processes; the executor given is left as it is, not shut
down). Dask restarts a dead worker and retries its task itself; a task that killed
``distributed.scheduler.allowed-failures`` + 1 workers (default 4) comes back as
``KilledWorker``: that piece is ``"crashed"``.

**Interrupted** (``KeyboardInterrupt``, e.g. Ctrl-C): the pieces in flight are cancelled (the
batch's own pool is shut down; pieces already running finish and are dropped), the table is
written with the pieces not planned ``"pending"``, and the interrupt propagates. Every folder in
the batch folder is whole, being renamed into place only when complete.
"""

from __future__ import annotations

import json
import os
import queue
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import BrokenExecutor, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planner.batch._engines import Engine, default_workers, local_pool
from planner.batch._pieces import Piece, hand_out_order, one_line, read_pieces
from planner.batch._table import SUCCEEDED, counts, csv_text, json_text, replace_file, result_row
from planner.batch._worker import PieceResult, plan_alone, plan_piece
from planner.config import load_config
from planner.errors import ConfigError, OutputError, WireplanError
from planner.outputs import MARKER, staged_dir, writing
from planner.progress import Progress, as_callback
from planner.validate import integer
from planner.version import __version__

#: The file that marks a batch folder: an existing folder is written into only when it is empty
#: or holds this file.
BATCH_MARKER = ".wireplan-batch"
#: In each piece's folder: its row of the table as it was planned (read back when it is reused).
PIECE_FILE = "piece.json"
#: The table, in the batch folder.
CSV_FILE, JSON_FILE = "batch.csv", "batch.json"
#: Seconds between two writes of the table while pieces come back (module docstring).
TABLE_INTERVAL_S = 1.0


@dataclass(frozen=True)
class BatchResult:
    """A batch: the ``cell`` config, the batch folder ``out``, a row per piece
    (:mod:`planner.batch._table`), the table's ``files``."""

    cell: Path
    out: Path
    rows: list[dict[str, Any]]
    files: list[Path]

    @property
    def counts(self) -> dict[str, int]:
        """How many pieces have each status."""
        return counts(self.rows)

    @property
    def ok(self) -> bool:
        """True when every piece is planned (by this run or an earlier one)."""
        return all(row["status"] in SUCCEEDED for row in self.rows)

    def report(self) -> dict[str, Any]:
        """The content of ``batch.json``: cell, folder, version, counts, ok, the rows, the files."""
        return {
            "cell": str(self.cell),
            "out": str(self.out),
            "version": __version__,
            "counts": self.counts,
            "ok": self.ok,
            "pieces": self.rows,
            "files": [str(f) for f in self.files],
        }


def check_batch_dir(out: str | os.PathLike[str]) -> Path:
    """Check that ``out`` can be a batch folder: new, empty, or one a batch wrote (it holds
    :data:`BATCH_MARKER`); :class:`~planner.errors.OutputError` otherwise. Nothing is created."""
    text = os.fspath(out)
    if not text:
        raise OutputError("the batch folder must not be empty")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise OutputError(f"cannot write the batch folder {text!r}: a file of that name exists")
    with writing(path):
        foreign = path.is_dir() and not (path / BATCH_MARKER).is_file() and any(path.iterdir())
    if foreign:
        raise OutputError(
            f"cannot write the batch folder {text!r}: it holds files a wireplan batch did not write; "
            "give a new or empty folder"
        )
    return path


def _open_batch_dir(path: Path) -> None:
    with writing(path):
        path.mkdir(parents=True, exist_ok=True)
        (path / BATCH_MARKER).write_text(
            "A wireplan batch folder: a piece's folder is written whole; re-running the batch skips finished pieces.\n",
            encoding="utf-8",
        )


def plan_batch(
    cell: str | os.PathLike[str],
    designs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    executor: Engine | None = None,
    workers: int | None = None,
    in_flight: int | None = None,
    figures: bool = True,
    progress: bool | Progress | None = False,
) -> BatchResult:
    """Plan every design of ``designs`` on the cell config ``cell`` into the batch folder ``out``.

    Each piece's plan (the files ``wireplan plan`` writes, and :data:`PIECE_FILE`) goes into
    ``out/<name>-<hash12>/`` (:mod:`planner.batch._pieces`), written whole; a piece whose folder is
    there from an earlier run is ``"reused"``, not planned again. ``executor``: the engine (see the
    module docstring; default: a pool of ``workers`` processes, made and shut down here);
    ``in_flight``: how many pieces the engine holds at once. ``figures=False``: the pieces' figures
    (``*.png``) are not written (a folder planned so is planned again by a batch that wants them;
    one with figures is reused either way). ``progress``: ``True`` prints
    ``wireplan: pieces <percent> %`` on stderr, a callable ``(stage, fraction)`` gets it.

    Raises, before any piece is planned: :class:`~planner.errors.OutputError` (``out`` cannot be a
    batch folder), :class:`~planner.errors.ConfigError` (``cell`` is not a valid cell config),
    :class:`~planner.errors.InputError` (no design, two designs of one name, a bad count). A piece
    that fails or crashes does not raise: its row says so (:attr:`BatchResult.ok`).
    """
    path = check_batch_dir(out)
    if workers is not None:
        integer("workers", workers, low=1)
    if in_flight is not None:
        integer("in_flight", in_flight, low=1)
    cell_path = Path(cell)
    load_config(cell_path)  # the cell itself must be valid: its error is the batch's
    try:
        cell_bytes = cell_path.read_bytes()
    except OSError as exc:  # gone since it was read
        raise ConfigError(f"cannot read the file: {exc.strerror or exc}", file=str(cell_path)) from exc
    pieces = read_pieces(cell_path, cell_bytes, [Path(d) for d in designs], path)
    _open_batch_dir(path)
    table = _Table(path, cell_path, pieces, figures, as_callback(progress))
    todo = hand_out_order([p for p in pieces if table.status(p.name) == "pending"])
    try:
        if todo:
            engine = _Engine(executor or local_pool(workers), executor is None, workers, in_flight, figures)
            engine.run(todo, table.finish)
    finally:
        table.write()
    return table.result()


class _Table:
    """The rows of a batch, kept current on disk as pieces finish."""

    def __init__(self, out: Path, cell: Path, pieces: Sequence[Piece], figures: bool, progress: Progress):
        self.out, self.cell, self.figures, self.progress = out, cell, figures, progress
        self.pieces = {p.name: p for p in pieces}
        self.rows: dict[str, dict[str, Any]] = {p.name: self._first_row(p) for p in pieces}
        self.files = [out / CSV_FILE, out / JSON_FILE]
        self._written = 0.0
        self._report_progress()
        self.write()

    @staticmethod
    def _base(piece: Piece) -> dict[str, Any]:
        return {
            "piece": piece.name,
            "design": str(piece.design),
            "folder": None if piece.folder is None else str(piece.folder),
            "hash": piece.digest,
        }

    def _first_row(self, piece: Piece) -> dict[str, Any]:
        if piece.error is not None:
            return result_row(self._base(piece), PieceResult(piece.name, "failed", error=piece.error), None)
        done = _finished(piece, self.figures)
        if done is not None:
            return {**done, **self._base(piece), "status": "reused"}
        return {**self._base(piece), "status": "pending"}

    def status(self, name: str) -> str:
        return str(self.rows[name]["status"])

    def finish(self, piece: Piece, result: PieceResult, wall_s: float) -> None:
        """Record ``result`` of ``piece``; a planned piece's folder is written whole first (a folder
        that cannot be written fails the piece)."""
        row = result_row(self._base(piece), result, wall_s)
        if result.status == "planned":
            try:
                _write_piece(piece, result, row)
            except OutputError as exc:
                row = result_row(self._base(piece), PieceResult(piece.name, "failed", error=one_line(str(exc))), wall_s)
        self.rows[piece.name] = row
        self._report_progress()
        if time.monotonic() - self._written >= TABLE_INTERVAL_S:
            self.write()

    def _report_progress(self) -> None:
        finished = sum(row["status"] != "pending" for row in self.rows.values())
        self.progress("pieces", finished / len(self.rows))

    def result(self) -> BatchResult:
        return BatchResult(self.cell, self.out, list(self.rows.values()), self.files)

    def write(self) -> None:
        """Both tables, each replaced whole."""
        result = self.result()
        replace_file(self.files[0], csv_text(result.rows))
        replace_file(self.files[1], json_text(result.report()))
        self._written = time.monotonic()


def _finished(piece: Piece, figures: bool) -> dict[str, Any] | None:
    """The row recorded in ``piece``'s folder when the folder holds this very piece (with its
    figures, when ``figures`` are wanted), else None."""
    assert piece.folder is not None
    try:
        row = json.loads((piece.folder / PIECE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    whole = isinstance(row, dict) and row.get("hash") == piece.digest and (piece.folder / MARKER).is_file()
    return row if whole and (row.get("figures", True) or not figures) else None


def _write_piece(piece: Piece, result: PieceResult, row: dict[str, Any]) -> None:
    assert piece.folder is not None
    with staged_dir(piece.folder) as staging:
        for name, content in result.files.items():
            path = staging.path / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(content)
        (staging.path / PIECE_FILE).write_text(json.dumps(row, indent=2) + "\n", encoding="utf-8")


def _is_killed_worker(exc: BaseException) -> bool:
    """Dask's verdict on a task whose workers died (``distributed.KilledWorker``), by name, so that
    the batch imports no Dask."""
    return type(exc).__name__ == "KilledWorker"


class _Engine:
    """Hands tasks to an executor, at most ``window`` at once, and recovers from a broken pool."""

    def __init__(self, executor: Engine, own: bool, workers: int | None, in_flight: int | None, figures: bool):
        self.executor, self.own, self.figures = executor, own, figures
        self.workers = default_workers() if workers is None else workers
        self.in_flight = in_flight
        self.window = in_flight if in_flight is not None else self._window()
        self.done: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.flying: dict[int, tuple[Any, Piece, float]] = {}

    def _window(self) -> int:
        """Twice the engine's workers (the module docstring)."""
        if self.own:
            return 2 * self.workers
        nthreads = getattr(self.executor, "nthreads", None)  # a dask.distributed Client
        if callable(nthreads):
            return max(2, 2 * sum(nthreads().values()))
        return 2 * default_workers()

    def run(self, pieces: Sequence[Piece], finish: Callable[[Piece, PieceResult, float], None]) -> None:
        """Plan ``pieces``; ``finish(piece, result, wall_s)`` is called for each, in this thread."""
        pending = deque(pieces)
        try:
            while pending or self.flying:
                broken: list[tuple[Piece, float]] = []
                while pending and len(self.flying) < self.window and not broken:
                    piece = pending.popleft()
                    try:
                        self._submit(piece, finish)
                    except BrokenExecutor:
                        broken.append((piece, time.perf_counter()))
                if not broken:
                    broken = self._receive(finish)
                if broken:
                    self._recover(broken + self._drain(finish), finish)
        except BaseException:
            self._abandon()
            raise
        finally:
            self.executor_shutdown()

    def _submit(self, piece: Piece, finish: Callable[[Piece, PieceResult, float], None]) -> None:
        try:
            task = piece.task(self.figures)
        except WireplanError as exc:  # its files went, or changed
            finish(piece, PieceResult(piece.name, "failed", error=one_line(str(exc))), 0.0)
            return
        future = self.executor.submit(plan_piece, task)
        self.flying[id(future)] = (future, piece, time.perf_counter())
        future.add_done_callback(self.done.put)

    def _receive(self, finish: Callable[[Piece, PieceResult, float], None]) -> list[tuple[Piece, float]]:
        """Wait for one piece and record it; returns it (with when it was handed to the engine)
        when its pool broke instead."""
        future = self.done.get()
        if id(future) not in self.flying:  # a future of a pool already recovered from
            return []
        future, piece, started = self.flying.pop(id(future))
        outcome = self._outcome(future, piece)
        if outcome is None:
            return [(piece, started)]
        finish(piece, outcome, time.perf_counter() - started)
        return []

    def _drain(self, finish: Callable[[Piece, PieceResult, float], None]) -> list[tuple[Piece, float]]:
        """Wait for every piece in flight (a broken pool fails them all, soon), recording those that
        came back; returns the others."""
        broken = []
        for future, piece, started in self.flying.values():
            outcome = self._outcome(future, piece)
            if outcome is None:
                broken.append((piece, started))
            else:
                finish(piece, outcome, time.perf_counter() - started)
        self.flying.clear()
        return broken

    @staticmethod
    def _outcome(future: Any, piece: Piece) -> PieceResult | None:
        """The result of ``future`` (waiting for it); None when its pool broke."""
        try:
            result: PieceResult = future.result()
            return result
        except BrokenExecutor:
            return None
        except Exception as exc:
            if _is_killed_worker(exc):
                return PieceResult(
                    piece.name,
                    "crashed",
                    error=f"the worker process died planning this piece: {type(exc).__name__}: {one_line(str(exc))}",
                )
            return PieceResult(
                piece.name,
                "failed",
                error=f"the engine did not run this piece: {type(exc).__name__}: {one_line(str(exc))}",
            )

    def _recover(self, broken: list[tuple[Piece, float]], finish: Callable[[Piece, PieceResult, float], None]) -> None:
        """Plan each piece of a broken pool alone, then go on in a new pool of the batch's own."""
        self.executor_shutdown()
        for piece, started in broken:
            try:
                result = plan_alone(piece.task(self.figures))
            except WireplanError as exc:
                result = PieceResult(piece.name, "failed", error=one_line(str(exc)))
            finish(piece, result, time.perf_counter() - started)
        self.executor, self.own = local_pool(self.workers), True
        self.window = self.in_flight if self.in_flight is not None else self._window()

    def executor_shutdown(self) -> None:
        """Shut the batch's own pool down (an executor given is left to its owner)."""
        if self.own and isinstance(self.executor, ProcessPoolExecutor):
            self.executor.shutdown(wait=True, cancel_futures=True)

    def _abandon(self) -> None:
        """Cancel every piece in flight (an interrupt)."""
        for future, _, _ in self.flying.values():
            future.cancel()
        self.flying.clear()
