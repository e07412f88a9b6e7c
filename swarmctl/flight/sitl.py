"""``swarmctl fly --sitl ardupilot=PATH|px4=DIR``: one real SITL instance per fleet entry.

Each instance gets its own folder in the flight's record folder (its parameters, logs and
output stay with the flight), its system id and its own ports, picked free on 127.0.0.1. The
controller stays their parent for the whole flight (ArduPilot SITL exits when the process that
started it is gone) and stops them afterwards. The tunnel world's perception is published for
them by ``sitl_mock``'s attachment, in this process, on each instance's second MAVLink port.

Ports, as the autopilots document and as measured on the builds in docs/sitl.md:
- ArduPilot ``-I i``: SERIAL0 tcp 5760 + 10 i (the controller), SERIAL1 tcp 5762 + 10 i
  (perception), SERIAL2 tcp 5763 + 10 i; it waits for a client on SERIAL0 before it runs.
- PX4 ``-i i``: system id i + 1; the offboard link sends to udp 14540 + i and listens on
  14580 + i; the ground-station link listens on udp 18570 + i, and what a companion sends there
  is forwarded to the offboard link.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import os
import signal
import socket
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from swarmctl.errors import UserError

if TYPE_CHECKING:
    from sitl_mock.faults import FaultSchedule
    from swarmctl.mission import Mission

KINDS = ("ardupilot", "px4")
#: the highest instance index tried when looking for free ports
_MAX_INSTANCE = 40
_STOP_WAIT_S = 5.0


@dataclass(frozen=True)
class SitlSpec:
    """What ``--sitl`` asked for: the autopilot and where its build is."""

    kind: str
    path: Path


def parse_sitl(text: str) -> SitlSpec:
    """``ardupilot=PATH`` (the arducopter binary) or ``px4=DIR`` (the extracted px4-sitl
    folder, with bin/px4 and etc/); anything else is a one-line :class:`UserError`."""
    kind, sep, path_text = text.partition("=")
    if not sep or kind not in KINDS or not path_text:
        raise UserError(f"--sitl {text!r}: expected ardupilot=PATH or px4=DIR")
    path = Path(path_text).expanduser()
    if kind == "ardupilot":
        if not path.is_file() or not os.access(path, os.X_OK):
            raise UserError(f"--sitl ardupilot={path_text}: not an executable file")
    elif not (path / "bin" / "px4").is_file() or not (path / "etc").is_dir():
        raise UserError(f"--sitl px4={path_text}: no bin/px4 and etc/ in that folder")
    return SitlSpec(kind, path.resolve())


@dataclass
class Instance:
    """One running SITL: the fleet entry it flies, its ports and its process."""

    uav: str
    sysid: int
    index: int
    folder: Path
    connect: str  # the controller's endpoint
    perception: str  # where the tunnel world's companion talks to it
    process: asyncio.subprocess.Process | None = None


class SitlFleet:
    """Starts one instance per fleet entry (``async with``), stops them all on exit.

    ``mission`` is the loaded mission; ``with_endpoints()`` returns it with each fleet entry's
    ``connect:`` and ``sysid`` set to its instance.
    """

    def __init__(
        self,
        spec: SitlSpec,
        mission: Mission,
        records: Path,
        speedup: float,
        faults_path: Path | None = None,
    ) -> None:
        """``faults_path``: a fault file whose link faults a relay applies between the
        controller and each instance (swarmctl.flight.radio); other kinds are refused."""
        self.spec = spec
        self.mission = mission
        self.speedup = speedup
        self.faults = _link_faults(faults_path) if faults_path is not None else None
        self.instances = self._plan(records / "sitl")
        self._exit = contextlib.AsyncExitStack()

    def with_endpoints(self) -> Mission:
        """The mission flown against these instances."""
        fleet = tuple(
            dataclasses.replace(e, connect=i.connect, sysid=i.sysid)
            for e, i in zip(self.mission.fleet, self.instances, strict=True)
        )
        return dataclasses.replace(self.mission, fleet=fleet, network=None)

    async def __aenter__(self) -> SitlFleet:
        try:
            for inst in self.instances:
                inst.folder.mkdir(parents=True, exist_ok=True)
                inst.process = await self._start(inst)
                self._exit.push_async_callback(_stop, inst.process)
                if self.faults is not None:
                    await self._radio(inst)
            await self._attach()
        except BaseException:
            await self._exit.aclose()
            raise
        return self

    async def __aexit__(self, *exc: object) -> None:
        """Stop the perception, then every instance (SIGTERM, then SIGKILL after a wait)."""
        await self._exit.aclose()

    # -- planning -------------------------------------------------------------------------
    def _plan(self, root: Path) -> list[Instance]:
        fleet = self.mission.fleet
        sysids = [e.sysid if e.sysid is not None else k + 1 for k, e in enumerate(fleet)]
        out: list[Instance] = []
        taken: set[int] = set()
        for entry, sysid in zip(fleet, sysids, strict=True):
            index = self._instance_index(entry.id, sysid, taken)
            taken.add(index)
            if self.spec.kind == "ardupilot":
                base = 5760 + 10 * index
                connect, perception = f"tcp:127.0.0.1:{base}", f"tcp:127.0.0.1:{base + 2}"
            else:
                connect = f"udpin:127.0.0.1:{14540 + index}"
                perception = f"udpout:127.0.0.1:{18570 + index}"
            out.append(Instance(entry.id, sysid, index, root / entry.id, connect, perception))
        return out

    def _instance_index(self, uav: str, sysid: int, taken: set[int]) -> int:
        """ArduPilot: the first ``-I`` whose ports are free (``--sysid`` sets the id). PX4: its
        startup script gives instance i system id i + 1, so the index follows the sysid."""
        if self.spec.kind == "ardupilot":
            return _free_ardupilot_index(taken)
        index = sysid - 1
        busy = [p for p in _px4_ports(index) if not _free(socket.SOCK_DGRAM, p)]
        if busy:
            raise UserError(
                f"--sitl px4: instance {index} (system {sysid}, fleet entry {uav}) "
                f"needs udp ports {busy} on 127.0.0.1, which are in use"
            )
        return index

    # -- processes ------------------------------------------------------------------------
    async def _start(self, inst: Instance) -> asyncio.subprocess.Process:
        out = open(inst.folder / "sitl.log", "wb")  # noqa: SIM115 - the child owns it
        try:
            if self.spec.kind == "ardupilot":
                argv = [
                    str(self.spec.path),
                    "--model",
                    "+",
                    "--speedup",
                    f"{self.speedup:g}",
                    "-I",
                    str(inst.index),
                    "--sysid",
                    str(inst.sysid),
                    "-w",
                ]
                defaults = self.spec.path.parent / "copter.parm"
                if defaults.is_file():  # ArduPilot's SITL defaults, where the build has them
                    argv += ["--defaults", str(defaults)]
                env = None
            else:
                argv = [
                    str(self.spec.path / "bin" / "px4"),
                    "-i",
                    str(inst.index),
                    "-d",
                    str(self.spec.path / "etc"),
                ]
                env = {
                    **os.environ,
                    "PX4_SYS_AUTOSTART": "10040",
                    "PX4_SIM_MODEL": "sihsim_quadx",
                    "PX4_SIM_SPEED_FACTOR": f"{self.speedup:g}",
                }
            try:
                return await asyncio.create_subprocess_exec(
                    *argv,
                    cwd=inst.folder,
                    env=env,
                    stdin=asyncio.subprocess.DEVNULL,
                    stdout=out,
                    stderr=asyncio.subprocess.STDOUT,
                    start_new_session=True,
                )
            except OSError as exc:
                raise UserError(f"--sitl {self.spec.kind}: cannot start {argv[0]}: {exc}") from None
        finally:
            out.close()

    async def _radio(self, inst: Instance) -> None:
        """Route the controller's link to ``inst`` through a drill relay."""
        from swarmctl.flight.radio import TcpRadio, UdpRadio, make_schedule

        assert self.faults is not None
        schedule = make_schedule(self.faults.faults, inst.sysid, self.speedup, self.faults.seed)
        if self.spec.kind == "ardupilot":
            radio: TcpRadio | UdpRadio = TcpRadio(5760 + 10 * inst.index, schedule)
            await radio.start()
            inst.connect = f"tcp:127.0.0.1:{radio.port}"
        else:
            radio = UdpRadio(14540 + inst.index, schedule)
            await radio.start()
            inst.connect = f"udpin:127.0.0.1:{radio.port}"
        self._exit.push_async_callback(radio.aclose)

    async def _attach(self) -> None:
        from sitl_mock.attach import Attachment
        from swarmctl.wire.endpoint import parse_endpoint

        notes = self._exit.enter_context(
            open(self.instances[0].folder.parent / "perception.log", "a", encoding="utf-8")
        )

        def note(line: str) -> None:
            notes.write(line + "\n")
            notes.flush()

        attachment = Attachment(
            endpoints=[parse_endpoint(i.perception) for i in self.instances],
            mission=self.with_endpoints(),
            on_found=note,
            on_note=note,
        )
        await self._exit.enter_async_context(attachment)


