"""Fixtures for the replay tests: synthetic flights (tests/replay/flightgen.py) and the CLI."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.replay.flightgen import SyntheticFlight, build_flight


@pytest.fixture
def synthetic_flight(tmp_path: Path) -> SyntheticFlight:
    """A freshly written synthetic flight folder."""
    return build_flight(tmp_path / "synthetic-flight")


@pytest.fixture(scope="session")
def shared_flight(tmp_path_factory: pytest.TempPathFactory) -> SyntheticFlight:
    """One synthetic flight for read-only tests (tests must not modify it)."""
    return build_flight(tmp_path_factory.mktemp("replay") / "synthetic-flight")


@pytest.fixture
def replay_cli(capsys: pytest.CaptureFixture[str]):
    """Run ``swarmctl replay ...`` through ``swarmctl.cli.main``; returns (code, stdout, stderr)."""
    from swarmctl import cli

    def run(*argv: str) -> tuple[int, str, str]:
        capsys.readouterr()
        code = cli.main(["replay", *argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run
