"""Production batches: plan many pieces (one cell config, many designs) on a pool or a Dask cluster.

:func:`plan_batch` plans each design (a mesh for a hot-blade cell, a TOML table or config for
any cell: :mod:`planner.batch._pieces`) in a worker process, writes each piece's plan whole into
``DIR/<name>-<hash12>/`` (the hash of the cell config, the design and the wireplan version, so a
re-run skips finished pieces), and keeps a table (``batch.csv``, ``batch.json``:
:mod:`planner.batch._table`) of each piece's status, key figures, plan time and error. The
engine is any executor (``concurrent.futures``, a ``dask.distributed`` ``Client``); by default a
pool of the batch's own (:func:`local_pool`). A piece that fails or crashes its worker does not
stop the batch (:mod:`planner.batch._run`). docs/batch.md has the formats and rules.
"""

from __future__ import annotations

from planner.batch._engines import BatchError, Engine, dask_client, default_workers, local_pool
from planner.batch._pieces import (
    HASH_DIGITS,
    KIND_ORDER,
    MESH_SUFFIXES,
    Piece,
    PieceTask,
    content_hash,
    hand_out_order,
    read_pieces,
)
from planner.batch._run import (
    BATCH_MARKER,
    CSV_FILE,
    JSON_FILE,
    PIECE_FILE,
    BatchResult,
    check_batch_dir,
    plan_batch,
)
from planner.batch._table import STATUSES, SUCCEEDED, format_table
from planner.batch._worker import PieceResult, plan_alone, plan_piece

__all__ = [
    "BATCH_MARKER",
    "CSV_FILE",
    "HASH_DIGITS",
    "JSON_FILE",
    "KIND_ORDER",
    "MESH_SUFFIXES",
    "PIECE_FILE",
    "STATUSES",
    "SUCCEEDED",
    "BatchError",
    "BatchResult",
    "Engine",
    "Piece",
    "PieceResult",
    "PieceTask",
    "check_batch_dir",
    "content_hash",
    "dask_client",
    "default_workers",
    "format_table",
    "hand_out_order",
    "local_pool",
    "plan_alone",
    "plan_batch",
    "plan_piece",
    "read_pieces",
]
