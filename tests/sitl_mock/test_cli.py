"""The ``sitl-mock`` command line: one line per vehicle, clean Ctrl-C, one-line errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_mock.cli import main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sitl_mock", *args], capture_output=True, text=True, timeout=20
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--autopilot", "inav"], "--autopilot"),
        (["--count", "0"], "--count"),
        (["--network", "tcp:x"], "--network"),
        (["--mission", "no-such.yaml"], "no-such.yaml"),
        (["--signing-key-file", "no-such.key"], "no-such.key"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], needle: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        code = main(args)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err


def test_prints_one_line_per_vehicle_and_exits_0_on_ctrl_c(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl_mock",
            "--count",
            "3",
            "--autopilot",
            "ardupilot",
            "--base-port",
            "0",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lines = [proc.stdout.readline().strip() for _ in range(3)]
        assert [ln.split()[:3] for ln in lines] == [
            ["sysid", str(i), "ardupilot"] for i in (1, 2, 3)
        ]
        assert all(ln.split()[3].startswith("udpin:127.0.0.1:") for ln in lines)
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=10) == 0
        assert "Traceback" not in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()


def test_world_subcommand_is_wired_to_attach() -> None:
    result = _run("world", "--help")
    assert result.returncode == 0 and "--attach" in result.stdout
