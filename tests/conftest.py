"""Test-run wide settings: each parallel worker chooses free ports from a range of its own.

Tests start many mock vehicles and clients on "free" ports chosen at run time; with several
xdist workers choosing at once, two could be handed the same port (and a pymavlink ``udpin``
shares it with SO_REUSEADDR, so one test hears another's vehicles). ``sitl_mock.ports``
honours ``SITL_MOCK_PORT_RANGE``; each worker gets a slice below the kernel's ephemeral range
(32768 and up on Linux), which nothing bound to port 0 can take. Subprocesses inherit it.
"""

from __future__ import annotations

import os

from sitl_mock.ports import PORT_RANGE_ENV

_FIRST, _SLICE, _SLICES = 20_000, 3_000, 4


def _worker_index() -> int:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    return int(worker.removeprefix("gw") or 0) % _SLICES


_lo = _FIRST + _SLICE * _worker_index()
os.environ[PORT_RANGE_ENV] = f"{_lo}-{_lo + _SLICE}"
