"""Signing: the vehicles sign all they send and refuse unsigned, wrongly signed, replayed and
MAVLink 1 packets, counting each refusal (STATUSTEXT and the mock's log)."""

from __future__ import annotations

import asyncio
import json
import socket
from pathlib import Path

import pytest
from pymavlink.dialects.v10 import ardupilotmega as M1
from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock.cli import build_parser, config_from_args
from sitl_mock.link import split_frames
from swarmctl.errors import UserError
from swarmctl.wire.signing import load_key, signing_timestamp
from tests.sitl_mock.clients import Pymav, fleet, until

KEY = bytes(range(32))
ARM = M.MAV_CMD_COMPONENT_ARM_DISARM


def _arm_packet(mav: M.MAVLink) -> bytes:
    return M.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav)


async def test_signed_commands_work_and_every_kind_of_forgery_is_refused(tmp_path: Path) -> None:
    log = tmp_path / "mock.jsonl"
    async with fleet("px4", speedup=5.0, signing_key=KEY, log_path=log) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            gcs.conn.setup_signing(KEY, sign_outgoing=True)
            hb = await gcs.heartbeat()
            assert hb.get_signed(), (hb, hb.get_srcSystem(), hb.get_srcComponent(), mock.endpoints)
            raw = gcs.conn.port  # the GCS's own socket: datagrams come from its address
            (addr,) = gcs.conn.clients

            unsigned = M.MAVLink(None, 255, 190)
            raw.sendto(_arm_packet(unsigned), addr)
            wrong = M.MAVLink(None, 255, 190)
            wrong.signing.secret_key, wrong.signing.sign_outgoing = bytes(32), True
            wrong.signing.timestamp = 10**12
            raw.sendto(_arm_packet(wrong), addr)
            v1 = M1.MAVLink(None, 255, 190)
            raw.sendto(
                M1.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(v1), addr
            )
            await until(lambda: sum(v.refusals.values()) >= 3, 3, "three refusals")
            assert not v.armed
            assert v.refusals == {"unsigned": 1, "bad_signature": 1, "mavlink1": 1}
            text = await gcs.recv("STATUSTEXT", 3, lambda m: "signing: refused" in m.text)
            assert text is not None

            good = M.MAVLink(None, 255, 191)
            good.signing.secret_key, good.signing.sign_outgoing = KEY, True
            good.signing.timestamp = signing_timestamp()
            packet = _arm_packet(good)
            raw.sendto(packet, addr)
            await until(lambda: v.armed, 3, "signed arm accepted")
            assert await gcs.command(ARM, 0) == M.MAV_RESULT_ACCEPTED  # pymavlink signs too
            assert not v.armed
            raw.sendto(packet, addr)  # the captured signed arm, replayed
            await until(lambda: v.refusals["replay"] == 1, 3, "replay refused")
            assert not v.armed
        finally:
            gcs.close()
    events = [json.loads(line) for line in log.read_text().splitlines()]
    refused = [e["reason"] for e in events if e["event"] == "signing_refused"]
    assert refused == ["unsigned", "bad_signature", "mavlink1", "replay"]


async def test_everything_the_vehicle_sends_is_signed() -> None:
    async with fleet("ardupilot", speedup=5.0, signing_key=KEY) as mock:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind(("127.0.0.1", int(mock.endpoints[0].rsplit(":", 1)[1])))
            sock.settimeout(2.0)
            frames = []
            while len(frames) < 10:
                frames += split_frames(await asyncio.to_thread(sock.recv, 4096))
        finally:
            sock.close()
        assert all(f[0] == 0xFD and f[2] & 1 for f in frames)


def test_mock_takes_the_key_files_the_controller_takes(tmp_path: Path) -> None:
    """The mock's --signing-key-file goes through the controller's loader: same formats."""
    raw = tmp_path / "k.bin"
    raw.write_bytes(KEY)
    hexfile = tmp_path / "k.hex"
    hexfile.write_text(KEY.hex() + "\n")
    for path in (raw, hexfile):
        args = build_parser().parse_args(["--signing-key-file", str(path)])
        assert config_from_args(args).signing_key == load_key(path) == KEY
    bad = tmp_path / "bad.key"
    bad.write_text("short")
    with pytest.raises(UserError, match="bad.key: signing key must be 32 raw bytes"):
        config_from_args(build_parser().parse_args(["--signing-key-file", str(bad)]))
