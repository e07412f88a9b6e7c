"""COMMAND_LONG retries and ack matching by command id and addressee, against a scripted UDP
peer."""

from __future__ import annotations

import asyncio

import pytest

from swarmctl.fleet import CommandError, Vehicle, VehicleConfig
from tests.fleet.peer import PeerAutopilot, PeerConfig

FAST = VehicleConfig(command_timeout_s=0.1, command_retries=2)


class StaleAckPeer(PeerAutopilot):
    """Answers every takeoff with a pile of stale ARM acks first, then the real (denied) ack."""

    def _command(self, msg):
        self.state.commands.append(msg)
        if msg.command == 22:
            for _ in range(3):
                self.send(self.mav.command_ack_encode(400, 0))
            loop = asyncio.get_running_loop()
            loop.call_later(0.05, self.send, self.mav.command_ack_encode(22, 2))
        else:
            super()._command(msg)


async def test_stale_acks_for_other_commands_are_ignored(link):
    async with StaleAckPeer(link.local_address, PeerConfig()):
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            with pytest.raises(CommandError) as info:
                await v.command(22, *([float("nan")] * 7), call="takeoff")
            assert info.value.result == 2 and info.value.call == "takeoff"
            assert "DENIED" in str(info.value)
            assert v.stale_acks == 3


class OtherGcsAckPeer(PeerAutopilot):
    """Another ground station on the link armed the vehicle just before: its ACCEPTED ack
    (addressed to system 200) arrives first, then ours, DENIED."""

    def _command(self, msg):
        self.state.commands.append(msg)
        if msg.command == 400:
            self.send(self.mav.command_ack_encode(400, 0, 0, 0, 200, 190))
            self.send(self.mav.command_ack_encode(400, 1, 0, 0, msg.get_srcSystem(), 0))
        else:
            super()._command(msg)


async def test_an_ack_addressed_to_another_ground_station_is_not_ours(link):
    async with OtherGcsAckPeer(link.local_address, PeerConfig()):
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            with pytest.raises(CommandError) as info:
                await v.arm()
            assert info.value.result == 1  # TEMPORARILY_REJECTED: ours, not the other's
            assert v.stale_acks == 1


async def test_lost_acks_are_retried_with_increasing_confirmation(link):
    async with PeerAutopilot(link.local_address, PeerConfig(drop_first_acks=2)) as peer:
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            assert await v.command(400, 1, call="arm") == 0
    arms = [c for c in peer.state.commands if c.command == 400]
    assert [c.confirmation for c in arms] == [0, 1, 2]


async def test_a_takeoff_seen_in_the_telemetry_is_not_sent_again_for_its_lost_ack(link):
    """A second NAV_TAKEOFF while PX4 climbs sends it past the takeoff altitude: once the
    vehicle is seen in the air, the lost ack counts as accepted."""
    config = PeerConfig(unacked_commands=frozenset({22}))
    patient = VehicleConfig(command_timeout_s=2.0, command_retries=2)  # telemetry comes first
    async with PeerAutopilot(link.local_address, config) as peer:
        async with Vehicle(link, 1, config=patient) as v:
            await v.wait_connected(2.0)
            await v.arm()
            await v.takeoff(1.5)
            assert v.in_air
    assert len([c for c in peer.state.commands if c.command == 22]) == 1


async def test_a_takeoff_not_seen_in_the_telemetry_is_sent_again(link):
    """The peer ignores the first command, the takeoff: it never happened, so it is sent
    again."""
    async with PeerAutopilot(link.local_address, PeerConfig(drop_first_acks=1)) as peer:
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            peer.state.armed = True  # armed by hand: the takeoff is the first command
            await v.takeoff(1.5)
    takeoffs = [c for c in peer.state.commands if c.command == 22]
    assert [c.confirmation for c in takeoffs] == [0, 1]


async def test_no_ack_at_all_raises_after_every_attempt(link):
    async with PeerAutopilot(link.local_address, PeerConfig(drop_first_acks=99)) as peer:
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            with pytest.raises(CommandError, match="arm: no COMMAND_ACK") as info:
                await v.arm()
            assert info.value.result is None
    assert len([c for c in peer.state.commands if c.command == 400]) == 1 + FAST.command_retries


async def test_late_ack_of_an_earlier_attempt_still_answers(link):
    """An ack slower than one timeout answers the retry cycle rather than being lost."""
    async with PeerAutopilot(link.local_address, PeerConfig(ack_delay_s=0.15)) as peer:
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            assert await v.command(400, 1, call="arm") == 0
    assert 2 <= len([c for c in peer.state.commands if c.command == 400]) <= 3


async def test_unknown_command_is_reported_unsupported(link):
    async with PeerAutopilot(link.local_address, PeerConfig()):
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            with pytest.raises(CommandError, match="UNSUPPORTED"):
                await v.command(31000, call="user command")


async def test_offboard_refused_by_px4_peer_without_stream_is_a_command_error(link):
    """The peer denies OFFBOARD without a recent stream; calling set_mode directly shows it."""
    async with PeerAutopilot(link.local_address, PeerConfig()):
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            with pytest.raises(CommandError, match="set_mode OFFBOARD: FAILED"):
                await v.set_mode("OFFBOARD")
            with pytest.raises(CommandError, match="px4 has no mode GUIDED"):
                await v.set_mode("GUIDED")
