"""A small autopilot peer for fleet tests: real UDP sockets, pymavlink encoding.

It is written from the MAVLink facts independently of ``swarmctl.fleet.flavours`` (mode numbers
are spelled out here), so tests check the flavour table instead of reusing it. It flies a point
mass at ``speed_mps`` towards its target and answers the commands the vehicle API sends.
"""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

PX4, ARDUPILOT = 12, 3
PX4_OFFBOARD = 6 << 16
PX4_HOLD = 4 << 16 | 3 << 24
PX4_LAND = 4 << 16 | 6 << 24
PX4_TAKEOFF = 4 << 16 | 2 << 24
AP_GUIDED, AP_LAND, AP_STABILIZE = 4, 9, 0


@dataclass
class PeerConfig:
    sysid: int = 1
    autopilot: int = PX4
    heartbeat_hz: float = 10.0
    telemetry_hz: float = 20.0
    speed_mps: float = 20.0
    companion: bool = False  # also beat as component 191 and send OBSTACLE_DISTANCE
    ready: bool = True
    ack_delay_s: float = 0.0
    drop_first_acks: int = 0  # ignore this many commands but stream requests (tests retries)
    #: commands carried out whose COMMAND_ACK is never sent (an ack lost on the way back)
    unacked_commands: frozenset[int] = frozenset()
    signing_key: bytes | None = None  # sign everything sent; accept only signed packets
    mavlink1: bool = False  # send MAVLink 1 frames (cannot be signed)


@dataclass
class PeerState:
    armed: bool = False
    custom_mode: int = 0
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    target: list[float] | None = None
    setpoints: list[tuple[float, mavlink.MAVLink_message]] = field(default_factory=list)
    commands: list[mavlink.MAVLink_message] = field(default_factory=list)
    #: setpoints received before each command, in command order
    setpoints_before_command: list[int] = field(default_factory=list)
    battery_percent: int = 80
    heartbeats_from_gcs: int = 0
    signed_from_gcs: int = 0
    refused_from_gcs: int = 0
    params: dict[str, float] = field(default_factory=lambda: {"MIS_TAKEOFF_ALT": 2.5})


