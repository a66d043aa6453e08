"""Shared test fixtures: the reference data of ../shared/reference (present in CI and developer checkouts)."""

import os
from pathlib import Path

import pytest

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
