"""MAVLink vehicles that stand in for PX4 and ArduPilot SITL: real clients fly them unmodified.

``MockFleet(MockConfig(...))`` runs N vehicles on the current asyncio loop; ``sitl-mock`` is the
command line. See ``docs/sitl_mock.md`` for every message, command, mode and failsafe.
"""

from __future__ import annotations

from sitl_mock.config import MockConfig
from sitl_mock.fleet import MockFleet
from sitl_mock.tasks import MockCrashed
from sitl_mock.vehicle import Vehicle

__all__ = ["MockConfig", "MockCrashed", "MockFleet", "Vehicle"]
