"""Shared test fixtures: the reference data of ../shared/reference (present in CI and developer checkouts)."""

import os
import tempfile
from pathlib import Path

import pytest

# hypothesis keeps a cache folder (.hypothesis) in the working directory unless told otherwise
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY", os.path.join(tempfile.gettempdir(), "corrsim-hypothesis"))

REFERENCE = Path(__file__).resolve().parents[1].parent / "shared" / "reference"


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    if not REFERENCE.is_dir():
        message = f"reference data not found at {REFERENCE} (shared/ lies beside the project in CI)"
        if os.environ.get("CORRSIM_REQUIRE_REFERENCE"):
            pytest.fail(message)  # CI must not pass by skipping the reference checks
        pytest.skip(message)
    return REFERENCE


@pytest.fixture(scope="session")
def profiles_dir(reference_dir) -> Path:
    return reference_dir / "profiles"


_IGNORED = {".git", ".venv", "venv", "__pycache__", ".pytest_cache", "build", "dist"}


def _tree(root: Path) -> set:
    """Files under ``root`` (relative paths), leaving out version control, environments and caches."""
    out = set()
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d not in _IGNORED and not d.endswith(".egg-info")]
        out.update(str(Path(dirpath, f).relative_to(root)) for f in filenames)
    return out


@pytest.fixture(scope="session", autouse=True)
def working_directory_unchanged():
    """Nothing the suite runs may write into the working directory (Exudyn's solvers write solution/ there
    by default): the files under it are the same after the session as before."""
    root = Path.cwd()
    before = _tree(root)
    yield
    added = sorted(_tree(root) - before)
    assert not added, f"the test session wrote into the working directory {root}: {added[:10]}"
