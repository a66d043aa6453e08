"""The installed package holds every module of the source tree: pyproject.toml lists its packages by hand, and a
folder left out installs without its modules (tests that run from the checkout would not notice)."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_source_folder_is_a_listed_package():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {p.parent.relative_to(ROOT).as_posix().replace("/", ".")
               for top in ("corrsim", "contact", "models", "wear") for p in (ROOT / top).rglob("*.py")
               if "__pycache__" not in p.parts}
    assert folders - listed == set(), "add these to [tool.setuptools] packages in pyproject.toml"
    assert listed - folders <= {"corrsim.data"}       # a listed package that does not exist (data only: corrsim.data)
