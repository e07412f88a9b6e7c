"""Re-broadcast: a pymavlink listener on 127.0.0.1 receives the vehicles' packets in order."""

from __future__ import annotations

import asyncio
import socket
import time

from pymavlink import mavutil

from sitl_mock.ports import free_udp_port
from swarmctl.debrief import flightlog, rebroadcast

#: 12.5 s of log in 1.25 s: slow enough that a busy machine's listener thread keeps up
RATE = 10.0


def _listener(port: int):
    """A pymavlink UDP listener with a large receive buffer (best effort: capped by the OS)."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    return conn


def _drain(conn, expected: int, timeout_s: float) -> list[tuple[int, int, str, int]]:
    """Messages a pymavlink listener receives, until ``expected`` or the deadline."""
    got: list[tuple[int, int, str, int]] = []
    deadline = time.monotonic() + timeout_s
    while len(got) < expected and time.monotonic() < deadline:
        msg = conn.recv_match(blocking=True, timeout=0.2)
        if msg is not None and msg.get_type() != "BAD_DATA":
            got.append((msg.get_srcSystem(), msg.get_srcComponent(), msg.get_type(), msg.get_seq()))
    return got


async def test_listener_receives_vehicle_packets_in_order(shared_flight):
    port = free_udp_port()
    conn = _listener(port)
    try:
        flight = flightlog.load_flight(shared_flight.folder)
        packets = rebroadcast.vehicle_packets(flight)
        expected = shared_flight.vehicle_packets
        assert len(packets) == len(expected)
        progress: list[rebroadcast.Progress] = []
        endpoint = rebroadcast.parse_endpoint(f"udpout:127.0.0.1:{port}")
        listener = asyncio.create_task(asyncio.to_thread(_drain, conn, len(expected), 10.0))
        t0 = time.monotonic()
        sent = await rebroadcast.rebroadcast(
            packets, endpoint, rate=RATE, on_progress=progress.append, progress_every_s=0.05
        )
        elapsed = time.monotonic() - t0
        got = await listener
    finally:
        conn.close()
    assert sent == len(expected)
    assert got == expected  # same messages, same sources, same sequence numbers, same order
    assert all(sysid != 255 for sysid, *_ in got)  # not the controller's own traffic
    span = packets[-1].t_unix_s - packets[0].t_unix_s
    assert span / RATE * 0.9 <= elapsed <= span / RATE + 2.0  # original timing divided by rate
    assert progress[-1] == rebroadcast.Progress(sent, sent, span, span)
    assert len(progress) >= 3


def test_cli_rebroadcast_prints_progress_and_ends(shared_flight, replay_cli):
    port = free_udp_port()
    conn = _listener(port)
    try:
        code, out, err = replay_cli(
            str(shared_flight.folder), "--to", f"udpout:127.0.0.1:{port}", "--rate", "200"
        )
        got = _drain(conn, 20, 2.0)  # the first datagrams are still queued in the socket
    finally:
        conn.close()
    assert code == 0, err
    n = len(shared_flight.vehicle_packets)
    assert f"re-broadcasting {n} vehicle packets" in out
    assert f"done: {n} packets sent to udpout:127.0.0.1:{port}" in out
    assert got == shared_flight.vehicle_packets[:20]
