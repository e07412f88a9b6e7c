"""MAVLink 2 signing on a link: signed out, refusals in when required, key files."""

from __future__ import annotations

import asyncio

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError
from swarmctl.fleet import Link, LinkConfig, SigningConfig, Vehicle, load_key
from swarmctl.wire import signing
from tests.fleet.peer import PeerAutopilot, PeerConfig

KEY = bytes(range(32))
OTHER = bytes(range(1, 33))


async def _exchange(signing: SigningConfig, peer_cfg: PeerConfig):
    """Run a link and a peer for a moment; returns (link stats, vehicle connected, peer state)."""
    config = LinkConfig(heartbeat_interval_s=0.05)
    async with Link("udpin:127.0.0.1:0", config, signing_config=signing) as link:
        async with PeerAutopilot(link.local_address, peer_cfg) as peer:
            async with Vehicle(link, 1) as v:
                await asyncio.sleep(0.4)
                connected = v.link_ok
                if connected:
                    await v.arm()
    return link.stats, connected, peer.state


async def test_signed_peer_is_accepted_and_everything_we_send_is_signed():
    stats, connected, peer = await _exchange(
        SigningConfig(KEY, require=True), PeerConfig(signing_key=KEY)
    )
    assert connected and stats.refused_signatures == 0
    assert peer.armed  # the arm command passed the peer's signature check
    assert peer.refused_from_gcs == 0
    assert peer.signed_from_gcs >= peer.heartbeats_from_gcs > 0


@pytest.mark.parametrize(
    "peer_cfg",
    [PeerConfig(), PeerConfig(mavlink1=True), PeerConfig(signing_key=OTHER)],
    ids=["unsigned", "mavlink1-downgrade", "wrong-key"],
)
async def test_required_signing_refuses_and_counts(peer_cfg):
    stats, connected, _ = await _exchange(SigningConfig(KEY, require=True), peer_cfg)
    assert not connected
    assert stats.packets_in == 0
    assert stats.refused_signatures >= 10  # heartbeats and telemetry for 0.4 s


async def test_signing_not_required_still_accepts_unsigned():
    stats, connected, peer = await _exchange(SigningConfig(KEY, require=False), PeerConfig())
    assert connected and stats.refused_signatures == 0


def test_key_file_raw_or_hex(tmp_path):
    raw = tmp_path / "raw.key"
    raw.write_bytes(KEY)
    hexed = tmp_path / "hex.key"
    hexed.write_text(KEY.hex().upper() + "\n")
    assert load_key(raw) == KEY == load_key(hexed)


@pytest.mark.parametrize("content", [b"short", b"z" * 64, bytes(33)])
def test_bad_key_file_names_the_file(tmp_path, content):
    path = tmp_path / "bad.key"
    path.write_bytes(content)
    with pytest.raises(UserError, match="bad.key: signing key must be 32 raw bytes or 64 hex"):
        load_key(path)


def test_missing_key_file_names_the_file(tmp_path):
    with pytest.raises(UserError, match="nope.key: cannot read signing key"):
        load_key(tmp_path / "nope.key")


def _signed_heartbeat(key: bytes, stamp: int) -> bytes:
    """A HEARTBEAT of system 1 signed with ``key`` at signing timestamp ``stamp``."""
    sender = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    signing.configure(sender, SigningConfig(key))
    sender.signing.timestamp = stamp
    msg = sender.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0)
    return bytes(msg.pack(sender))


def test_a_forged_future_timestamp_does_not_lock_out_the_genuine_stream():
    """A badly signed frame claiming a vehicle's stream with a far-future timestamp is refused
    and leaves the stream's clock alone: the vehicle's next genuine frame is accepted."""
    receiver = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    receiver.robust_parsing = True  # as the link parses: a refused frame is BAD_DATA
    signing.configure(receiver, SigningConfig(KEY, require=True))
    now = signing.signing_timestamp()
    first = _signed_heartbeat(KEY, now)
    forged = bytearray(_signed_heartbeat(OTHER, now + 10**12))  # same stream, wrong key
    later = _signed_heartbeat(KEY, now + 100)
    kinds = [receiver.parse_char(bytearray(frame)).get_type() for frame in (first, forged, later)]
    assert kinds == ["HEARTBEAT", "BAD_DATA", "HEARTBEAT"]
