#!/usr/bin/env python3
"""Fly the corners of a square with offboard position setpoints: MAVSDK 4 (asyncio).

    sitl-mock --count 1 --autopilot px4                 # terminal 1
    python docs/examples/mavsdk_offboard_position.py    # terminal 2

Positions are the vehicle's local NED frame (metres from where it started, down negative up).
MAVSDK streams the last setpoint at 20 Hz while offboard is active; the vehicle falls back to
hold if the stream stops. Exits 0 after landing, 1 on any failure or timeout.
"""

from __future__ import annotations

import argparse
import asyncio
import math
import sys

import mavsdk
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

DEFAULT_CONNECT = "udpin://127.0.0.1:14540"
ARRIVED_M = 0.3  # a corner counts as reached within this distance


async def wait_until(check, timeout_s: float, what: str) -> None:
    """Await ``check()`` every 0.2 s until it is true; TimeoutError naming ``what``."""
    try:
        async with asyncio.timeout(timeout_s):
            while not await check():
                await asyncio.sleep(0.2)
    except TimeoutError:
        raise TimeoutError(f"{what} not within {timeout_s} s") from None


async def _local_flight_ok(telemetry: TelemetryAsync) -> bool:
    health = await telemetry.health()
    return health.is_local_position_ok and health.is_armable


async def fly_square(connect: str, side_m: float, alt_m: float) -> None:
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        await sdk.add_any_connection(connect)
        system = await sdk.first_autopilot(10.0)
        if system is None:
            raise RuntimeError(f"no autopilot heard on {connect} within 10 s")
        telemetry, action = TelemetryAsync(system), ActionAsync(system)
        offboard = OffboardAsync(system)

        async def at(north: float, east: float, down: float) -> bool:
            p = (await telemetry.position_velocity_ned()).position
            return math.dist((p.north_m, p.east_m, p.down_m), (north, east, down)) < ARRIVED_M

        # In a GPS-denied tunnel mission global position is never ok, so wait for what a
        # local flight needs (with GPS, health_all_ok would do).
        await wait_until(lambda: _local_flight_ok(telemetry), 20, "local position ok and armable")
        await action.arm()
        await action.takeoff()
        await wait_until(telemetry.in_air, 20, "takeoff")
        print("in the air", flush=True)

        # A setpoint must be set before start(), or MAVSDK refuses (NO_SETPOINT_SET).
        await offboard.set_position_ned(PositionNedYaw(0.0, 0.0, -alt_m, 0.0))
        await offboard.start()
        print("offboard started", flush=True)
        corners = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
        for i, (north, east) in enumerate(corners, start=1):
            yaw_deg = math.degrees(math.atan2(east, north)) if (north or east) else 0.0
            await offboard.set_position_ned(PositionNedYaw(north, east, -alt_m, yaw_deg))
            await wait_until(lambda n=north, e=east: at(n, e, -alt_m), 30, f"corner {i}")
            print(f"corner {i}: north {north:.1f} m, east {east:.1f} m", flush=True)
        await offboard.stop()

        await action.land()
        await wait_until(_landed(telemetry), 30, "landing")
        print("square done, landed", flush=True)
    finally:
        sdk.destroy()


def _landed(telemetry: TelemetryAsync):
    async def check() -> bool:
        return not await telemetry.in_air() and not await telemetry.armed()

    return check


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", default=DEFAULT_CONNECT, help=f"default {DEFAULT_CONNECT}")
    parser.add_argument("--side-m", type=float, default=4.0, help="side of the square (m)")
    parser.add_argument("--alt-m", type=float, default=2.5, help="flight altitude (m)")
    args = parser.parse_args()
    mavsdk.log_subscribe(lambda *_: True)
    try:
        asyncio.run(fly_square(args.connect, args.side_m, args.alt_m))
    except (MavsdkError, RuntimeError, TimeoutError) as exc:
        print(f"failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
