"""Framing, demultiplexing, tlog and junk handling of a Link, over real sockets."""

from __future__ import annotations

import asyncio
import socket

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock.ports import free_tcp_port
from swarmctl.fleet import Link, LinkConfig
from swarmctl.records import TlogWriter
from swarmctl.wire.endpoint import parse_endpoint
from swarmctl.wire.transports import READS_PER_WAKE, UdpTransport
from tests.fleet.waits import until


def _packets(sysid: int, count: int, compid: int = 1) -> list[bytes]:
    mav = mavlink.MAVLink(None, sysid, compid)
    out = []
    for i in range(count):
        out.append(mav.local_position_ned_encode(i, float(i), 0, 0, 0, 0, 0).pack(mav))
        mav.seq = (mav.seq + 1) % 256
    return out


def _collect(link: Link, sysid: int) -> list:
    got: list = []
    link.subscribe(sysid, got.append)
    return got


async def test_packets_split_and_joined_across_datagrams_are_framed(link):
    got = _collect(link, 7)
    pkts = _packets(7, 5)
    joined = pkts[0] + pkts[1] + pkts[2]  # three packets in one datagram
    split = pkts[3] + pkts[4]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(joined, link.local_address)
        s.sendto(split[:7], link.local_address)  # header cut mid-way
        s.sendto(split[7:30], link.local_address)
        s.sendto(split[30:], link.local_address)
        assert await until(lambda: len(got) == 5)
    assert [m.time_boot_ms for m in got] == [0, 1, 2, 3, 4]
    assert link.stats.bad_packets == 0


async def test_junk_and_crc_errors_are_counted_and_skipped(link):
    got = _collect(link, 7)
    good = _packets(7, 3)
    corrupt = bytearray(good[1])
    corrupt[-1] ^= 0xFF  # CRC error
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(b"hello, not mavlink", link.local_address)
        s.sendto(bytes(corrupt), link.local_address)
        s.sendto(good[0] + b"\x00\x01junk" + good[2], link.local_address)
        assert await until(lambda: len(got) == 2)
    await asyncio.sleep(0.05)
    assert [m.time_boot_ms for m in got] == [0, 2]
    assert link.stats.bad_packets >= 3
    assert link.stats.packets_in == 2


async def test_one_udp_port_demultiplexes_systems_from_several_peers(link):
    got = {sysid: _collect(link, sysid) for sysid in (1, 2, 3)}
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    try:
        for sysid in (1, 2, 3):
            for pkt in _packets(sysid, 4, compid=1) + _packets(sysid, 2, compid=191):
                socks[sysid % 2].sendto(pkt, link.local_address)
        assert await until(lambda: all(len(g) == 6 for g in got.values()))
        for sysid, msgs in got.items():
            assert {m.get_srcSystem() for m in msgs} == {sysid}
            assert {m.get_srcComponent() for m in msgs} == {1, 191}
        # replies go to the peer a system was heard on
        for s in socks:
            s.setblocking(False)
        link.send(link.mav.command_long_encode(2, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0), target_system=2)
        await asyncio.sleep(0.05)
        parser = mavlink.MAVLink(None)
        replies = {i: _drain(s, parser) for i, s in enumerate(socks)}
        assert [m.get_type() for m in replies[0]] == ["COMMAND_LONG"]
        assert [m.get_type() for m in replies[1]] == []
    finally:
        for s in socks:
            s.close()


def _drain(sock: socket.socket, parser: mavlink.MAVLink) -> list:
    out = []
    while True:
        try:
            data = sock.recv(4096)
        except BlockingIOError:
            return [m for m in out if m.get_type() != "HEARTBEAT"]
        out.extend(parser.parse_buffer(data) or [])


async def test_gcs_heartbeat_identity_at_one_hertz():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        port = s.getsockname()[1]
        async with Link(f"udpout:127.0.0.1:{port}", LinkConfig(heartbeat_interval_s=0.05)):
            await asyncio.sleep(0.28)
        beats = _drain_all(s)
    assert 4 <= len(beats) <= 7
    hb = beats[0]
    assert (hb.get_srcSystem(), hb.get_srcComponent(), hb.type, hb.autopilot) == (255, 190, 6, 8)


def _drain_all(sock: socket.socket) -> list:
    parser = mavlink.MAVLink(None)
    out = []
    while True:
        try:
            out.extend(parser.parse_buffer(sock.recv(4096)) or [])
        except BlockingIOError:
            return out


async def test_tlog_records_every_packet_in_and_out(tmp_path):
    path = tmp_path / "flight.tlog"
    tlog = TlogWriter(path)
    async with Link("udpin:127.0.0.1:0", tlog=tlog) as link:
        got = _collect(link, 9)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for pkt in _packets(9, 10):
                s.sendto(pkt, link.local_address)
            assert await until(lambda: len(got) == 10)
            for i in range(3):
                link.send(link.mav.command_long_encode(9, 1, 400, i, 1, 0, 0, 0, 0, 0, 0), 9)
    tlog.close()
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    assert isinstance(log, mavutil.mavlogfile)
    msgs = []
    while (m := log.recv_match()) is not None:
        msgs.append(m)
    positions = [m for m in msgs if m.get_type() == "LOCAL_POSITION_NED"]
    commands = [m for m in msgs if m.get_type() == "COMMAND_LONG"]
    beats = [m for m in msgs if m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 255]
    assert [m.time_boot_ms for m in positions] == list(range(10))
    assert [m.confirmation for m in commands] == [0, 1, 2]
    assert len(msgs) == tlog.packets == link.stats.packets_in + link.stats.packets_out
    assert len(beats) == link.stats.packets_out - 3


