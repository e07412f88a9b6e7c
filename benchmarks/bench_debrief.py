"""What a debrief costs (docs/replay.md, "Debrief cost"): ``swarmctl replay``'s stages on a flown
record, and reading a long tlog.

The bundled quickstart mission is flown once with the embedded mock (``swarmctl fly``, PX4
flavour, speedup 10). Timed on its record, median of ``--repeats``: loading it (tlog read and
decoded, events and report parsed: ``flightlog.load_flight``), building the debrief
(``summary.build_debrief``), the map PNG, the coverage PNG and the animated GIF
(``figures``). Then the same tlog written ``--copies`` times over into one file, the stamps
shifted so time runs on, for what reading and decoding a long flight costs per packet
(``read_tlog`` + ``decode_records``, as ``load_flight`` does).

    python benchmarks/bench_debrief.py [--repeats 3] [--copies 20]
"""

from __future__ import annotations

import argparse
import asyncio
import io
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from swarmctl.bench.runs import suite_dir
from swarmctl.debrief import figures, flightlog, summary
from swarmctl.flight import FlyOptions, fly
from swarmctl.records import TlogWriter, read_tlog

QUICKSTART = suite_dir() / "quickstart.yaml"


def median_s(repeats: int, work: Callable[[], object]) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        work()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def long_tlog(tlog: Path, copies: int, out: Path) -> int:
    """``copies`` of the tlog back to back, each shifted to start after the last; packets."""
    records = read_tlog(tlog).records
    span = records[-1].t_unix_s - records[0].t_unix_s + 0.02
    writer = TlogWriter(out)
    for k in range(copies):
        for rec in records:
            writer.write(rec.packet, rec.t_unix_s + k * span)
    writer.flush()
    return copies * len(records)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--copies", type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(tmp) / "logs"
        options = FlyOptions(mission_path=QUICKSTART, logs_dir=logs, live=False, out=io.StringIO())
        if asyncio.run(fly(options)) != 0:
            raise SystemExit("the quickstart flight did not end with exit 0")
        (record,) = list(logs.iterdir())
        flight = flightlog.load_flight(record)
        d = summary.build_debrief(flight)
        n = len(flight.packets)
        print(f"# bench_debrief: quickstart flight, {n} tlog packets, median of {args.repeats}")
        stages: list[tuple[str, Callable[[], object]]] = [
            ("load_flight (read, decode, parse)", lambda: flightlog.load_flight(record)),
            ("build_debrief", lambda: summary.build_debrief(flight)),
            ("map PNG", lambda: figures.map_png(d, Path(tmp) / "map.png")),
            ("coverage PNG", lambda: figures.coverage_png(d, Path(tmp) / "coverage.png")),
            ("animated GIF", lambda: figures.animation_gif(d, Path(tmp) / "flight.gif")),
        ]
        for name, work in stages:
            print(f"{name:<36} {median_s(args.repeats, work):7.2f} s", flush=True)
        big = Path(tmp) / "long.tlog"
        packets = long_tlog(record / "flight.tlog", args.copies, big)
        read = median_s(args.repeats, lambda: flightlog.decode_records(read_tlog(big).records))
        print(
            f"read + decode, {args.copies} copies ({packets} packets): {read:.2f} s, "
            f"{read / packets * 1e6:.1f} us per packet"
        )


if __name__ == "__main__":
    main()
