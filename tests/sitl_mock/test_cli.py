"""The ``sitl-mock`` command line: one line per vehicle, clean Ctrl-C, one-line errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_mock.cli import build_parser, config_from_args, main
from sitl_mock.config import EKF_COLD_START_S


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
        (["--ekf-align-s", "nan"], "--ekf-align-s"),
        (["--heartbeat-hz", "0"], "--heartbeat-hz"),
        (["--heartbeat-hz", "inf"], "--heartbeat-hz"),
        (["--gcs-base-port", "70000"], "--gcs-base-port"),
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


def test_external_stand_in_defaults_to_a_cold_ekf() -> None:
    """``sitl-mock`` stands in for an external SITL: a cold ArduCopter EKF takes ~40 s."""
    config = config_from_args(build_parser().parse_args(["--autopilot", "ardupilot"]))
    assert config.ekf_align_s == EKF_COLD_START_S == 40.0
    assert config.heartbeat_hz == 1.0 and config.gcs_base_port is None
    quick = config_from_args(
        build_parser().parse_args(["--ekf-align-s", "2", "--gcs-base-port", "0"])
    )
    assert quick.ekf_align_s == 2.0 and quick.gcs_base_port == 0
