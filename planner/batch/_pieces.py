"""The pieces of a batch: one cell config and many designs, each read once into a :class:`PieceTask`.

A **design** is one file (docs/batch.md):

* a triangle mesh (``.stl``, ``.obj``, ``.ply``), for a hot-blade cell: the piece is the cell
  with its ``[job] design`` replaced by the mesh (and its ``[[job.station]]`` tables, if any,
  removed);
* a TOML file (``.toml``): its top-level tables replace the cell's tables of the same name. A
  file holding a ``[job]`` table alone replaces the cell's job whole; one holding ``[hotblade]``
  alone changes the blade and keeps the job; one holding every table is a whole cell config. A
  relative ``design`` in its ``[job]`` names a mesh beside the design file (in the cell's own
  ``[job]``, beside the cell config).

A piece is named by its design file's stem (``part_017.stl`` → ``part_017``) and written into
``DIR/<name>-<hash12>/``, the first 12 hex digits of its **content hash**: the SHA-256 of the
package version, the cell config's bytes, the design file's bytes and the bytes of the mesh the
piece's job reads, when that is another file. Any change to one of them gives the piece a new
folder; the same bytes always give the same folder, wherever the files lie.

Everything a worker needs travels in the task (the config as parsed TOML, the mesh's bytes), so
a worker on another machine reads no file of the batch's machine.

The pieces are handed to the engine the longest expected first (:func:`hand_out_order`), so
that a long piece does not start last while the other workers idle; the table keeps the
designs' order.
"""

from __future__ import annotations

import copy
import hashlib
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from planner.config import HotBladeJob, parse_config
from planner.errors import InputError, WireplanError
from planner.version import __version__

#: The design files read as triangle meshes (hot-blade cells).
MESH_SUFFIXES = (".stl", ".obj", ".ply")
#: Hex digits of the content hash in a piece's folder name.
HASH_DIGITS = 12
#: The job kinds by a piece's expected cost, the costliest first (:func:`hand_out_order`; on this
#: 2-core machine a shipped hot-blade piece plans and writes in about 10 s, a wire piece in
#: about 2 s, a blade piece in about 1 s; their planning alone takes about 3, 0.4 and 0.06 s,
#: the rest is their figures: benchmarks/bench_batch.py).
KIND_ORDER = ("hotblade", "wire", "blade")


@dataclass(frozen=True)
class PieceTask:
    """What a worker needs to plan one piece, with no file of the batch's machine.

    ``data`` is the piece's cell config as parsed TOML (its ``job.design``, if any, the mesh's
    path on the batch's machine, ``mesh_path``, whose bytes are ``mesh``); ``source`` names the
    piece's config in error messages; ``target`` is the piece's folder on the batch's machine,
    which the files written name (a plan's ``summary.json`` lists its files' final paths);
    ``version`` is the wireplan version of the batch, which the worker's must equal;
    ``figures``: whether the plan's figures are written (the job's tables and summary always are).
    """

    name: str
    data: dict[str, Any]
    source: str
    target: str
    version: str
    mesh: bytes | None = None
    mesh_path: str | None = None
    figures: bool = True


@dataclass(frozen=True)
class Piece:
    """One design of a batch: its ``name`` and ``design`` file and, when it could be read and its
    config is valid, its content hash ``digest`` (64 hex digits), ``folder``, its config as parsed
    TOML (``data``, named ``source`` in errors) and the mesh its job reads (``mesh_path``), with
    the cell config's bytes and the ``version`` it was hashed with, its job's ``kind`` and
    ``size``, the bytes of its design and mesh (:func:`hand_out_order`); otherwise the one-line
    ``error`` saying why it cannot be planned. The files' bytes are read again for the task
    (:meth:`task`), so that a batch of thousands of meshes holds only those in flight."""

    name: str
    design: Path
    digest: str | None = None
    folder: Path | None = None
    data: dict[str, Any] | None = None
    source: str = ""
    mesh_path: Path | None = None
    cell_bytes: bytes = field(default=b"", repr=False)
    version: str = __version__
    kind: str = ""
    size: int = 0
    error: str | None = None

    def task(self, figures: bool = True) -> PieceTask:
        """The worker's task (writing the plan's figures or not), its files read again;
        :class:`~planner.errors.InputError` when they cannot be read or changed since the piece
        was hashed (its folder would be another)."""
        assert self.data is not None and self.folder is not None and self.digest is not None
        raw, mesh = _read(self.design, self.mesh_path)
        if content_hash(self.version, self.cell_bytes, raw, None if mesh is raw else mesh) != self.digest:
            raise InputError(f"the design {str(self.design)!r} or its mesh changed while the batch ran: run it again")
        return PieceTask(
            name=self.name,
            data=self.data,
            source=self.source,
            target=str(self.folder),
            version=self.version,
            mesh=mesh,
            mesh_path=None if self.mesh_path is None else str(self.mesh_path),
            figures=figures,
        )


def _read(design: Path, mesh_path: Path | None) -> tuple[bytes, bytes | None]:
    """The design's bytes and those of the mesh its piece reads (the same object when the design is
    the mesh); :class:`~planner.errors.InputError` naming a file that cannot be read."""
    try:
        raw = design.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the design {str(design)!r}: {exc.strerror or exc}") from exc
    if mesh_path is None:
        return raw, None
    if mesh_path.resolve() == design.resolve():
        return raw, raw
    try:
        return raw, mesh_path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the mesh {str(mesh_path)!r}: {exc.strerror or exc}") from exc


