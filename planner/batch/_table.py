"""The batch's table: one row per piece, written as ``batch.csv`` and ``batch.json`` (and in words).

A row (a dict; ``batch.json``'s ``pieces``) holds ``piece``, ``status`` (:data:`STATUSES`),
``design``, ``folder`` and ``hash`` (the content hash, 64 hex digits), the job's key figures from
its summary (``job``, ``duration_s`` of motion, ``samples``, ``max_deviation_mm`` and
``rms_deviation_mm`` where the job reports them: the hot-blade job's cut against its design, the
blade job's followed path; ``min_stability_margin`` and ``min_spatial_stability_margin``, the
smallest stability margins (μL²/EI, > 0 stable) in the plane and in space of the wire and
hot-blade jobs, the spatial one empty where the wire job's check is planar only;
``peak_speeds_rad_s``: each joint's peak speed, rad/s, the hot-blade feed in motor rad/s),
whether its ``figures`` were written, the worker's ``plan_time_s`` and ``write_time_s``, the
batch's ``wall_s`` (from handing the piece to the engine to its folder written, its wait in the
engine's queue included), the ``worker`` (``host:pid``) and, for a piece that did not plan, its
one-line ``error`` (a bug's ``traceback`` in ``batch.json``). ``batch.csv`` has the same
columns, the peak speeds one per joint (``peak_<joint>_rad_s``).
Both files are replaced whole (written beside, then renamed): when a batch starts, at most once a
second while its pieces finish, and when it ends (:mod:`planner.batch._run`).
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from planner.batch._worker import PieceResult
from planner.outputs import writing

#: A piece's status: planned by this run, reused (planned by an earlier run with the same content
#: hash), failed (an error, its row says which), crashed (its worker process died, alone too),
#: pending (not planned: the batch was interrupted).
STATUSES = ("planned", "reused", "failed", "crashed", "pending")
#: The statuses of a finished piece.
SUCCEEDED = ("planned", "reused")

_FIRST = (
    "piece",
    "status",
    "job",
    "duration_s",
    "max_deviation_mm",
    "rms_deviation_mm",
    "min_stability_margin",
    "min_spatial_stability_margin",
)
_LAST = ("figures", "plan_time_s", "write_time_s", "wall_s", "worker", "folder", "hash", "design", "error")


def result_row(base: dict[str, Any], result: PieceResult, wall_s: float | None) -> dict[str, Any]:
    """The row of a piece (``base``: its ``piece``, ``design``, ``folder``, ``hash``) planned or
    not by ``result``, ``wall_s`` seconds after it was handed to the engine."""
    s = result.summary
    key_figures: dict[str, Any] = {}
    if result.status == "planned":
        facts = s.get(str(s.get("job")), {})  # the job's own facts: the wire job's "wire", ...
        facts = facts if isinstance(facts, dict) else {}
        key_figures = {
            "job": s.get("job"),
            "duration_s": s.get("duration_s"),
            "samples": s.get("samples"),
            "max_deviation_mm": s.get("max_deviation_mm"),
            "rms_deviation_mm": s.get("rms_deviation_mm"),
            "min_stability_margin": facts.get("min_stability_margin"),
            "min_spatial_stability_margin": facts.get("min_spatial_stability_margin"),
            "peak_speeds_rad_s": {j["name"]: j["peak_velocity_rad_s"] for j in s.get("joints", [])},
            "figures": result.figures,
        }
    row = {
        **base,
        "folder": base["folder"] if result.status == "planned" else None,  # only a planned piece has one
        "status": result.status,
        **key_figures,
        "plan_time_s": result.plan_time_s,
        "write_time_s": result.write_time_s,
        "wall_s": wall_s,
        "worker": result.worker,
        "error": result.error,
    }
    if result.traceback is not None:
        row["traceback"] = result.traceback
    return row


def columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The CSV columns: the first ones, a peak speed per joint (in the order the pieces name
    them), the last ones."""
    joints = list(dict.fromkeys(name for row in rows for name in row.get("peak_speeds_rad_s") or {}))
    return [*_FIRST, *(f"peak_{name}_rad_s" for name in joints), *_LAST]


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


def csv_text(rows: Sequence[dict[str, Any]]) -> str:
    """``batch.csv``: a header and a line per row (numbers to 10 significant digits; empty: none)."""
    names = columns(rows)
    buffer = io.StringIO()
    out = csv.writer(buffer, lineterminator="\n")
    out.writerow(names)
    for row in rows:
        speeds = row.get("peak_speeds_rad_s") or {}
        flat = {**row, **{f"peak_{name}_rad_s": v for name, v in speeds.items()}}
        out.writerow([_cell(flat.get(name)) for name in names])
    return buffer.getvalue()


def counts(rows: Sequence[dict[str, Any]]) -> dict[str, int]:
    """How many pieces have each status."""
    return {status: sum(row["status"] == status for row in rows) for status in STATUSES}


def replace_file(path: Path, text: str) -> Path:
    """Write ``text`` into ``path`` whole: into a scratch file beside it, then renamed onto it."""
    with writing(path):
        handle, scratch = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.parent)
        try:
            os.chmod(handle, 0o666 & ~_umask())  # as open() would make it (mkstemp's is private)
            with os.fdopen(handle, "w", encoding="utf-8", newline="") as stream:
                stream.write(text)
            os.replace(scratch, path)
        except BaseException:
            Path(scratch).unlink(missing_ok=True)
            raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def format_table(report: dict[str, Any]) -> str:
    """The batch report (``batch.json``'s content) in words: the counts, a line per piece, the files."""
    c = report["counts"]
    lines = [
        f"batch of {len(report['pieces'])} pieces on cell {report['cell']!r} in {report['out']}: "
        + ", ".join(f"{c[s]} {s}" for s in STATUSES if c[s] or s in ("planned", "failed"))
    ]
    width = max([5, *(len(row["piece"]) for row in report["pieces"])])
    lines.append(f"  {'piece':<{width}}  {'status':<8}  {'motion s':>9}  {'max dev mm':>10}  {'plan s':>7}  error")
    for row in report["pieces"]:
        lines.append(
            f"  {row['piece']:<{width}}  {row['status']:<8}  {_number(row.get('duration_s'), '9.2f')}  "
            f"{_number(row.get('max_deviation_mm'), '10.4f')}  {_number(row.get('plan_time_s'), '7.2f')}  "
            f"{row.get('error') or ''}".rstrip()
        )
    lines += [f"  wrote {f}" for f in report["files"]]
    return "\n".join(lines)


def _number(value: Any, spec: str) -> str:
    width = int(spec.split(".")[0])
    return format(value, spec) if isinstance(value, (int, float)) else "-".rjust(width)


def json_text(report: dict[str, Any]) -> str:
    """``batch.json``: the report, indented."""
    return json.dumps(report, indent=2) + "\n"
