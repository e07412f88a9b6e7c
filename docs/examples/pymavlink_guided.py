#!/usr/bin/env python3
"""GUIDED flight with plain pymavlink: one cell east, a range scan, land (ArduPilot mock).

    sitl-mock --autopilot ardupilot --mission missions/quickstart.yaml   # terminal 1
    python docs/examples/pymavlink_guided.py                              # terminal 2

The steps a real ArduCopter needs too: ask for the telemetry it reads (ArduPilot streams
nothing but HEARTBEAT until asked), wait for the EKF to have a position, GUIDED, arm,
NAV_TAKEOFF, SET_POSITION_TARGET_LOCAL_NED, then LAND. With a mission the mock's vehicles carry
a perception companion (component 191) that sends OBSTACLE_DISTANCE scans. Every wait has a
timeout; exits 0 after landing, 1 on any failure.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")  # before importing pymavlink: MAVLink 2 framing

from pymavlink import mavutil  # noqa: E402

M = mavutil.mavlink
DEFAULT_CONNECT = "udpin:127.0.0.1:14540"
PERCEPTION_COMPONENT = 191  # MAV_COMP_ID_ONBOARD_COMPUTER
POSITION_ONLY = 0x0FF8  # type_mask: ignore velocity, acceleration, yaw, yaw rate
#: what this example reads, and how often (Hz); the stream group REQUEST_DATA_STREAM needs
#: instead when SET_MESSAGE_INTERVAL is refused (older ArduPilot)
STREAMS = {
    M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: (2.0, M.MAV_DATA_STREAM_EXTRA3),
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: (10.0, M.MAV_DATA_STREAM_POSITION),
}


class Failed(Exception):
    """A step did not complete (the message says which)."""


def recv(conn, kind: str, timeout_s: float, cond=lambda m: True):
    """The next ``kind`` message satisfying ``cond`` within ``timeout_s``, else Failed."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        m = conn.recv_match(type=kind, blocking=True, timeout=min(left, 0.5))
        if m is not None and cond(m):
            return m
    raise Failed(f"no {kind} within {timeout_s} s")


def command(conn, cmd: int, *params: float, attempts: int = 3) -> None:
    """COMMAND_LONG to the autopilot; Failed unless it is ACCEPTED (see ``try_command``)."""
    name = M.enums["MAV_CMD"][cmd].name
    result = try_command(conn, cmd, *params, attempts=attempts)
    if result is None:
        raise Failed(f"{name}: no COMMAND_ACK after {attempts} attempts")
    if result != M.MAV_RESULT_ACCEPTED:
        raise Failed(f"{name} refused: result {result}")


def try_command(conn, cmd: int, *params: float, attempts: int = 3) -> int | None:
    """COMMAND_LONG resent (confirmation + 1) until an ACK for that command id arrives: UDP
    may lose either packet, and stale ACKs of other commands pile up. The result, or None."""
    name = M.enums["MAV_CMD"][cmd].name
    p = list(params) + [0.0] * (7 - len(params))
    for confirmation in range(attempts):
        conn.mav.command_long_send(conn.target_system, conn.target_component, cmd, confirmation, *p)
        try:
            return recv(conn, "COMMAND_ACK", 1.5, lambda m: m.command == cmd).result
        except Failed:
            print(f"no COMMAND_ACK for {name}, resending", file=sys.stderr, flush=True)
    return None


def request_streams(conn) -> None:
    """Ask for every message this example reads: SET_MESSAGE_INTERVAL, checking its ACK, and
    REQUEST_DATA_STREAM for the message's group where that is refused or unanswered."""
    for msg_id, (hz, group) in STREAMS.items():
        result = try_command(conn, M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)
        if result != M.MAV_RESULT_ACCEPTED:
            conn.mav.request_data_stream_send(
                conn.target_system, conn.target_component, group, int(hz), 1
            )
    print("telemetry requested", flush=True)


def position(conn):
    return recv(conn, "LOCAL_POSITION_NED", 3.0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", default=DEFAULT_CONNECT, help=f"default {DEFAULT_CONNECT}")
    parser.add_argument("--alt-m", type=float, default=1.5, help="takeoff altitude (m)")
    parser.add_argument("--cell-m", type=float, default=2.0, help="cell size of the mission (m)")
    args = parser.parse_args()
    conn = mavutil.mavlink_connection(args.connect, source_system=255)
    try:
        fly(conn, args.alt_m, args.cell_m)
    except Failed as exc:
        print(f"failed: {exc}", file=sys.stderr)
        return 1
    finally:
        conn.close()
    return 0


def fly(conn, alt_m: float, cell_m: float) -> None:
    # The first autopilot heartbeat (the companion's heartbeat says MAV_AUTOPILOT_INVALID).
    hb = recv(conn, "HEARTBEAT", 10.0, lambda m: m.autopilot != M.MAV_AUTOPILOT_INVALID)
    conn.target_system, conn.target_component = hb.get_srcSystem(), hb.get_srcComponent()
    print(f"heartbeat from system {conn.target_system}", flush=True)
    request_streams(conn)

    ekf_ok = M.EKF_POS_HORIZ_ABS
    recv(
        conn,
        "EKF_STATUS_REPORT",
        60.0,
        lambda m: m.flags & ekf_ok and not m.flags & M.EKF_CONST_POS_MODE,
    )
    print("EKF has a position", flush=True)

    guided = conn.mode_mapping()["GUIDED"]
    command(conn, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, guided)
    command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(conn, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt_m)
    deadline = time.monotonic() + 20.0
    while -position(conn).z < 0.9 * alt_m:
        if time.monotonic() > deadline:
            raise Failed("takeoff altitude not reached within 20 s")
    print(f"GUIDED, armed, at {alt_m:.1f} m", flush=True)

    # One cell east of the start cell centre (the local frame's origin), streamed at 5 Hz.
    target = (0.0, cell_m, -alt_m)
    deadline = time.monotonic() + 20.0
    while True:
        conn.mav.set_position_target_local_ned_send(
            0,
            conn.target_system,
            conn.target_component,
            M.MAV_FRAME_LOCAL_NED,
            POSITION_ONLY,
            *target,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
        )
        p = position(conn)
        if math.dist((p.x, p.y, p.z), target) < 0.3:
            break
        if time.monotonic() > deadline:
            raise Failed(f"not at {target} within 20 s (at {p.x:.1f}, {p.y:.1f}, {p.z:.1f})")
        time.sleep(0.2)
    print(f"one cell east: north {p.x:.2f} m, east {p.y:.2f} m", flush=True)

    scan = recv(
        conn,
        "OBSTACLE_DISTANCE",
        5.0,
        lambda m: (
            m.get_srcComponent() == PERCEPTION_COMPONENT and m.get_srcSystem() == conn.target_system
        ),
    )
    sectors = round(360 / scan.increment_f)
    hits = [d for d in scan.distances[:sectors] if d <= scan.max_distance]
    nearest = f"nearest {min(hits)} cm" if hits else "nothing in range"
    print(
        f"OBSTACLE_DISTANCE from component {PERCEPTION_COMPONENT}: {sectors} sectors, "
        f"range {scan.max_distance} cm, {nearest}",
        flush=True,
    )

    command(conn, M.MAV_CMD_NAV_LAND)
    recv(
        conn,
        "HEARTBEAT",
        30.0,
        lambda m: (
            m.get_srcComponent() == conn.target_component
            and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        ),
    )
    print("landed and disarmed", flush=True)


if __name__ == "__main__":
    sys.exit(main())
