"""The asyncio MAVLink fleet layer: links, autopilot flavours, vehicles, fleet discovery.

``Fleet`` opens a mission's endpoints and binds its vehicles; each ``Vehicle`` carries telemetry
state, commands with matched acknowledgements and a watchdog-fed setpoint stream; ``Link`` is
one MAVLink connection demultiplexed by system id; ``Flavour`` holds what differs between PX4 and
ArduPilot.
"""

from __future__ import annotations

from swarmctl.fleet.commands import CommandError
from swarmctl.fleet.flavours import ARDUPILOT, PX4, Flavour, flavour_for
from swarmctl.fleet.fleet import Fleet, FleetConfig, VehicleSpec
from swarmctl.fleet.link import Link, LinkConfig, LinkStats
from swarmctl.fleet.vehicle import Vehicle, VehicleConfig, VehicleTimeoutError
from swarmctl.wire.endpoint import Endpoint, parse_endpoint
from swarmctl.wire.signing import SigningConfig, load_key

__all__ = [
    "ARDUPILOT",
    "PX4",
    "CommandError",
    "Endpoint",
    "Fleet",
    "FleetConfig",
    "Flavour",
    "Link",
    "LinkConfig",
    "LinkStats",
    "SigningConfig",
    "Vehicle",
    "VehicleConfig",
    "VehicleSpec",
    "VehicleTimeoutError",
    "flavour_for",
    "load_key",
    "parse_endpoint",
]
