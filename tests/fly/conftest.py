"""Helpers for flying missions in tests: bundled missions, free ports, mission files."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MISSIONS = REPO / "missions"


@pytest.fixture
def quickstart_copy(tmp_path: Path):
    """Write a variant of the quickstart mission into tmp_path; returns a writer function."""
    shutil.copytree(MISSIONS / "maps", tmp_path / "maps")
    base = (MISSIONS / "quickstart.yaml").read_text()

    def write(extra_fleet: str | None = None, extra: str = "", name: str = "q") -> Path:
        text = base
        if extra_fleet is not None:
            head, _, tail = text.partition("fleet:\n")
            rest = tail.split("sensor:", 1)[1]
            text = f"{head}fleet:\n{extra_fleet}sensor:{rest}"
        path = tmp_path / f"{name}.yaml"
        path.write_text(text + extra)
        return path

    return write
