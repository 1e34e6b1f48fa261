"""The README's examples stay true: its Python tour runs, its CLI lines parse, the cheap ones run."""

import re
import shlex
from pathlib import Path

import pytest

from planner.cli import build_parser, main

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def _cli_lines():
    lines = [ln.strip() for block in _blocks("bash") for ln in block.splitlines()]
    return [ln for ln in lines if ln.startswith("wireplan ")]


def test_python_tour_runs(monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parents[1])  # the tour reads configs/ as a user would
    (code,) = [b for b in _blocks("python") if "import" in b][:1]
    exec(compile(code, "README.md", "exec"), {})


@pytest.mark.parametrize("line", _cli_lines())
def test_cli_examples_parse(line):
    args = build_parser().parse_args(shlex.split(line)[1:])
    assert callable(args.handler)


@pytest.mark.parametrize("line", [ln for ln in _cli_lines() if ln.split()[1] in ("fairness", "cbs", "gnb", "rod3d")])
def test_cheap_cli_examples_run(line, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(shlex.split(line)[1:]) == 0


ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.name)
def test_local_links_and_figures_exist(document):
    """Every relative link and image of the project's documents names a file of the checkout
    (a figure left out of git, say by a *.png ignore rule, fails in a fresh clone)."""
    targets = re.findall(r"\]\(([^)\s]+)\)", document.read_text(encoding="utf-8"))
    local = [t.split("#")[0] for t in targets if not re.match(r"[a-z]+:", t) and not t.startswith("#")]
    missing = [t for t in local if not (document.parent / t).exists()]
    assert local or document.name != "README.md"
    assert not missing, f"{document.name} links to missing files: {missing}"
