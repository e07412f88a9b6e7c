"""One UAV as the controller sees it: telemetry state, commands, setpoint stream, link health.

A ``Vehicle`` is fed by its link's demultiplexer with every message of its system (all
components: the autopilot and the perception companion). State comes only from the autopilot
component (the first one whose HEARTBEAT names a real autopilot); listeners see every
component. Autopilot differences come from the ``Flavour`` record, never from branches here.
The vehicle's tasks (link monitor, stream keeper, its own setpoint clock if it has no shared
one) run in the ``TaskOwner`` given to ``start()`` (the fleet's); ``async with Vehicle(...)``
makes one of its own. ``aclose()`` cancels them.

Telemetry that cannot be true never becomes state: a non-finite value, a position farther from
the last one than the vehicle can fly in between, a value outside its field's range, or a
position the caller's ``position_guard`` refuses (the flight: off the mission map) is counted
as bad telemetry and dropped, and ``on_bad_telemetry`` hears of it at the 1st, 10th, 100th...
of each (message, reason). The link drops frames that claim this system from another source
and tells ``on_source_conflict`` once per source.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import logging
import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.fleet import commands
from swarmctl.fleet.commands import Commander, CommandError
from swarmctl.fleet.flavours import MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Flavour, flavour_for
from swarmctl.fleet.link import MAV_AUTOPILOT_INVALID, Link
from swarmctl.fleet.setpoints import SetpointStream, StreamClock, Target
from swarmctl.fleet.streams import StreamKeeper, StreamStatus
from swarmctl.wire import grid
from swarmctl.wire.grid import Cell
from swarmctl.wire.tasks import TaskOwner

log = logging.getLogger(__name__)

MAV_FRAME_LOCAL_NED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_LANDED_STATE_ON_GROUND = 1
#: EXTENDED_SYS_STATE.landed_state values meaning "flying"
_IN_AIR_STATES = {2, 3, 4}  # in air, taking off, landing
#: without EXTENDED_SYS_STATE: armed and this high counts as in the air (never as landed)
_IN_AIR_FALLBACK_ALTITUDE_M = 0.3
#: a time_boot_ms this far behind the last one means the autopilot rebooted
_REBOOT_BACKSTEP_S = 1.0


class VehicleTimeoutError(TimeoutError):
    """A vehicle did not reach a state in time; the message names the system and the state."""


@dataclass(frozen=True)
class VehicleConfig:
    """Timing of one vehicle's link, commands and stream (wall-clock seconds)."""

    #: nothing heard from the autopilot this long: the link is lost
    link_timeout_s: float = 3.0
    link_check_interval_s: float = 0.2
    command_timeout_s: float = 0.5
    command_retries: int = 3
    mode_confirm_timeout_s: float = 3.0
    setpoint_rate_hz: float = 20.0  # wall rate = mission rate x speedup; capped below
    setpoint_rate_max_hz: float = 200.0
    #: watchdog deadline that start_offboard feeds so the mode switch sees a live stream
    offboard_feed_s: float = 1.0
    #: a requested message unheard this long is asked for again (at most this often)
    stream_stale_s: float = 3.0
    #: how often the stream keeper looks for stale messages
    stream_check_s: float = 0.5
    #: seconds per vehicle second (the speedup): waits given in vehicle time are divided by it
    time_scale: float = 1.0
    #: fastest the vehicle can move (m/s): 20 m/s is the top of both autopilots' own speed
    #: limits (PX4 MPC_XY_VEL_MAX, ArduPilot WPNAV_SPEED 2000 cm/s), far above a tunnel search
    max_speed_mps: float = 20.0
    #: a position is a jump beyond ``jump_margin`` x max speed x elapsed + ``jump_slack_m``
    #: (the margin and slack absorb EKF resets and a position stamped late)
    jump_margin: float = 2.0
    jump_slack_m: float = 2.0


