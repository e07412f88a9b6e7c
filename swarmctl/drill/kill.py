"""The kill-and-resume drill's harness: a ``sitl_mock`` process the controller did not start, a
``swarmctl fly`` process killed with SIGKILL mid-search (on what its record says, not after a
wall-clock delay), and ``fly --resume`` against the same still-running vehicles.

``tests/fly/test_resume.py`` drives the same functions.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import yaml

from swarmctl import events as ev
from swarmctl.errors import UserError
from swarmctl.records import read_events

#: bounds of the waits on the record and on the processes (wall seconds; they end early on
#: what they wait for)
RECORD_WAIT_S = 120.0
STOP_WAIT_S = 10.0
POLL_S = 0.02


def connected_mission(mission: Path, base_port: int, out: Path) -> Path:
    """``mission`` rewritten to ``out`` with each fleet entry connecting to the mock's port
    ``base_port + i`` (udpin), its map path made absolute."""
    doc = yaml.safe_load(mission.read_text(encoding="utf-8"))
    world = doc["world"]
    world["map"] = str((mission.parent / world["map"]).resolve())
    for i, entry in enumerate(doc["fleet"]):
        entry["connect"] = f"udpin:127.0.0.1:{base_port + i}"
    out.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return out


@contextmanager
def mock_process(mission: Path, count: int, base_port: int, speedup: float) -> Iterator[None]:
    """``python -m sitl_mock`` flying ``mission``'s world on ports ``base_port + i``, stopped
    on exit."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl_mock", "--mission", str(mission), "--count", str(count)]
        + ["--base-port", str(base_port), "--speedup", f"{speedup:g}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        yield
    finally:
        stop_process(proc)


def wait_mid_search(logs: Path, proc: subprocess.Popen[bytes], steps: int) -> Path:
    """The record folder under ``logs`` once its search has made ``steps`` joint steps with
    victims still to find (read from events.jsonl as it is written)."""
    deadline = time.monotonic() + RECORD_WAIT_S
    while time.monotonic() < deadline and proc.poll() is None:
        for path in logs.glob("*/events.jsonl"):
            events = read_events(path).events
            if any(e["type"] == ev.Arrived.TYPE and e["step"] >= steps for e in events):
                found = sum(e["type"] == ev.VictimFound.TYPE for e in events)
                start = next(e for e in events if e["type"] == ev.MissionStart.TYPE)
                if found >= start["victims_total"]:
                    raise UserError(f"{path}: every victim found by step {steps}: not mid-search")
                return path.parent
        time.sleep(POLL_S)
    raise UserError(
        f"{logs}: no joint step {steps} in the record (controller exit code {proc.poll()})"
    )


def kill_mid_search(mission: Path, logs: Path, speedup: float, steps: int = 2) -> Path:
    """Fly ``mission`` in a controller process and SIGKILL it after ``steps`` joint steps;
    returns its record folder."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarmctl", "fly", str(mission), "--logs", str(logs)]
        + ["--no-live", "--speedup", f"{speedup:g}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        folder = wait_mid_search(logs, proc, steps)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        stop_process(proc)
    if proc.returncode != -signal.SIGKILL:
        raise UserError(f"the controller ended by itself (exit {proc.returncode}) before the kill")
    return folder


def stop_process(proc: subprocess.Popen) -> None:
    """Terminate ``proc`` if it still runs, and kill it if it has not ended ``STOP_WAIT_S``
    later: a test, drill or benchmark never leaves its mock or controller behind."""
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.wait(STOP_WAIT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(STOP_WAIT_S)
