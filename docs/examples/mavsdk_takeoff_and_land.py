#!/usr/bin/env python3
"""Take off, hover, land: MAVSDK 4 (asyncio, no mavsdk_server) against the mock.

    sitl-mock --count 1 --autopilot px4                 # terminal 1
    python docs/examples/mavsdk_takeoff_and_land.py     # terminal 2

Exits 0 once the vehicle has landed and disarmed, 1 on any failure or timeout.
"""

from __future__ import annotations

import argparse
import asyncio
import sys

import mavsdk
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

# The mock's vehicle 1 sends to 127.0.0.1:14540, like PX4 SITL instance 0.
DEFAULT_CONNECT = "udpin://127.0.0.1:14540"


async def until(check, timeout_s: float, what: str) -> None:
    """Poll ``check`` (an async callable) every 0.2 s, then print ``what``."""
    deadline = asyncio.get_running_loop().time() + timeout_s
    while not await check():
        if asyncio.get_running_loop().time() > deadline:
            raise TimeoutError(f"{what}: not within {timeout_s} s")
        await asyncio.sleep(0.2)
    print(what, flush=True)


async def _local_flight_ok(telemetry: TelemetryAsync) -> bool:
    health = await telemetry.health()
    return health.is_local_position_ok and health.is_armable


async def fly(connect: str, hover_s: float) -> None:
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        await sdk.add_any_connection(connect)
        system = await sdk.first_autopilot(10.0)  # seconds
        if system is None:
            raise RuntimeError(f"no autopilot heard on {connect} within 10 s")
        print(f"connected on {connect}", flush=True)
        telemetry, action = TelemetryAsync(system), ActionAsync(system)

        # In a GPS-denied tunnel mission global position is never ok, so wait for what a
        # local flight needs (with GPS, health_all_ok would do).
        await until(lambda: _local_flight_ok(telemetry), 20, "local position ok and armable")
        await action.arm()
        print("armed", flush=True)
        await action.takeoff()  # to the vehicle's own takeoff altitude (MIS_TAKEOFF_ALT)
        await until(telemetry.in_air, 20, "in the air")
        await asyncio.sleep(hover_s)
        down_m = (await telemetry.position_velocity_ned()).position.down_m
        print(f"hovering at {-down_m:.1f} m", flush=True)

        await action.land()
        await until(_not(telemetry.in_air), 30, "on the ground")
        await until(_not(telemetry.armed), 30, "landed and disarmed")
    finally:
        sdk.destroy()


def _not(check):
    async def negated() -> bool:
        return not await check()

    return negated


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", default=DEFAULT_CONNECT, help=f"default {DEFAULT_CONNECT}")
    parser.add_argument("--hover-s", type=float, default=3.0, help="hover time (s, default 3)")
    args = parser.parse_args()
    mavsdk.log_subscribe(lambda *_: True)  # silence the C++ library's own log lines
    try:
        asyncio.run(fly(args.connect, args.hover_s))
    except (MavsdkError, RuntimeError, TimeoutError) as exc:
        print(f"failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
