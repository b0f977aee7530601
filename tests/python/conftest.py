"""Fixtures of the FMU tests: the FMUs written by `cargo xtask dist`.

The directory comes from the environment variable AUV_FMU_DIST (set by `cargo xtask test`).
Nothing is skipped: a missing directory or FMU fails the test with a message saying how to
build it.
"""

import os
import zipfile
from pathlib import Path

import pytest

HOW_TO_BUILD = "run `cargo xtask dist` (or `cargo xtask test`, which sets AUV_FMU_DIST)"


@pytest.fixture(scope="session")
def dist_dir() -> Path:
    value = os.environ.get("AUV_FMU_DIST")
    if not value:
        pytest.fail(f"AUV_FMU_DIST is not set: it must name the dist directory; {HOW_TO_BUILD}")
    path = Path(value)
    if not path.is_dir():
        pytest.fail(f"AUV_FMU_DIST={value} is not a directory; {HOW_TO_BUILD}")
    return path


@pytest.fixture(scope="session")
def fmu_path(dist_dir):
    """A function: model identifier -> path of dist/<modelIdentifier>.fmu (must exist)."""

    def find(model_identifier: str) -> Path:
        path = dist_dir / f"{model_identifier}.fmu"
        if not path.is_file():
            present = sorted(p.name for p in dist_dir.glob("*.fmu"))
            pytest.fail(f"{path} is missing (dist holds {present or 'no FMUs'}); {HOW_TO_BUILD}")
        return path

    return find


def fmu_files(fmu: Path) -> list[str]:
    with zipfile.ZipFile(fmu) as zf:
        return zf.namelist()