def one_line(message: str) -> str:
    """``message`` on one line (the form of a piece's error in the batch's table)."""
    return " ".join(line.strip() for line in message.splitlines() if line.strip())


def content_hash(version: str, cell: bytes, design: bytes, referenced: bytes | None) -> str:
    """SHA-256 (hex) of the version, the cell config's and the design's bytes, and the bytes of
    the mesh the piece reads when it is another file than the design (``referenced``); each part
    length-prefixed, so that no two different inputs share their bytes."""
    h = hashlib.sha256(b"wireplan batch piece\0")
    for part in (version.encode("utf-8"), cell, design, b"" if referenced is None else b"\1" + referenced):
        h.update(len(part).to_bytes(8, "big"))
        h.update(part)
    return h.hexdigest()


def piece_names(designs: Sequence[Path]) -> list[str]:
    """The piece name of each design (its file's stem); :class:`~planner.errors.InputError` when
    two designs share a name (their folders and rows could not be told apart) or none is given."""
    if not designs:
        raise InputError("a batch needs at least one design")
    seen: dict[str, Path] = {}
    for design in designs:
        name = design.stem
        if name in seen:
            same = "is given twice" if seen[name] == design else f"and {str(seen[name])!r} share the name {name!r}"
            raise InputError(f"the designs {str(design)!r} {same}; every piece needs a name of its own (its stem)")
        seen[name] = design
    return list(seen)


def read_pieces(
    cell: Path, cell_bytes: bytes, designs: Sequence[Path], out: Path, version: str = __version__
) -> list[Piece]:
    """Every design's :class:`Piece` for the cell config ``cell`` (whose file's bytes are
    ``cell_bytes``, a valid config) in the batch folder ``out``. A design that cannot be read,
    whose format is unknown or whose piece's config is invalid gives a piece with its ``error``
    (nothing of it is planned); the names are checked first (:func:`piece_names`)."""
    cell_data = tomllib.loads(cell_bytes.decode("utf-8"))
    _absolute_design(cell_data, cell.parent)
    return [
        _piece(name, design, cell, cell_data, cell_bytes, out, version)
        for name, design in zip(piece_names(designs), designs)
    ]


def _piece(
    name: str, design: Path, cell: Path, cell_data: dict[str, Any], cell_bytes: bytes, out: Path, version: str
) -> Piece:
    source = f"{cell} with {design}"
    try:
        raw, _ = _read(design, None)
        data = _piece_data(cell_data, design, raw)
        config = parse_config(data, source)
        mesh_path = config.job.design if isinstance(config.job, HotBladeJob) else None
        raw, mesh = _read(design, mesh_path)
    except WireplanError as exc:
        return Piece(name, design, error=one_line(str(exc)))
    referenced = None if mesh is raw else mesh
    digest = content_hash(version, cell_bytes, raw, referenced)
    folder = out / f"{name}-{digest[:HASH_DIGITS]}"
    size = len(raw) + (0 if referenced is None else len(referenced))
    return Piece(name, design, digest, folder, data, source, mesh_path, cell_bytes, version, config.job_kind, size)


def hand_out_order(pieces: Sequence[Piece]) -> list[Piece]:
    """``pieces`` in the order a batch hands them to its engine, the longest expected first: by
    job kind (:data:`KIND_ORDER`; another kind after these), then by :attr:`Piece.size`, the
    larger first (a larger mesh: more triangles to cut and check), then by name. A long piece
    handed out last would run alone at the end while the other workers idle."""

    def key(piece: Piece) -> tuple[int, int, str]:
        rank = KIND_ORDER.index(piece.kind) if piece.kind in KIND_ORDER else len(KIND_ORDER)
        return rank, -piece.size, piece.name

    return sorted(pieces, key=key)


def _piece_data(cell_data: dict[str, Any], design: Path, raw: bytes) -> dict[str, Any]:
    """The piece's config as parsed TOML: the cell's with the design's mesh or tables in it."""
    data = copy.deepcopy(cell_data)
    suffix = design.suffix.lower()
    if suffix in MESH_SUFFIXES:
        kind = data.get("cell", {}).get("job")
        if kind != "hotblade":
            raise InputError(
                f"the design {str(design)!r} is a mesh, the design of a hot-blade cell; this cell's job is "
                f"{kind!r}: give its designs as TOML files (a [job] table, or a whole config)"
            )
        job = dict(data.get("job", {}))
        job.pop("station", None)
        job["design"] = str(design.resolve())
        data["job"] = job
        return data
    if suffix != ".toml":
        raise InputError(
            f"the design {str(design)!r} is neither a mesh ({', '.join(MESH_SUFFIXES)}) nor a TOML file (.toml)"
        )
    try:
        tables = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(f"the design {str(design)!r} is not UTF-8 text, as a TOML file must be") from exc
    except ValueError as exc:  # TOMLDecodeError
        raise InputError(f"the design {str(design)!r} is not valid TOML: {exc}") from exc
    _absolute_design(tables, design.parent)
    data.update(tables)
    return data


def _absolute_design(data: dict[str, Any], folder: Path) -> None:
    """A relative ``job.design`` of ``data`` made absolute, relative to ``folder``."""
    job = data.get("job")
    if isinstance(job, dict) and isinstance(job.get("design"), str) and job["design"]:
        path = Path(job["design"])
        job["design"] = str(path if path.is_absolute() else (folder / path).resolve())
