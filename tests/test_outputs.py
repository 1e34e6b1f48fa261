"""Output paths are checked before work starts and folders are written whole or not at all."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from planner.errors import OutputError, WireplanError
from planner.outputs import MARKER, check_output_dir, check_output_file, staged, staged_dir


def test_output_error_is_a_wireplan_error_and_kept_in_export() -> None:
    from planner.curves import export

    assert issubclass(OutputError, WireplanError)
    assert export.OutputError is OutputError


def test_check_output_dir_refuses_an_existing_file(tmp_path: Path) -> None:
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(OutputError, match="a file of that name exists"):
        check_output_dir(f)


def test_check_output_dir_refuses_proc() -> None:
    with pytest.raises(OutputError, match="cannot write"):
        check_output_dir("/proc/x")


def test_check_output_dir_accepts_new_nested_folder_and_leaves_nothing(tmp_path: Path) -> None:
    assert check_output_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert list(tmp_path.iterdir()) == []


def test_a_figure_path_gets_the_writers_suffix(tmp_path: Path) -> None:
    from planner.plots import check_figure_path

    assert check_figure_path(tmp_path / "myplot") == tmp_path / "myplot.png"
    assert check_figure_path(tmp_path / "plot.svg") == tmp_path / "plot.svg"


def test_check_output_file_refuses_a_folder_and_a_missing_folder(tmp_path: Path) -> None:
    from planner.plots import check_figure_path

    (tmp_path / "adir.png").mkdir()
    with pytest.raises(OutputError, match="it is a folder"):
        check_figure_path(tmp_path / "adir")
    with pytest.raises(OutputError, match="does not exist"):
        check_output_file(tmp_path / "nope" / "x.png")
    with pytest.raises(OutputError):
        check_output_file("/proc/x.gif")


def test_staged_dir_appears_whole(tmp_path: Path) -> None:
    out = tmp_path / "report"
    with staged_dir(out) as st:
        (st.path / "a.txt").write_text("a")
        assert not out.exists()
        assert st.final(st.path / "a.txt") == out / "a.txt"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert (out / "a.txt").read_text() == "a"


def test_staged_dir_replaces_an_old_folder_whole(tmp_path: Path) -> None:
    out = tmp_path / "report"
    with staged_dir(out) as st:
        (st.path / "stale.txt").write_text("old")
    with staged_dir(out) as st:
        (st.path / "new.txt").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "new.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["report"]


def test_a_folder_wireplan_did_not_write_is_never_replaced(tmp_path: Path, monkeypatch) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match="holds files wireplan did not write"):
        with staged_dir(mine):
            pass
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]
    monkeypatch.chdir(mine)
    for here in (".", "..", str(tmp_path)):
        with pytest.raises(OutputError, match="the current folder or one of its parents"):
            check_output_dir(here)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert check_output_dir(empty) == empty  # an empty folder may be written


def test_empty_output_paths_are_refused() -> None:
    with pytest.raises(OutputError, match="must not be empty"):
        check_output_dir("")
    with pytest.raises(OutputError, match="must not be empty"):
        check_output_file("")


def test_missing_parents_are_made_only_when_the_folder_is_complete(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError):
        with staged_dir(tmp_path / "a" / "b" / "report") as st:
            (st.path / "x").write_text("x")
            raise RuntimeError("failed")
    assert list(tmp_path.iterdir()) == []
    with staged_dir(tmp_path / "a" / "b" / "report") as st:
        (st.path / "x").write_text("x")
    assert (tmp_path / "a" / "b" / "report" / "x").read_text() == "x"
    assert [p.name for p in tmp_path.iterdir()] == ["a"]


def test_staged_joins_an_open_staging(tmp_path: Path) -> None:
    with staged_dir(tmp_path / "run") as outer:
        with staged(outer) as inner:
            assert inner is outer
            (inner.path / "plan.csv").write_text("p")
        (outer.path / "log.csv").write_text("l")
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [MARKER, "log.csv", "plan.csv"]
    with staged(tmp_path / "alone") as st:
        (st.path / "a").write_text("a")
    assert (tmp_path / "alone" / "a").exists()


def test_staged_dir_failure_leaves_the_target_as_it_was(tmp_path: Path) -> None:
    out = tmp_path / "report"
    with staged_dir(out) as st:
        (st.path / "keep.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with staged_dir(out) as st:
            (st.path / "half.txt").write_text("half")
            raise RuntimeError("planning failed")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "keep.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    with pytest.raises(KeyboardInterrupt):
        with staged_dir(tmp_path / "new") as st:
            (st.path / "x").write_text("x")
            raise KeyboardInterrupt
    assert not (tmp_path / "new").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["report"]


def test_staged_dir_turns_oserror_into_output_error(tmp_path: Path) -> None:
    with pytest.raises(OutputError):
        with staged_dir(tmp_path / "r") as st:
            os.rmdir(st.path / "missing")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("path", [".", "..", "/", "a\0b"])
def test_a_path_that_cannot_name_a_file_is_an_output_error(path: str) -> None:
    from planner.plots import check_figure_path

    with pytest.raises(OutputError, match="cannot write"):
        check_output_file(path)
    with pytest.raises(OutputError, match="cannot write"):
        check_figure_path(path)
