"""Helpers for flying missions in tests: bundled missions, free ports, mission files."""

from __future__ import annotations

import shutil
import socket
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MISSIONS = REPO / "missions"


def free_udp_ports(n: int) -> list[int]:
    """``n`` distinct free UDP ports on 127.0.0.1 (consecutive when possible is not needed)."""
    socks, ports = [], []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
        ports.append(s.getsockname()[1])
    for s in socks:
        s.close()
    return ports


def free_port_block(n: int) -> int:
    """A base port with ``n`` consecutive free UDP ports (per-vehicle mock ports)."""
    for _ in range(50):
        base = free_udp_ports(1)[0]
        if base + n > 65535:
            continue
        socks = []
        try:
            for i in range(n):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind(("127.0.0.1", base + i))
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError("no block of free UDP ports")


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
