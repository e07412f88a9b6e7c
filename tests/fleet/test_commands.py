"""COMMAND_LONG retries and ack matching by command id and addressee, against a scripted UDP
peer."""

from __future__ import annotations

import asyncio

import pytest

from swarmctl.fleet import CommandError, Vehicle, VehicleConfig
from tests.fleet.peer import PeerAutopilot, PeerConfig

FAST = VehicleConfig(command_timeout_s=0.1, command_retries=2)


class ScriptedAckPeer(PeerAutopilot):
    """Answers ``command`` with scripted COMMAND_ACKs instead of its own: each is the delay (s)
    and the arguments of ``command_ack_encode``."""

    def __init__(self, remote, command: int, acks: list[tuple[float, tuple[int, ...]]]) -> None:
        super().__init__(remote, PeerConfig())
        self.scripted, self.acks = command, acks

    def _command(self, msg):
        if msg.command != self.scripted:
            super()._command(msg)
            return
        self.state.commands.append(msg)
        for delay_s, args in self.acks:
            ack = self.mav.command_ack_encode(*args)
            if delay_s:
                asyncio.get_running_loop().call_later(delay_s, self.send, ack)
            else:
                self.send(ack)


async def test_stale_acks_for_other_commands_are_ignored(link):
    # every takeoff is answered by a pile of stale ARM acks first, then the real (denied) one
    acks = [(0.0, (400, 0))] * 3 + [(0.05, (22, 2))]
    async with ScriptedAckPeer(link.local_address, 22, acks):
        async with Vehicle(link, 1, config=FAST) as v:
            await v.wait_connected(2.0)
            with pytest.raises(CommandError) as info:
                await v.command(22, *([float("nan")] * 7), call="takeoff")
            assert info.value.result == 2 and info.value.call == "takeoff"
            assert "DENIED" in str(info.value)
            assert v.stale_acks == 3


async def test_an_ack_addressed_to_another_ground_station_is_not_ours(link):
    # another ground station on the link armed the vehicle just before: its ACCEPTED ack
    # (addressed to system 200) comes first, then ours (to the controller, 255), refused
    acks = [(0.0, (400, 0, 0, 0, 200, 190)), (0.0, (400, 1, 0, 0, 255, 0))]
    async with ScriptedAckPeer(link.local_address, 400, acks):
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
