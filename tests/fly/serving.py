"""Waiting for a ``python -m sitl_mock`` subprocess to serve before a short connect wait."""

from __future__ import annotations

import subprocess
import threading


def wait_serving(proc: subprocess.Popen, count: int, timeout_s: float = 60.0) -> None:
    """Until the mock has printed one ``sysid`` line per vehicle (its sockets are up): on a
    loaded machine its start-up alone can outlast the controller's short connect wait.
    ``proc`` was started with ``stdout=subprocess.PIPE, text=True``."""
    lines: list[str] = []

    def read() -> None:
        while len(lines) < count and (line := proc.stdout.readline()):
            lines.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout_s)
    assert len(lines) == count and all(ln.startswith("sysid") for ln in lines), lines
