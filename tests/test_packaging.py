"""What a wheel install needs: the built-in cells are package data, every data file is declared.

``.ci/run`` builds the wheel, installs it into a fresh environment and runs the main job
from outside the checkout; these tests catch the same slips in the suite, without a build.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path, PurePosixPath

from planner.config import builtin_config_dir, load_config

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]


def test_builtin_configs_are_package_data_found_through_importlib_resources() -> None:
    folder = resources.files("planner").joinpath("configs")
    names = sorted(entry.name for entry in folder.iterdir() if entry.name.endswith(".toml"))
    assert names == ["blade_cell.toml", "hotblade_cell.toml", "wire_cell.toml"]
    assert Path(str(folder)) == builtin_config_dir()
    for name, job in (("wire_cell", "wire"), ("blade_cell", "blade"), ("hotblade_cell", "hotblade")):
        assert load_config(builtin_config_dir() / f"{name}.toml").job_kind == job
    # the hot-blade cell's design mesh is package data too, next to its config
    assert folder.joinpath("hotblade_design.stl").is_file()


def test_checkout_configs_folder_is_the_package_data_not_a_copy() -> None:
    """README paths ``configs/wire_cell.toml`` keep working in a checkout, on the same files."""
    assert (ROOT / "configs").resolve() == builtin_config_dir().resolve()


def _owner(relative: PurePosixPath, packages: list[str]) -> str:
    """The deepest listed package whose folder holds ``relative`` (a path from the checkout root)."""
    folders = [p for p in packages if relative.parts[: len(p.split("."))] == tuple(p.split("."))]
    assert folders, f"{relative} is in no listed package"
    return max(folders, key=lambda p: p.count("."))


def test_every_file_of_the_packages_goes_into_the_wheel() -> None:
    """Each folder with an ``__init__.py`` is a listed package, and each file of a package that is
    not Python source matches a ``package-data`` pattern of its package (setuptools ships only those)."""
    packages = SETUPTOOLS["packages"]
    data = SETUPTOOLS["package-data"]
    top = {p.split(".")[0] for p in packages}
    missing = []
    for name in sorted(top):
        for path in sorted((ROOT / name).rglob("*")):
            relative = PurePosixPath(path.relative_to(ROOT).as_posix())
            if "__pycache__" in relative.parts or path.is_dir():
                continue
            if path.name == "__init__.py":
                assert ".".join(relative.parent.parts) in packages, f"package {relative.parent} is not listed"
                continue
            if path.suffix == ".py":
                continue
            owner = _owner(relative, packages)
            inside = PurePosixPath(*relative.parts[len(owner.split(".")) :])
            if not any(inside.match(pattern) for pattern in data.get(owner, [])):
                missing.append(str(relative))
    assert missing == [], f"not declared as package data, so missing from the wheel: {missing}"
