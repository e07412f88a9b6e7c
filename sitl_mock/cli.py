"""``sitl-mock``: run N mock PX4/ArduPilot vehicles until interrupted.

``sitl-mock --count N --autopilot px4|ardupilot [--mission M.yaml] ...`` starts the vehicles;
``sitl-mock world --attach ...`` (``sitl_mock.attach``) publishes world perception for external
vehicles. Bad flags or files: one line on stderr, exit code 2.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import importlib
import signal
import sys
from collections.abc import Callable

from sitl_mock.config import AUTOPILOTS, EKF_COLD_START_S, MockConfig
from sitl_mock.tasks import MockCrashed
from swarmctl.errors import UserError

#: subcommand -> (module with add_arguments/run, one-line help); imported only when used
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "world": ("sitl_mock.attach", "publish world perception for external vehicles"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every user error
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {text}")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 1 <= value <= 250:
        raise argparse.ArgumentTypeError(f"must be 1..250, got {text}")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value < 65536:
        raise argparse.ArgumentTypeError(f"must be 0..65535, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="sitl-mock", description=__doc__.splitlines()[0])
    p.add_argument("--count", type=_count, default=1, help="number of vehicles (default 1)")
    p.add_argument("--autopilot", choices=AUTOPILOTS, default="px4", help="flavour (default px4)")
    p.add_argument("--mission", help="mission YAML: fleet starts, walls, origin, battery")
    p.add_argument("--speedup", type=_positive, default=1.0, help="simulated s per wall s")
    p.add_argument(
        "--base-port",
        type=_port,
        default=14540,
        help="vehicle i sends to udp 127.0.0.1:(base-port + i); 0 = free ports",
    )
    p.add_argument("--network", help="udp:HOST:PORT: all vehicles on one socket to one endpoint")
    p.add_argument(
        "--gcs-base-port",
        type=_port,
        help="vehicle i also listens on udp 127.0.0.1:(PORT + i), a second link with its own "
        "streams (PX4 SITL: 18570; 0 = free ports)",
    )
    p.add_argument(
        "--ekf-align-s",
        type=_non_negative,
        default=EKF_COLD_START_S,
        help=f"ArduPilot: simulated s until the EKF has a position (default {EKF_COLD_START_S:g}, "
        "a cold ArduCopter SITL)",
    )
    p.add_argument(
        "--heartbeat-hz", type=_positive, default=1.0, help="HEARTBEAT rate, simulated Hz"
    )
    p.add_argument("--faults", help="fault schedule YAML (docs/sitl_mock.md)")
    p.add_argument("--signing-key-file", help="MAVLink 2 signing key: 32 raw bytes or 64 hex")
    p.add_argument("--log", help="JSON-lines file for the mock's own log")
    return p


def _subcommand(argv: list[str]) -> Callable[[], int | None] | None:
    """The run of a subcommand (``sitl-mock world ...``) with its parsed flags, or None."""
    if not argv or argv[0] not in SUBCOMMANDS:
        return None
    module_name, help_text = SUBCOMMANDS[argv[0]]
    module = importlib.import_module(module_name)
    sp = _Parser(prog=f"sitl-mock {argv[0]}", description=help_text)
    module.add_arguments(sp)
    args = sp.parse_args(argv[1:])
    return lambda: module.run(args)


def config_from_args(args: argparse.Namespace) -> MockConfig:
    """The MockConfig the flags describe (loads the mission and key; UserError on bad input)."""
    mission = None
    if args.mission:
        from swarmctl.mission import load_mission

        mission = load_mission(args.mission)
    key = None
    if args.signing_key_file:
        from swarmctl.wire.signing import load_key

        key = load_key(args.signing_key_file)
    faults = None
    if args.faults:
        from sitl_mock.faults import load_faults

        faults = load_faults(args.faults)
    if args.network:
        from sitl_mock.fleet import parse_network

        parse_network(args.network)
    return MockConfig(
        count=args.count,
        autopilot=args.autopilot,
        mission=mission,
        speedup=args.speedup,
        base_port=args.base_port,
        network=args.network,
        faults=faults,
        signing_key=key,
        log_path=args.log,
        ekf_align_s=args.ekf_align_s,
        heartbeat_hz=args.heartbeat_hz,
        gcs_base_port=args.gcs_base_port,
    )


async def serve(config: MockConfig) -> None:
    """Run the fleet, print one line per vehicle, stop on SIGINT/SIGTERM."""
    from sitl_mock.fleet import MockFleet

    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError):
            loop.add_signal_handler(sig, stop.set)
    async with MockFleet(config) as fleet:
        gcs = fleet.gcs_endpoints or [""] * len(fleet.vehicles)
        for v, endpoint, second in zip(fleet.vehicles, fleet.endpoints, gcs, strict=True):
            extra = f" gcs {second}" if second else ""
            print(f"sysid {v.sysid} {fleet.flavour.name} {endpoint}{extra}", flush=True)
        await stop.wait()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sitl-mock`` console script."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        run = _subcommand(argv)
        if run is not None:
            return int(run() or 0)
        args = build_parser().parse_args(argv)
        asyncio.run(serve(config_from_args(args)))
    except UserError as exc:
        print(f"sitl-mock: error: {exc}", file=sys.stderr)
        return 2
    except MockCrashed as exc:  # logged with its traceback (logging, and the mock's log)
        print(f"sitl-mock: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
