"""Write the bundled maps (``missions/maps/*.map``) from fixed generator seeds.

Run from anywhere: ``python missions/make_maps.py`` (``--check`` only verifies that the committed
files are this script's output). Each entry is ``name: (kind, seed, parameters)`` for
``swarmctl.world.generate``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from swarmctl.world import generate, load_movingai, save_movingai

MAPS: dict[str, tuple[str, int, dict[str, object]]] = {
    # paper Table 1 analogues: single agent, rising difficulty
    "maze-1": ("maze", 11, dict(rows=31, cols=31, dead_end_bias=0.2, loop_fraction=0.10)),
    "maze-2": ("maze", 12, dict(rows=33, cols=33, dead_end_bias=0.7, loop_fraction=0.03)),
    "maze-3": (
        "maze",
        13,
        dict(rows=37, cols=37, corridor_cells=2, dead_end_bias=0.9, narrow_fraction=0.6),
    ),
    # paper Table 2 analogues: street grids for 4, 4 and 2 agents
    "road-1": (
        "roadmap",
        21,
        dict(
            rows=64,
            cols=64,
            street_cells=2,
            block_min_cells=4,
            block_max_cells=9,
            closed_fraction=0.15,
            courtyard_fraction=0.3,
        ),
    ),
    "road-2": (
        "roadmap",
        22,
        dict(
            rows=72,
            cols=72,
            street_cells=1,
            block_min_cells=3,
            block_max_cells=8,
            closed_fraction=0.2,
            courtyard_fraction=0.3,
        ),
    ),
    "road-3": (
        "roadmap",
        23,
        dict(
            rows=56,
            cols=56,
            street_cells=1,
            block_min_cells=3,
            block_max_cells=8,
            closed_fraction=0.2,
            courtyard_fraction=0.25,
        ),
    ),
    # tunnels
    "tunnel-fire": (
        "tunnel",
        31,
        dict(length_cells=100, bore_cells=3, pillar_cells=4, cross_every_cells=24, vehicles=5),
    ),
    "tunnel-collapse": (
        "tunnel",
        32,
        dict(length_cells=90, bore_cells=2, pillar_cells=3, cross_every_cells=20, vehicles=3),
    ),
    "quickstart": (
        "tunnel",
        41,
        dict(
            length_cells=40,
            bore_cells=3,
            pillar_cells=4,
            cross_every_cells=12,
            vehicles=2,
            vehicle_length_cells=3,
        ),
    ),
}


def build(name: str) -> np.ndarray:
    """The map ``name`` as this script generates it."""
    kind, seed, params = MAPS[name]
    return generate(kind, seed, **params)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "maps")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    stale = []
    for name in MAPS:
        blocked = build(name)
        path = args.out / f"{name}.map"
        if args.check:
            if not path.is_file() or not np.array_equal(load_movingai(path), blocked):
                stale.append(name)
            continue
        save_movingai(path, blocked)
        print(f"{path.name}: {blocked.shape[0]}x{blocked.shape[1]}, {int((~blocked).sum())} free")
    if stale:
        print(f"stale maps (re-run without --check): {', '.join(stale)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