class PeerAutopilot(asyncio.DatagramProtocol):
    """Sends to ``remote`` (the controller's udpin) from its own port."""

    def __init__(self, remote: tuple[str, int], config: PeerConfig | None = None) -> None:
        self.remote = remote
        self.config = config or PeerConfig()
        self.state = PeerState()
        self.state.custom_mode = PX4_HOLD if self.config.autopilot == PX4 else AP_STABILIZE
        self.mav = mavlink.MAVLink(None, self.config.sysid, 1)
        self.companion_mav = mavlink.MAVLink(None, self.config.sysid, 191)
        self.parser = mavlink.MAVLink(None, 0, 0)
        self.parser.robust_parsing = True
        if self.config.signing_key is not None:
            for mav in (self.mav, self.companion_mav, self.parser):
                mav.signing.secret_key = self.config.signing_key
                mav.signing.sign_outgoing = True
                mav.signing.timestamp = int((time.time() - 1420070400) * 100_000)
        self.transport: asyncio.DatagramTransport | None = None
        self.silent = False  # stop sending everything (link loss)
        self.heartbeats_silent = False  # stop only the heartbeats (telemetry goes on)
        self._tasks: list[asyncio.Task[None]] = []
        self._dropped = 0

    async def __aenter__(self) -> PeerAutopilot:
        loop = asyncio.get_running_loop()
        self.transport, _ = await loop.create_datagram_endpoint(
            lambda: self, local_addr=("127.0.0.1", 0)
        )
        self._tasks = [
            asyncio.create_task(self._every(1 / self.config.heartbeat_hz, self._beat)),
            asyncio.create_task(self._every(1 / self.config.telemetry_hz, self._telemetry)),
        ]
        return self

    async def __aexit__(self, *exc: object) -> None:
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        if self.transport is not None:
            self.transport.close()

    def send(self, msg: mavlink.MAVLink_message, mav: mavlink.MAVLink | None = None) -> None:
        if self.silent or self.transport is None:
            return
        mav = mav or self.mav
        self.transport.sendto(msg.pack(mav, force_mavlink1=self.config.mavlink1), self.remote)
        mav.seq = (mav.seq + 1) % 256

    async def _every(self, period_s: float, fn) -> None:
        last = time.monotonic()
        while True:
            await asyncio.sleep(period_s)
            now = time.monotonic()
            fn(now - last)
            last = now

    def _beat(self, _dt: float) -> None:
        if self.heartbeats_silent:
            return
        s = self.state
        base = 1 | (128 if s.armed else 0)
        self.send(self.mav.heartbeat_encode(2, self.config.autopilot, base, s.custom_mode, 4))
        if self.config.companion:
            self.send(self.companion_mav.heartbeat_encode(18, 8, 0, 0, 4), self.companion_mav)

    def _telemetry(self, dt: float) -> None:
        s = self.state
        if s.target is not None:
            step = self.config.speed_mps * dt
            delta = [t - p for t, p in zip(s.target, s.position, strict=True)]
            dist = math.sqrt(sum(d * d for d in delta))
            if dist <= step:
                s.position = list(s.target)
            else:
                s.position = [p + d * step / dist for p, d in zip(s.position, delta, strict=True)]
        if self._landing() and s.position[2] >= -0.05:
            s.armed, s.target = False, None
        boot_ms = int(time.monotonic() * 1000) & 0xFFFFFFFF
        n, e, d = s.position
        self.send(self.mav.local_position_ned_encode(boot_ms, n, e, d, 0, 0, 0))
        health = (1 << 28) if self.config.ready else 0
        self.send(
            self.mav.sys_status_encode(
                health, health, health, 0, 12000, -1, s.battery_percent, 0, 0, 0, 0, 0, 0
            )
        )
        ekf = (16 if self.config.ready else 0) | (0 if self.config.ready else 128)
        self.send(self.mav.ekf_status_report_encode(ekf, 0, 0, 0, 0, 0))
        landed = 2 if d < -0.3 else 1
        self.send(self.mav.extended_sys_state_encode(0, landed))

    def _landing(self) -> bool:
        return self.state.custom_mode in (PX4_LAND, AP_LAND)

    # -- incoming --------------------------------------------------------------------------
    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        for msg in self.parser.parse_buffer(data) or []:
            kind = msg.get_type()
            if kind == "BAD_DATA":
                self.state.refused_from_gcs += msg.reason == "Invalid signature"
                continue
            self.state.signed_from_gcs += bool(getattr(msg, "_signed", False))
            if kind == "HEARTBEAT":
                self.state.heartbeats_from_gcs += 1
            elif kind == "COMMAND_LONG" and msg.target_system == self.config.sysid:
                self._command(msg)
            elif kind == "PARAM_SET" and msg.target_system == self.config.sysid:
                # as PX4 and ArduPilot do: store and echo the new value
                name = msg.param_id.rstrip("\x00") if isinstance(msg.param_id, str) else ""
                self.state.params[name] = msg.param_value
                self.send(
                    self.mav.param_value_encode(
                        name.encode(), msg.param_value, msg.param_type, 1, 0
                    )
                )
            elif kind == "SET_POSITION_TARGET_LOCAL_NED" and msg.target_system == self.config.sysid:
                self.state.setpoints.append((time.monotonic(), msg))
                if self._offboard():
                    self.state.target = [msg.x, msg.y, msg.z]

    def _offboard(self) -> bool:
        mode = PX4_OFFBOARD if self.config.autopilot == PX4 else AP_GUIDED
        return self.state.custom_mode == mode

    def _command(self, msg: mavlink.MAVLink_message) -> None:
        s = self.state
        s.commands.append(msg)
        s.setpoints_before_command.append(len(s.setpoints))
        if msg.command != 511 and self._dropped < self.config.drop_first_acks:
            self._dropped += 1
            return
        result = 0
        if msg.command == 400:
            s.armed = msg.param1 == 1
        elif msg.command == 176:
            if self.config.autopilot == PX4:
                mode = int(msg.param2) << 16 | int(msg.param3) << 24
                recent = [t for t, _ in s.setpoints if t > time.monotonic() - 0.5]
                if mode == PX4_OFFBOARD and len(recent) < 2:
                    result = 4
            else:
                mode = int(msg.param2)
            if result == 0:
                s.custom_mode = mode
                if self._landing():
                    s.target = [s.position[0], s.position[1], 0.0]
        elif msg.command == 22:
            if not s.armed:
                result = 4
            elif self.config.autopilot == PX4:
                if not all(math.isnan(p) for p in (msg.param1, msg.param7)):
                    result = 2
                s.custom_mode = PX4_TAKEOFF
                s.target = [s.position[0], s.position[1], -s.params["MIS_TAKEOFF_ALT"]]
            elif s.custom_mode != AP_GUIDED or not msg.param7 > 0:
                result = 4
            else:
                s.target = [s.position[0], s.position[1], -msg.param7]
        else:
            result = 3
        if msg.command in self.config.unacked_commands:
            return
        ack = self.mav.command_ack_encode(msg.command, result)
        if self.config.ack_delay_s:
            asyncio.get_running_loop().call_later(self.config.ack_delay_s, self.send, ack)
        else:
            self.send(ack)

    def send_obstacle_distance(self) -> None:
        msg = self.companion_mav.obstacle_distance_encode(
            0, 0, [65535] * 72, 0, 10, 1000, 5.0, 2.5, 1
        )
        self.send(msg, self.companion_mav)
