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


#: set (to 1) to run the slow set too, as .ci/run does; the default run stays fast
SLOW_TESTS_ENV = "SWARMCTL_SLOW_TESTS"


def pytest_collection_modifyitems(config, items):
    """Skip ``slow`` tests, saying how to run them, unless SWARMCTL_SLOW_TESTS is set or they
    were chosen with ``-m``. Real-SITL tests are gated by their own ARDUCOPTER_SITL/PX4_SITL."""
    import pytest

    if os.environ.get(SLOW_TESTS_ENV) or config.getoption("-m"):
        return
    skip = pytest.mark.skip(reason=f"slow test: set {SLOW_TESTS_ENV}=1 to run it (.ci/run does)")
    for item in items:
        if "slow" in item.keywords and "sitl" not in item.keywords:
            item.add_marker(skip)
