"""Plan one piece in a worker process: :func:`plan_piece`, and :func:`plan_alone` in a process of its own.

:func:`plan_piece` is what every engine runs (a process of the local pool, a Dask worker): it
writes the task's mesh into a scratch folder of the worker's machine, plans the piece, writes
its plan there (the files naming their final paths in the piece's folder) and returns the files'
bytes, for the batch to write the folder whole. It never raises for a piece that cannot be
planned: its result says ``"failed"`` with the one-line error (and, for an exception that is not
a :class:`~planner.errors.WireplanError`, a bug, the traceback). BLAS and OpenMP run on one
thread while a piece plans (``threadpoolctl``): the pieces are the parallelism, and a thread
pool per worker only oversubscribes the cores (two workers on two cores each planned 14 % slower
with OpenBLAS's two threads apiece; alone, a piece plans no slower on one thread).

:func:`plan_alone` plans a task in a new process and waits: a process that dies (a segfault,
``os._exit``, the out-of-memory killer) gives a ``"crashed"`` result naming its exit status or
signal. The batch uses it for the pieces that were in flight when a pool's process died.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Literal

from threadpoolctl import threadpool_limits

from planner import jobs
from planner.batch._pieces import PieceTask, one_line
from planner.config import parse_config
from planner.errors import WireplanError
from planner.outputs import Staging
from planner.version import __version__

Status = Literal["planned", "failed", "crashed"]


@dataclass(frozen=True)
class PieceResult:
    """What planning one piece gave: ``status``; for a planned piece its job's ``summary`` and
    ``files`` (path inside the piece's folder → bytes); the worker's seconds planning
    (``plan_time_s``) and writing (``write_time_s``); whether its ``figures`` were written; the
    ``worker`` (``host:pid``); for a piece that did not plan, the one-line ``error`` (and the
    ``traceback`` of a bug)."""

    name: str
    status: Status
    summary: dict[str, Any] = field(default_factory=dict)
    files: dict[str, bytes] = field(default_factory=dict)
    plan_time_s: float | None = None
    write_time_s: float | None = None
    figures: bool = True
    worker: str = ""
    error: str | None = None
    traceback: str | None = None


def worker_name() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def plan_piece(task: PieceTask) -> PieceResult:
    """Plan, write and read back the piece ``task`` (see the module docstring); never raises for
    the piece's own failure."""
    if task.version != __version__:
        return PieceResult(
            task.name,
            "failed",
            worker=worker_name(),
            error=f"this worker runs wireplan {__version__}, the batch wireplan {task.version}: install one version",
        )
    with tempfile.TemporaryDirectory(prefix="wireplan-piece-") as scratch:
        mesh = _write_mesh(task, Path(scratch))
        try:
            with threadpool_limits(limits=1):  # the pieces are the parallelism (module docstring)
                return _plan(task, mesh, Path(scratch) / "plan")
        except Exception as exc:  # the piece's failure is its row, not the batch's end
            message = one_line(str(exc))
            if mesh is not None and task.mesh_path is not None:
                message = message.replace(str(mesh), task.mesh_path)  # the file the user knows
            if isinstance(exc, WireplanError):
                return PieceResult(task.name, "failed", worker=worker_name(), error=message)
            return PieceResult(
                task.name,
                "failed",
                worker=worker_name(),
                error=f"internal error (a bug, please report it with batch.json's traceback): "
                f"{type(exc).__name__}: {message}",
                traceback=traceback.format_exc(),
            )


def _write_mesh(task: PieceTask, scratch: Path) -> Path | None:
    """The task's mesh written into ``scratch`` under its own file name (None: no mesh)."""
    if task.mesh is None or task.mesh_path is None:
        return None
    path = scratch / "design" / Path(task.mesh_path).name
    path.parent.mkdir()
    path.write_bytes(task.mesh)
    return path


def _plan(task: PieceTask, mesh: Path | None, out: Path) -> PieceResult:
    data = task.data
    if mesh is not None:
        data = {**data, "job": {**data["job"], "design": str(mesh)}}
    config = parse_config(data, task.source)
    start = time.perf_counter()
    plan = jobs.plan(config)
    planned = time.perf_counter()
    out.mkdir()
    files = jobs.write_plan(config, plan, Staging(out, Path(task.target)), figures=task.figures)
    summary = jobs.summary(config, plan, files)
    contents = {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    return PieceResult(
        task.name,
        "planned",
        summary=summary,
        files=contents,
        plan_time_s=planned - start,
        write_time_s=time.perf_counter() - planned,
        figures=task.figures,
        worker=worker_name(),
    )


def plan_alone(task: PieceTask) -> PieceResult:
    """Plan ``task`` in a new (spawned) process and wait for it; a process that dies before it
    answers gives a ``"crashed"`` result naming its exit status or signal."""
    context = multiprocessing.get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_answer, args=(task, send), name=f"wireplan piece {task.name}", daemon=True)
    process.start()
    send.close()
    try:
        result: PieceResult | None = receive.recv()
    except EOFError:  # the process died without answering
        result = None
    finally:
        receive.close()
        process.join()
    if result is None:
        return PieceResult(
            task.name, "crashed", error=f"the worker process died planning this piece, alone too ({death(process)})"
        )
    return result


def _answer(task: PieceTask, send: Connection) -> None:
    send.send(plan_piece(task))
    send.close()


def death(process: multiprocessing.process.BaseProcess) -> str:
    """How ``process`` ended: ``"signal 11, SIGSEGV"`` or ``"exit status 3"``."""
    code = process.exitcode
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"signal {-code}, {signal.Signals(-code).name}"
        except ValueError:
            return f"signal {-code}"
    return f"exit status {code}"
