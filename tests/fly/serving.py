"""A ``python -m sitl_mock`` subprocess for the flights against external vehicles: started, and
waited for before a short connect wait; ``swarmctl.drill.kill.stop_process`` stops it."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path


def start_mock(mission: Path, *args: str) -> subprocess.Popen:
    """``sitl_mock`` flying ``mission``'s fleet at speedup 10, with ``args`` added; its
    ``sysid`` lines on ``stdout`` (``wait_serving``), its errors on ``stderr``."""
    return subprocess.Popen(
        [sys.executable, "-m", "sitl_mock", "--mission", str(mission), "--speedup", "10", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_serving(proc: subprocess.Popen, count: int, timeout_s: float = 60.0) -> None:
    """Until the mock has printed one ``sysid`` line per vehicle (its sockets are up): on a
    loaded machine its start-up alone can outlast the controller's short connect wait.
    ``proc`` is from ``start_mock``."""
    lines: list[str] = []

    def read() -> None:
        while len(lines) < count and (line := proc.stdout.readline()):
            lines.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout_s)
    assert len(lines) == count and all(ln.startswith("sysid") for ln in lines), lines
