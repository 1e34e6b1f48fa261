"""Output paths: checked before any work starts, written so that a failure leaves nothing.

Every command that writes files follows two rules:

1. **Check first.** :func:`check_output_file` and :func:`check_output_dir` are called while
   the arguments are read, before planning or streaming starts. They prove the target can be
   written by creating (and removing) a scratch file or folder next to it, so a read-only
   folder, ``/proc``, an existing file where a folder is wanted (or the reverse) is refused
   at once with :class:`~planner.errors.OutputError`, not after minutes of work.
2. **Nothing half-written.** :func:`staged_dir` yields a hidden scratch folder beside the
   target (in its nearest existing parent); the caller writes every file into it. Only when
   the block completes is the scratch folder renamed onto the target (an existing target
   folder is replaced whole);
   if the block raises, the scratch folder is removed and the target is left as it was.
   Every staged folder holds a marker file, :data:`MARKER`; an existing folder is replaced
   only when it is empty or carries the marker (a folder wireplan wrote before), so
   ``--out .`` or ``--out ~/Documents`` is refused instead of wiping someone's files.

Files inside a report folder should name each other relative to the folder (``"trajectory.csv"``,
not ``"/tmp/.x.partial-…/trajectory.csv"``): use :meth:`Staging.final` to report paths.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from planner.errors import OutputError

#: The file every staged folder holds: it marks a folder wireplan may replace whole.
MARKER = ".wireplan-output"


def _writable_parent(target: Path) -> Path:
    """The nearest existing ancestor of ``target``, proven writable by a scratch folder."""
    parent = target.parent
    while not parent.exists():
        if parent == parent.parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"cannot write {str(target)!r}: {str(parent)!r} is not a folder")
    try:
        scratch = tempfile.mkdtemp(prefix=".wireplan-check-", dir=parent)
    except OSError as exc:
        raise OutputError(
            f"cannot write {str(target)!r}: the folder {str(parent)!r} does not accept new entries "
            f"({exc.strerror or exc})"
        ) from exc
    os.rmdir(scratch)
    return parent


@contextmanager
def writing(path: str | os.PathLike[str]) -> Iterator[None]:
    """Turn an ``OSError`` raised while writing ``path`` into an :class:`OutputError` naming it."""
    try:
        yield
    except OSError as exc:
        raise OutputError(f"cannot write {os.fspath(path)!r}: {exc.strerror or exc}") from exc


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` can be made (or replaced) as an output folder; returns it.

    Raises :class:`OutputError` when ``path`` is empty or an existing file, when it is an
    existing folder that may not be replaced (it holds the current folder, or files without
    the :data:`MARKER` of a folder wireplan wrote), or when the folder that would hold it
    does not accept new entries.
    """
    target = _nonempty(path)
    if target.exists() and not target.is_dir():
        raise OutputError(f"cannot write {str(target)!r}: a file of that name exists, and a folder is needed")
    if target.is_dir():
        _replaceable(target)
    _writable_parent(target)
    return target


def _nonempty(path: str | os.PathLike[str]) -> Path:
    text = os.fspath(path)
    if not text:
        raise OutputError("an output path must not be empty")
    if "\0" in text:
        raise OutputError(f"cannot write {text!r}: a path cannot hold a NUL character")
    return Path(path)


def file_name(path: str | os.PathLike[str]) -> Path:
    """``path`` as the name of a file: refused when empty or when it can only name a folder."""
    target = _nonempty(path)
    if target.name in ("", ".", ".."):
        raise OutputError(f"cannot write {os.fspath(path)!r}: it names a folder, and a file is needed")
    return target


def _replaceable(folder: Path) -> None:
    """Refuse to replace ``folder`` unless it is empty or a folder wireplan wrote (has MARKER)."""
    here = Path.cwd().resolve()
    resolved = folder.resolve()
    if resolved == here or resolved in here.parents:
        raise OutputError(
            f"cannot write {str(folder)!r}: it is the current folder or one of its parents "
            "(it would be replaced whole); give a new folder"
        )
    try:
        foreign = not (folder / MARKER).is_file() and any(folder.iterdir())
    except OSError as exc:
        raise OutputError(f"cannot write {str(folder)!r}: {exc.strerror or exc}") from exc
    if foreign:
        raise OutputError(
            f"cannot write {str(folder)!r}: the folder exists and holds files wireplan did "
            "not write (it would be replaced whole); give a new or empty folder"
        )


def check_output_file(path: str | os.PathLike[str]) -> Path:
    """Check that the file ``path`` can be written; returns it.

    Raises :class:`OutputError` when it is an existing folder or its folder does not exist
    or does not accept new files. A figure's real name (``.png`` added to a name without a
    suffix) is :func:`planner.plots.figure_path`; :func:`planner.plots.check_figure_path`
    checks it.
    """
    target = file_name(path)
    if target.is_dir():
        raise OutputError(f"cannot write {str(target)!r}: it is a folder, and a file is needed")
    if not target.parent.is_dir():
        raise OutputError(f"cannot write {str(target)!r}: the folder {str(target.parent)!r} does not exist")
    _writable_parent(target)
    return target


@dataclass(frozen=True)
class Staging:
    """A scratch folder (``path``) that becomes ``target`` when the staged block completes."""

    path: Path
    target: Path

    def final(self, file: str | os.PathLike[str]) -> Path:
        """Where ``file`` (inside :attr:`path`) will be once the folder is in place."""
        return self.target / Path(file).relative_to(self.path)


@contextmanager
def staged_dir(path: str | os.PathLike[str]) -> Iterator[Staging]:
    """Write a folder whole or not at all (see the module docstring).

    Yields a :class:`Staging`; write into ``staging.path``. On success the scratch folder
    replaces ``path``; on any exception it is removed and the exception propagates.
    ``OSError`` raised while writing or renaming becomes :class:`OutputError`.
    """
    target = check_output_dir(path)
    try:  # in the nearest existing folder: missing parents are made only when the folder is complete
        scratch = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=_writable_parent(target)))
    except OSError as exc:
        raise OutputError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from exc
    try:
        try:
            (scratch / MARKER).write_text(
                "Written by wireplan; writing this folder again replaces it whole.\n", encoding="utf-8"
            )
            yield Staging(scratch, target)
        except OSError as exc:
            raise OutputError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from exc
        _replace(scratch, target)
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise


@contextmanager
def staged(out: str | os.PathLike[str] | Staging) -> Iterator[Staging]:
    """Write into ``out``: an open :class:`Staging` is used as it is (the caller's block puts
    it in place), a path is staged here (:func:`staged_dir`). Lets a writer of one report
    folder also write its files into a larger folder that is being staged."""
    if isinstance(out, Staging):
        yield out
        return
    with staged_dir(out) as staging:
        yield staging


def _replace(scratch: Path, target: Path) -> None:
    """Move ``scratch`` onto ``target``, replacing an existing folder of that name whole."""
    old: Path | None = None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            os.rmdir(old)
            os.rename(target, old)
        os.rename(scratch, target)
    except OSError as exc:
        if old is not None and not target.exists():
            os.rename(old, target)
        raise OutputError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from exc
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