async def test_tcp_server_frames_a_byte_stream_from_several_clients():
    async with Link("tcpin:127.0.0.1:0") as link:
        got = {1: _collect(link, 1), 2: _collect(link, 2)}
        host, port = link.local_address
        writers = []
        for sysid in (1, 2):
            _, writer = await asyncio.open_connection(host, port)
            writers.append(writer)
            stream = b"".join(_packets(sysid, 5))
            for i in range(0, len(stream), 3):  # three bytes at a time
                writer.write(stream[i : i + 3])
                await writer.drain()
        assert await until(lambda: len(got[1]) == 5 and len(got[2]) == 5)
        for w in writers:
            w.close()
    assert link.stats.bad_packets == 0


async def test_tcp_client_retries_until_the_server_appears():
    # a free port nobody listens on yet, outside the ephemeral range when tests run in parallel
    # (a client backing off against an ephemeral port can connect to itself)
    port = free_tcp_port()
    heard: list = []

    async def serve(reader, writer):
        writer.write(b"".join(_packets(4, 3)))
        await writer.drain()
        parser = mavlink.MAVLink(None)
        while not heard and (data := await reader.read(4096)):
            heard.extend(parser.parse_buffer(data) or [])
        writer.close()

    async with Link(f"tcp:127.0.0.1:{port}", LinkConfig(heartbeat_interval_s=0.05)) as link:
        got = _collect(link, 4)
        await asyncio.sleep(0.3)  # client is backing off against a closed port
        server = await asyncio.start_server(serve, "127.0.0.1", port)
        async with server:
            # >= 3: once the server hangs up the client reconnects at once and hears them again
            assert await until(lambda: len(got) >= 3, 5.0)
            assert await until(lambda: len(heard) > 0, 5.0)
    assert [m.time_boot_ms for m in got[:3]] == [0, 1, 2]
    assert heard[0].get_type() == "HEARTBEAT" and heard[0].get_srcSystem() == 255


async def test_frames_nobody_reads_are_skimmed_but_logged_and_bad_ones_still_counted(tmp_path):
    path = tmp_path / "flight.tlog"
    tlog = TlogWriter(path)
    mav = mavlink.MAVLink(None, 9, 1)
    attitude = mav.attitude_encode(7, 0.1, 0.2, 0.3, 0, 0, 0).pack(mav)
    position = mav.local_position_ned_encode(8, 1.0, 0, 0, 0, 0, 0).pack(mav)
    bad_crc = bytearray(attitude)
    bad_crc[-1] ^= 0xFF
    async with Link("udpin:127.0.0.1:0", tlog=tlog) as link:
        got: list = []
        link.subscribe(9, got.append, kinds={"LOCAL_POSITION_NED"})
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            # alone in a datagram (the skim fast path) and inside one (the parser's path)
            for datagram in (attitude, position, attitude + position, bytes(bad_crc)):
                s.sendto(datagram, link.local_address)
            assert await until(lambda: len(got) == 2 and link.stats.bad_packets == 1)
            assert [m.get_type() for m in got] == ["LOCAL_POSITION_NED"] * 2
            assert link.stats.skimmed == 2 and link.stats.packets_in == 4
            link.add_observer(got.append)  # names no types: everything is decoded again
            s.sendto(attitude, link.local_address)
            assert await until(lambda: any(m.get_type() == "ATTITUDE" for m in got))
            assert link.stats.skimmed == 2
    tlog.close()
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    received = []
    while (m := log.recv_match()) is not None:
        if m.get_srcSystem() == 9:
            received.append(m.get_type())
    assert received == ["ATTITUDE", "LOCAL_POSITION_NED"] * 2 + ["ATTITUDE"]


async def test_what_arrives_while_the_loop_is_busy_waits_for_it(link):
    """2,000 datagrams while the loop is blocked: the default receive buffer holds about 250
    such, so the socket's buffer is raised (the kernel caps it at net.core.rmem_max)."""
    with open("/proc/sys/net/core/rmem_max") as f:
        if int(f.read()) < 1 << 20:
            pytest.skip("net.core.rmem_max below 1 MiB: the kernel caps the buffer")
    packets = _packets(9, 2000)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for p in packets:  # the loop runs nothing meanwhile: all of them wait in the socket
            s.sendto(p, link.local_address)
    assert await until(lambda: link.stats.packets_in == len(packets), timeout_s=30.0)


async def test_a_busy_socket_is_drained_in_turns_with_the_others():
    """A wake-up of the loop reads up to READS_PER_WAKE datagrams of one socket, so a socket
    with a long queue does not hold back another socket's datagram until it is empty."""
    order: list[str] = []
    flood = UdpTransport(parse_endpoint("udpin:127.0.0.1:0"), lambda d, p: order.append("flood"))
    quiet = UdpTransport(parse_endpoint("udpin:127.0.0.1:0"), lambda d, p: order.append("quiet"))
    await flood.start()
    await quiet.start()
    try:
        queued = 10 * READS_PER_WAKE
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _ in range(queued):  # the loop runs nothing meanwhile: all wait in the socket
                s.sendto(b"x", flood.local_address)
            s.sendto(b"y", quiet.local_address)
        assert await until(lambda: len(order) == queued + 1, timeout_s=30.0)
        assert order.index("quiet") <= 2 * READS_PER_WAKE
    finally:
        await flood.close()
        await quiet.close()