def _link_faults(path: Path) -> FaultSchedule:
    """The fault file's schedule; only the link kinds can be played against a real SITL."""
    from sitl_mock.faults import LINK_KINDS, load_faults

    schedule = load_faults(path)
    for fault in schedule.faults:
        if fault.kind not in LINK_KINDS:
            raise UserError(
                f"{fault.where}: kind: {fault.kind} cannot be injected into a real SITL; "
                f"with --sitl only the link faults apply ({', '.join(LINK_KINDS)})"
            )
    return schedule


def _px4_ports(index: int) -> tuple[int, ...]:
    return (14540 + index, 14580 + index, 18570 + index)


def _free_ardupilot_index(taken: set[int]) -> int:
    for index in range(_MAX_INSTANCE):
        if index in taken:
            continue
        base = 5760 + 10 * index
        if all(_free(socket.SOCK_STREAM, p) for p in (base, base + 2, base + 3)):
            return index
    raise UserError(f"--sitl ardupilot: no free instance ports among -I 0..{_MAX_INSTANCE - 1}")


def _free(kind: socket.SocketKind, port: int) -> bool:
    """Nothing is bound to ``port`` (TCP or UDP) on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


async def _stop(process: asyncio.subprocess.Process | None) -> None:
    if process is None or process.returncode is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    try:
        await asyncio.wait_for(process.wait(), _STOP_WAIT_S)
    except TimeoutError:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        await process.wait()