class Vehicle:
    """One UAV: state from telemetry, commands with matched acks, a watchdog-fed stream."""

    def __init__(
        self,
        link: Link,
        sysid: int,
        start_cell: Cell = (0, 0),
        cell_size_m: float = 1.0,
        config: VehicleConfig | None = None,
        name: str | None = None,
        clock: StreamClock | None = None,
    ) -> None:
        """``clock``: a stream clock shared with other vehicles (the fleet's), owned by the
        caller; without one the vehicle runs its own at ``config.setpoint_rate_hz``."""
        self.link = link
        self.sysid = sysid
        self.name = name or f"sys{sysid}"
        self.start_cell = start_cell
        self.cell_size_m = cell_size_m
        self.config = config or VehicleConfig()
        self.compid: int | None = None
        self.autopilot: int | None = None
        self.flavour: Flavour | None = None
        # telemetry
        self.position_ned: tuple[float, float, float] | None = None
        self.velocity_ned: tuple[float, float, float] | None = None
        self.armed = False
        self.mode_name = ""
        self.system_status = 0
        self.battery_percent: float | None = None
        #: the lowest battery reading while armed (a simulated battery may refill on disarm)
        self.battery_min_percent: float | None = None
        self.home_known = False
        self.time_boot_s: float | None = None
        self.last_heard_s: float | None = None  # wall time of the autopilot's last message
        self.link_ok = False
        self.target_cell: Cell | None = None
        self.refused = 0
        # caller's hooks
        self.target_guard: Callable[[Cell], str | None] | None = None
        self.on_refused: Callable[[Cell, str], None] | None = None
        self.on_link_change: Callable[[bool], None] | None = None
        self.on_watchdog: Callable[[], None] | None = None
        #: a reason (e.g. "off_map") to refuse a LOCAL_POSITION_NED north, east, down
        self.position_guard: Callable[[tuple[float, float, float]], str | None] | None = None
        #: (message type, reason, count so far), at counts 1, 10, 100, ...
        self.on_bad_telemetry: Callable[[str, str, int], None] | None = None
        #: (source, bound source) once per source claiming this system from elsewhere
        self.on_source_conflict: Callable[[str, str], None] | None = None
        self.bad_telemetry: Counter[tuple[str, str]] = Counter()
        self.conflicting_sources: list[tuple[str, str]] = []
        self._position_t: tuple[float, float] | None = None  # (vehicle s, wall s) of position
        self._health_bits: int | None = None
        self._ekf_flags: int | None = None
        self._landed_state: int | None = None
        self._connected_once = False
        self._listeners: dict[str, list[Callable[[mavlink.MAVLink_message], None]]] = defaultdict(
            list
        )
        self._kinds = set(_HANDLERS)  # what the link decodes for this vehicle
        self._updated = asyncio.Event()
        self._commander = Commander(link.mav, self._send, self._command_target)
        self._own_clock = clock is None
        self._clock = clock or StreamClock(self._capped(self.config.setpoint_rate_hz))
        self._stream = SetpointStream(self._send_setpoint, self._clock, self._watchdog_fired)
        #: the target being streamed and its message (see ``_send_setpoint``)
        self._setpoint: tuple[Target, mavlink.MAVLink_message] | None = None
        self._tasks: TaskOwner | None = None
        self._own_tasks = False
        self._monitor: asyncio.Task[None] | None = None
        self._keeper_task: asyncio.Task[None] | None = None
        self.streams: StreamKeeper | None = None
        #: called with each stream request's outcome (for the flight's events)
        self.on_stream_request: Callable[[StreamStatus], None] | None = None
        self._subscribe()

    # -- lifecycle -------------------------------------------------------------------------
    def start(self, tasks: TaskOwner) -> None:
        """Start the link monitor, the stream requests and the (idle) setpoint stream as tasks
        of ``tasks``; ``aclose()`` cancels them."""
        if self._tasks is not None:
            return
        self._tasks = tasks
        self._monitor = tasks.spawn(f"{self.name} link", self._watch_link())
        self._keeper_task = tasks.spawn(f"{self.name} streams", self._keep_streams())
        if self._own_clock:
            self._clock.start(f"{self.name} setpoints", tasks)

    async def aclose(self) -> None:
        """Stop streaming and the monitor, and leave the link (bounded: a task that ignores
        its cancellation is logged, not waited for)."""
        self.link.unsubscribe(self.sysid)
        self._stream.detach()
        if self._own_clock:
            await self._clock.aclose()
        if self._tasks is not None:
            await self._tasks.cancel([self._monitor, self._keeper_task])
            if self._own_tasks:
                await self._tasks.aclose()
        self._tasks = self._monitor = self._keeper_task = None

    async def __aenter__(self) -> Vehicle:
        """A vehicle used alone owns its tasks (in a fleet the fleet owns them)."""
        self._own_tasks = True
        self.start(await TaskOwner(f"vehicle {self.name}").open())
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    # -- derived state ---------------------------------------------------------------------
    @property
    def cell(self) -> Cell | None:
        """The grid cell the vehicle is in (None before the first LOCAL_POSITION_NED)."""
        if self.position_ned is None:
            return None
        n, e, _ = self.position_ned
        return grid.ned_to_cell(n, e, self.cell_size_m, origin=self.start_cell)

    @property
    def altitude_m(self) -> float | None:
        return None if self.position_ned is None else -self.position_ned[2]

    @property
    def in_air(self) -> bool:
        """From EXTENDED_SYS_STATE when the vehicle sends it, else armed and off the ground."""
        if not self.armed:
            return False
        if self._landed_state:
            return self._landed_state in _IN_AIR_STATES
        alt = self.altitude_m
        return alt is not None and alt > _IN_AIR_FALLBACK_ALTITUDE_M

    @property
    def landed(self) -> bool:
        """On the ground as the autopilot says it (EXTENDED_SYS_STATE ON_GROUND) or disarmed;
        never from altitude alone (a vehicle at 0.28 m and armed is still landing)."""
        return not self.armed or self._landed_state == MAV_LANDED_STATE_ON_GROUND

    @property
    def waiting_for(self) -> str | None:
        """What stands between this vehicle and arming, in the order it must come (None:
        ready): the heartbeat, requested streams never heard, then the flavour's checks."""
        if self.flavour is None or not self.link_ok:
            return "heartbeat"
        if self.streams is not None:
            never = [n for n in self.streams.never_heard() if n in self.flavour.ready_messages]
            if never:
                return "streams (" + ", ".join(never) + ")"
        return self.flavour.not_ready(
            self._health_bits, self.position_ned is not None, self._ekf_flags
        )

    @property
    def ready(self) -> bool:
        """Ready to arm and take off, by the flavour's rule."""
        return self.waiting_for is None

    @property
    def streaming(self) -> bool:
        return self._stream.active

    @property
    def setpoints_sent(self) -> int:
        return self._stream.sent

    @property
    def stale_acks(self) -> int:
        return self._commander.stale_acks

    def add_listener(self, msg_type: str, fn: Callable[[mavlink.MAVLink_message], None]) -> None:
        """Call ``fn`` with every ``msg_type`` message from any component of this system."""
        self._listeners[msg_type].append(fn)
        if msg_type not in self._kinds:
            self._kinds.add(msg_type)
            self._subscribe()

    def _subscribe(self) -> None:
        self.link.subscribe(self.sysid, self.handle, self._kinds, self._source_conflict)

    def _source_conflict(self, source: str, bound: str) -> None:
        self.conflicting_sources.append((source, bound))
        if self.on_source_conflict is not None:
            self._call(self.on_source_conflict, source, bound)

    # -- incoming --------------------------------------------------------------------------
    def handle(self, msg: mavlink.MAVLink_message) -> None:
        """Take one message of this system (the link calls it for every component)."""
        kind = msg.get_type()
        comp = msg.get_srcComponent()
        if kind == "HEARTBEAT" and self.compid is None and msg.autopilot != MAV_AUTOPILOT_INVALID:
            self.compid, self.autopilot = comp, msg.autopilot
            self.flavour = flavour_for(msg.autopilot)
        if comp == self.compid:
            # any message of the autopilot proves the link, not only its heartbeat: PX4 SIH
            # on a loaded machine sent heartbeats up to 1.9 s apart while its
            # LOCAL_POSITION_NED never paused 0.25 s (docs/fly.md, Link loss)
            self.last_heard_s = time.monotonic()
            if not self.link_ok:
                self._set_link(True)
            if self.streams is not None:
                self.streams.heard(msg.get_msgId())
            check = _CHECKS.get(kind)
            problem = check(self, msg) if check is not None else None
            if problem is not None:
                self._bad(kind, problem)
                return
            handler = _HANDLERS.get(kind)
            if handler is not None:
                handler(self, msg)
        for fn in self._listeners.get(kind, ()):
            try:
                fn(msg)
            except Exception:
                log.exception("%s listener for %s failed", self.name, kind)
        self._updated.set()

    def _heartbeat(self, msg: mavlink.MAVLink_message) -> None:
        self.armed = bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
        self.system_status = msg.system_status
        if self.flavour is not None and msg.base_mode & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self.mode_name = self.flavour.mode_name(msg.custom_mode)

    def _local_position(self, msg: mavlink.MAVLink_message) -> None:
        self.position_ned = (msg.x, msg.y, msg.z)
        self.velocity_ned = (msg.vx, msg.vy, msg.vz)
        self._position_t = (msg.time_boot_ms / 1000.0, time.monotonic())
        self._boot_time(msg.time_boot_ms)

    # -- telemetry that cannot be true -------------------------------------------------------
    def _bad(self, kind: str, reason: str) -> None:
        key = (kind, reason)
        self.bad_telemetry[key] += 1
        count = self.bad_telemetry[key]
        if self.on_bad_telemetry is not None and _power_of_ten(count):
            self._call(self.on_bad_telemetry, kind, reason, count)

    def _position_problem(self, msg: mavlink.MAVLink_message) -> str | None:
        position = (msg.x, msg.y, msg.z)
        if not all(math.isfinite(x) for x in (*position, msg.vx, msg.vy, msg.vz)):
            return "non_finite"
        if self.position_ned is not None and self._position_t is not None:
            then_s, then_wall = self._position_t
            elapsed = msg.time_boot_ms / 1000.0 - then_s
            if elapsed > -_REBOOT_BACKSTEP_S:  # a reboot restarts the position: no jump test
                # the vehicle's clock, but never much more than the wall time that passed:
                # a stamp far ahead must not license any jump
                wall = (time.monotonic() - then_wall) * self.config.time_scale + 1.0
                elapsed = min(max(0.0, elapsed), wall)
                c = self.config
                reach = c.jump_margin * c.max_speed_mps * elapsed + c.jump_slack_m
                if math.dist(position, self.position_ned) > reach:
                    return "jump"
        if self.position_guard is not None:
            return self.position_guard(position)
        return None

    def _battery_problem(self, msg: mavlink.MAVLink_message) -> str | None:
        return None if -1 <= msg.battery_remaining <= 100 else "out_of_range"

    def _landed_state_problem(self, msg: mavlink.MAVLink_message) -> str | None:
        return None if 0 <= msg.landed_state <= 4 else "out_of_range"  # MAV_LANDED_STATE

    def _boot_time(self, time_boot_ms: int) -> None:
        t = time_boot_ms / 1000.0
        if self.time_boot_s is not None and t < self.time_boot_s - _REBOOT_BACKSTEP_S:
            log.warning("%s: autopilot clock went back %.1f s: rebooted", self.name, t)
            if self.streams is not None:
                self.streams.rebooted()  # a reboot resets the stream rates
        self.time_boot_s = t

    def _sys_status(self, msg: mavlink.MAVLink_message) -> None:
        self._health_bits = msg.onboard_control_sensors_health
        self._battery_reading(msg.battery_remaining)

    def _battery(self, msg: mavlink.MAVLink_message) -> None:
        self._battery_reading(msg.battery_remaining)

    def _battery_reading(self, remaining: int) -> None:
        """-1 means the autopilot does not know yet (ArduPilot before its battery monitor
        starts): unknown, not empty. The minimum is kept while armed, as PX4's simulated
        battery refills on disarm; a battery armed on the ground after the touchdown still
        drains, so the minimum does not stop at the landing."""
        if remaining < 0:
            return
        self.battery_percent = float(remaining)
        if self.armed and (
            self.battery_min_percent is None or remaining < self.battery_min_percent
        ):
            self.battery_min_percent = float(remaining)

    def _home_position(self, msg: mavlink.MAVLink_message) -> None:
        self.home_known = True

    def _extended_sys_state(self, msg: mavlink.MAVLink_message) -> None:
        self._landed_state = msg.landed_state

    def _ekf_status(self, msg: mavlink.MAVLink_message) -> None:
        self._ekf_flags = msg.flags

    def _command_ack(self, msg: mavlink.MAVLink_message) -> None:
        self._commander.on_ack(msg)

    # -- link health -----------------------------------------------------------------------
    def _set_link(self, ok: bool) -> None:
        """Record a link change; the first heartbeat is a connection, not a regain, and is not
        reported."""
        report = ok != self.link_ok and (self._connected_once or not ok)
        self.link_ok = ok
        if ok and self._connected_once and self.streams is not None:
            self.streams.ask_again()  # the requests may have been lost with the link
        self._connected_once = self._connected_once or ok
        if report and self.on_link_change is not None:
            self._call(self.on_link_change, ok)

    async def _watch_link(self) -> None:
        """A link is lost after ``link_timeout_s`` with nothing heard and nothing waiting
        unread on it: when the controller's own loop stalls (a loaded machine, a flood), the
        vehicle's datagrams wait in the socket, and a check that ran first would otherwise
        call every link lost at once. A socket is never empty for long on a busy shared
        network, so the wait for the unread is bounded: twice the timeout loses the link."""
        timeout = self.config.link_timeout_s
        while True:
            await asyncio.sleep(self.config.link_check_interval_s)
            last = self.last_heard_s
            if not self.link_ok or last is None:
                continue
            silent = time.monotonic() - last
            if silent > 2 * timeout or (silent > timeout and not self.link.backlog()):
                self._set_link(False)

    async def _keep_streams(self) -> None:
        """Once the autopilot's flavour is known, ask for its telemetry and keep it coming."""
        while self.flavour is None:
            self._updated.clear()
            await self._updated.wait()
        c = self.config
        self.streams = StreamKeeper(
            self.flavour.telemetry,
            lambda *a, **kw: self.command(*a, retries=1, **kw),
            self._send_data_stream,
            stale_s=c.stream_stale_s,
            retry_s=c.stream_stale_s,
            on_request=self._stream_requested,
            time_scale=c.time_scale,
            unread=lambda: self.link.unread(self.sysid, self._command_target()[1]),
        )
        await self.streams.run(lambda: self.link_ok, c.stream_check_s)

    def _stream_requested(self, status: StreamStatus) -> None:
        if self.on_stream_request is not None:
            self._call(self.on_stream_request, status)

    def _send_data_stream(self, stream_id: int, rate_hz: int) -> None:
        sysid, compid = self._command_target()
        self._send(self.link.mav.request_data_stream_encode(sysid, compid, stream_id, rate_hz, 1))

    def _call(self, fn: Callable[..., None], *args: object) -> None:
        try:
            fn(*args)
        except Exception:
            log.exception("%s callback failed", self.name)

    # -- waiting ---------------------------------------------------------------------------
    async def _wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """Wait until ``predicate()`` holds after some message, at most ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while not predicate():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            self._updated.clear()
            # asyncio.timeout, not wait_for: 3.11's wait_for can swallow a cancellation that
            # arrives as the wait ends, and a cancelled vehicle task would then never stop
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(remaining):
                    await self._updated.wait()
        return True

    async def wait_connected(self, timeout_s: float) -> None:
        """Wait for an autopilot HEARTBEAT with a supported autopilot.

        Raises:
            VehicleTimeoutError: none within ``timeout_s``.
        """
        if not await self._wait_for(lambda: self.flavour is not None and self.link_ok, timeout_s):
            raise VehicleTimeoutError(
                f"system {self.sysid}: no autopilot heartbeat on {self.link.endpoint.text} "
                f"within {timeout_s:g} s"
            )

    async def wait_ready(self, timeout_s: float) -> None:
        """Wait for the flavour's readiness (PX4 prearm checks + local position; ArduPilot EKF
        horizontal absolute position, not constant-position mode), not a fixed delay.

        Raises:
            VehicleTimeoutError: not ready within ``timeout_s``.
        """
        if not await self._wait_for(lambda: self.ready, timeout_s):
            raise VehicleTimeoutError(
                f"system {self.sysid}: not ready to fly within {timeout_s:g} s "
                f"({self.flavour.name if self.flavour else 'no autopilot'}): "
                f"waiting for {self.waiting_for}"
            )

    async def wait_arrived(self, cell: Cell, tolerance_m: float, timeout_s: float) -> bool:
        """True once the horizontal position is within ``tolerance_m`` of ``cell``'s centre."""
        n, e = grid.cell_to_ned(cell, self.cell_size_m, origin=self.start_cell)

        def arrived() -> bool:
            p = self.position_ned
            return p is not None and math.hypot(p[0] - n, p[1] - e) <= tolerance_m

        return await self._wait_for(arrived, timeout_s)

    async def wait_altitude(
        self, altitude_m: float, tolerance_m: float, timeout_s: float, settle_s: float = 0.0
    ) -> bool:
        """True once the altitude has stayed within ``tolerance_m`` of ``altitude_m`` for
        ``settle_s`` vehicle seconds: a climb that passes the band on its way to the
        autopilot's own takeoff altitude does not count."""
        since: list[float] = []

        def settled() -> bool:
            # on the vehicle's clock (the altitude's own stamp): a SITL behind its speedup
            # settles in the same simulated time
            alt, now = self.altitude_m, self.time_boot_s
            if alt is None or now is None or abs(alt - altitude_m) > tolerance_m:
                since.clear()
                return False
            if not since or now < since[0]:  # entered the band, or the clock went back
                since[:] = [now]
            return now - since[0] >= settle_s

        return await self._wait_for(settled, timeout_s)

    async def wait_landed(self, timeout_s: float) -> bool:
        """True once the vehicle is on the ground by the autopilot's word (or disarmed)."""
        return await self._wait_for(lambda: self.landed, timeout_s)

    async def wait_disarmed(self, timeout_s: float) -> bool:
        """True once the heartbeat shows disarmed (autopilots disarm on their own after a
        landing: ArduPilot LAND about 2 s after touchdown, PX4 after COM_DISARM_LAND)."""
        return await self._wait_for(lambda: not self.armed, timeout_s)

    # -- commands --------------------------------------------------------------------------
    def _send(self, msg: mavlink.MAVLink_message) -> None:
        self.link.send(msg, target_system=self.sysid)

    def _command_target(self) -> tuple[int, int]:
        return self.sysid, self.compid if self.compid is not None else 1

    def _require_flavour(self, call: str) -> Flavour:
        if self.flavour is None:
            raise CommandError(
                None, call, f"system {self.sysid}: no supported autopilot heartbeat yet"
            )
        return self.flavour

    async def command(
        self,
        command_id: int,
        *params: float,
        timeout_s: float | None = None,
        retries: int | None = None,
        call: str | None = None,
        effective: Callable[[], bool] | None = None,
    ) -> int:
        """COMMAND_LONG to the autopilot; returns MAV_RESULT_ACCEPTED (``effective``: see
        ``Commander.command``).

        Raises:
            CommandError: refused, or no ack after 1 + ``retries`` attempts of ``timeout_s``.
        """
        return await self._commander.command(
            command_id,
            *params,
            timeout_s=self.config.command_timeout_s if timeout_s is None else timeout_s,
            retries=self.config.command_retries if retries is None else retries,
            call=call,
            effective=effective,
        )

    async def _confirm(self, predicate: Callable[[], bool], call: str, detail: str) -> None:
        if not await self._wait_for(predicate, self.config.mode_confirm_timeout_s):
            raise CommandError(commands.MAV_RESULT_ACCEPTED, call, f"but {detail}")

    async def set_mode(self, name: str) -> None:
        """DO_SET_MODE to ``name`` and wait until the HEARTBEAT shows it.

        Raises:
            CommandError: unknown mode, refused, or the heartbeat never shows the mode.
        """
        call = f"set_mode {name}"
        flavour = self._require_flavour(call)
        if name not in flavour.modes:
            raise CommandError(None, call, f"{flavour.name} has no mode {name}")
        await self.command(
            commands.MAV_CMD_DO_SET_MODE, *flavour.set_mode_params(name, self.armed), call=call
        )
        await self._confirm(
            lambda: self.mode_name == name, call, f"heartbeat still shows {self.mode_name or '?'}"
        )

    async def arm(self) -> None:
        """Arm and wait for the HEARTBEAT to show it."""
        await self.command(commands.MAV_CMD_COMPONENT_ARM_DISARM, 1, call="arm")
        await self._confirm(lambda: self.armed, "arm", "heartbeat still shows disarmed")

    async def disarm(self) -> None:
        await self.command(commands.MAV_CMD_COMPONENT_ARM_DISARM, 0, call="disarm")
        await self._confirm(lambda: not self.armed, "disarm", "heartbeat still shows armed")

    async def takeoff(self, altitude_m: float) -> None:
        """NAV_TAKEOFF by the flavour's rule (ArduPilot: GUIDED first, altitude in param7; PX4:
        NaN params, after arming, in any mode). Returns when accepted, not when at altitude
        (see ``wait_altitude``)."""
        flavour = self._require_flavour("takeoff")
        if flavour.takeoff_mode is not None and self.mode_name != flavour.takeoff_mode:
            await self.set_mode(flavour.takeoff_mode)
        if flavour.takeoff_altitude_param is not None:
            await self.set_param(flavour.takeoff_altitude_param, altitude_m)
        await self.command(
            commands.MAV_CMD_NAV_TAKEOFF,
            *flavour.takeoff_params(altitude_m),
            call="takeoff",
            effective=lambda: self.in_air,
        )

    async def set_param(self, name: str, value: float) -> None:
        """PARAM_SET a float parameter and wait for its PARAM_VALUE echo (retried).

        Raises:
            CommandError: no echo with the value after every attempt.
        """
        echoed: list[float] = []

        def on_value(msg: mavlink.MAVLink_message) -> None:
            if msg.get_srcComponent() == self.compid and msg.param_id == name:
                echoed.append(float(msg.param_value))

        self.add_listener("PARAM_VALUE", on_value)
        try:
            sysid, compid = self._command_target()
            for _ in range(self.config.command_retries + 1):
                self._send(
                    self.link.mav.param_set_encode(
                        sysid,
                        compid,
                        name.encode(),
                        float(value),
                        mavlink.MAV_PARAM_TYPE_REAL32,
                    )
                )
                if await self._wait_for(
                    lambda: any(math.isclose(v, value, abs_tol=1e-3) for v in echoed),
                    self.config.command_timeout_s,
                ):
                    return
        finally:
            self._listeners["PARAM_VALUE"].remove(on_value)
        got = f"echo {echoed[-1]:g}" if echoed else "no PARAM_VALUE echo"
        raise CommandError(None, f"param_set {name}={value:g}", got)

    async def start_offboard(self) -> None:
        """Enter the flavour's offboard mode (PX4 OFFBOARD after the stream is running;
        ArduPilot GUIDED). Without a target the vehicle holds where it is. Feeds the
        watchdog for ``offboard_feed_s``: keep feeding it afterwards."""
        flavour = self._require_flavour("start_offboard")
        if self._stream.target is None:
            if self.position_ned is None:
                raise CommandError(None, "start_offboard", "no LOCAL_POSITION_NED yet")
            n, e, d = self.position_ned
            self._stream.set_target(Target(n, e, d))
        self.feed_watchdog(self.config.offboard_feed_s)
        first = self._stream.sent
        needed = flavour.setpoints_before_offboard
        wait_s = needed / self._clock.rate_hz + self.config.mode_confirm_timeout_s
        if not await _poll(lambda: self._stream.sent - first >= needed, wait_s):
            raise CommandError(None, "start_offboard", "setpoint stream did not start")
        await self.set_mode(flavour.offboard_mode)

    async def hold(self) -> None:
        """The flavour's hold mode, then stop streaming."""
        await self.set_mode(self._require_flavour("hold").hold_mode)
        self.stop_stream()

    async def land(self) -> None:
        """The flavour's land mode, then stop streaming (see ``wait_landed``)."""
        await self.set_mode(self._require_flavour("land").land_mode)
        self.stop_stream()

    async def return_to_launch(self) -> None:
        await self.set_mode(self._require_flavour("return_to_launch").rtl_mode)
        self.stop_stream()

    # -- setpoints -------------------------------------------------------------------------
    def set_target(
        self,
        cell: Cell,
        altitude_m: float,
        velocity_ff_ned: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Make ``cell``'s centre at ``altitude_m`` what the stream sends, unless the target
        guard refuses it (then nothing changes and ``on_refused(cell, reason)`` fires)."""
        if self.target_guard is not None:
            reason = self.target_guard(cell)
            if reason:
                self.refused += 1
                if self.on_refused is not None:
                    self._call(self.on_refused, cell, reason)
                return
        n, e = grid.cell_to_ned(cell, self.cell_size_m, origin=self.start_cell)
        self.target_cell = cell
        self._stream.set_target(Target(n, e, -altitude_m, *velocity_ff_ned))

    def set_feed_forward(self, velocity_ned: tuple[float, float, float]) -> None:
        """Replace the velocity feed-forward of the target being streamed (the guard already
        accepted its position); no-op while nothing is streamed."""
        t = self._stream.target
        if t is not None and (t.vn_mps, t.ve_mps, t.vd_mps) != velocity_ned:
            # unchanged (a UAV holding its cell: zero), the target and its built message stay
            self._stream.target = dataclasses.replace(
                t, vn_mps=velocity_ned[0], ve_mps=velocity_ned[1], vd_mps=velocity_ned[2]
            )

    def feed_watchdog(self, deadline_s: float) -> None:
        """Keep the stream alive for ``deadline_s`` more seconds; unfed, it stops."""
        self._stream.feed(deadline_s)

    def set_stream_rate(self, rate_hz: float) -> None:
        """Wall-clock setpoint rate (mission rate x speedup), capped at ``setpoint_rate_max_hz``;
        with a shared clock this sets the rate of every vehicle on it."""
        self._clock.rate_hz = self._capped(rate_hz)

    def stop_stream(self) -> None:
        """Stop sending setpoints now (a deliberate stop: no watchdog event)."""
        self._stream.stop()
        self.target_cell = None

    def _capped(self, rate_hz: float) -> float:
        if rate_hz <= 0:
            raise ValueError(f"setpoint rate must be positive, got {rate_hz}")
        return min(rate_hz, self.config.setpoint_rate_max_hz)

    def _send_setpoint(self, t: Target) -> None:
        """Built once per target, only its time stamp renewed per send: 20 Hz x 250 vehicles
        is 5,000 sends a second, each paying for every object it makes."""
        flavour = self.flavour
        if flavour is None:
            return
        if self._setpoint is None or self._setpoint[0] is not t:
            sysid, compid = self._command_target()
            msg = self.link.mav.set_position_target_local_ned_encode(
                0,
                sysid,
                compid,
                MAV_FRAME_LOCAL_NED,
                flavour.setpoint_type_mask,
                t.north_m,
                t.east_m,
                t.down_m,
                t.vn_mps,
                t.ve_mps,
                t.vd_mps,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            )
            self._setpoint = (t, msg)
        msg = self._setpoint[1]
        msg.time_boot_ms = self.link.time_boot_ms()
        self._send(msg)

    def _watchdog_fired(self) -> None:
        if self.on_watchdog is not None:
            self._call(self.on_watchdog)


async def _poll(predicate: Callable[[], bool], timeout_s: float, step_s: float = 0.005) -> bool:
    """Wait for a condition that changes without a message (our own stream's count)."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() >= deadline:
            return False
        await asyncio.sleep(step_s)
    return True


def _power_of_ten(n: int) -> bool:
    while n % 10 == 0:
        n //= 10
    return n == 1


#: checks of the autopilot's messages before they become state: a reason to drop, or None
_CHECKS: dict[str, Callable[[Vehicle, mavlink.MAVLink_message], str | None]] = {
    "LOCAL_POSITION_NED": Vehicle._position_problem,
    "SYS_STATUS": Vehicle._battery_problem,
    "BATTERY_STATUS": Vehicle._battery_problem,
    "EXTENDED_SYS_STATE": Vehicle._landed_state_problem,
}

_HANDLERS: dict[str, Callable[[Vehicle, mavlink.MAVLink_message], None]] = {
    "HEARTBEAT": Vehicle._heartbeat,
    "LOCAL_POSITION_NED": Vehicle._local_position,
    "SYS_STATUS": Vehicle._sys_status,
    "BATTERY_STATUS": Vehicle._battery,
    "HOME_POSITION": Vehicle._home_position,
    "EXTENDED_SYS_STATE": Vehicle._extended_sys_state,
    "EKF_STATUS_REPORT": Vehicle._ekf_status,
    "COMMAND_ACK": Vehicle._command_ack,
}
