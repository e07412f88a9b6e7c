"""Write the tunnel suite (``missions/tunnels/*.yaml`` and their ``maps/*.map``) from fixed seeds.

Run from anywhere: ``python missions/make_tunnels.py`` (``--check`` only verifies that the
committed files are this script's output). Layout ``i`` is generated with seed ``1000 + i``:
its kind cycles through bent twin bores, room-and-pillar mines and metro networks
(:mod:`swarmctl.world.tunnels`), its parameters are drawn from that seed, it flies
``2 + i % 7`` UAVs and hides ``2 + (3 i + 1) % 7`` victims. The UAVs start next to each other at
the entrance (the free cell farthest west, then the nearest free cells by path, as a team
enters a portal); victims lie on free cells at least 6 steps from the entrance.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.world import generate, load_movingai, save_movingai

LAYOUTS = 36
KINDS = ("twin-bore", "mine", "metro")
ROOT = Path(__file__).resolve().parent / "tunnels"


def layout_params(kind: str, rng: np.random.Generator) -> dict[str, object]:
    """Generator parameters of one layout, drawn from ``rng``."""
    draw = lambda lo, hi: int(rng.integers(lo, hi + 1))  # noqa: E731
    if kind == "twin-bore":
        bore, pillar, bend = draw(1, 3), draw(3, 5), draw(0, 5)
        return dict(
            rows=2 * bore + pillar + 2 * bend + 8,
            cols=draw(56, 90),
            bore_cells=bore,
            pillar_cells=pillar,
            segments=draw(3, 7),
            bend_cells=bend,
            cross_every=draw(1, 2),
            dead_ends=draw(1, 4),
            adit_cells=draw(3, 8),
        )
    if kind == "mine":
        return dict(
            rows=draw(28, 42),
            cols=draw(34, 50),
            pillar_cells=draw(2, 4),
            entry_cells=draw(1, 2),
            collapsed_fraction=round(float(rng.uniform(0.05, 0.3)), 2),
            unmined_fraction=round(float(rng.uniform(0.1, 0.3)), 2),
            drift_cells=draw(4, 10),
        )
    side = draw(40, 56)
    return dict(
        rows=side,
        cols=draw(40, 56),
        stations=draw(4, 7),
        station_cells=draw(6, 10),
        tunnel_cells=draw(1, 2),
        extra_links=draw(0, 2),
        sidings=draw(1, 4),
    )


def layout(i: int) -> tuple[str, str, np.ndarray, list[tuple[int, int]], list[tuple[int, int]]]:
    """``(name, description, blocked, starts, victims)`` of layout ``i``."""
    kind = KINDS[i % len(KINDS)]
    rng = np.random.default_rng(1000 + i)
    params = layout_params(kind, rng)
    blocked = generate(kind, 1000 + i, **params)
    free = np.argwhere(~blocked)
    entrance = tuple(int(x) for x in free[np.lexsort((free[:, 0], free[:, 1]))[0]])
    dist = distance_field(~blocked, [entrance])
    cells = np.argwhere(dist != UNREACHABLE)
    order = np.lexsort((cells[:, 1], cells[:, 0], dist[cells[:, 0], cells[:, 1]]))
    n_uavs, n_victims = 2 + i % 7, 2 + (3 * i + 1) % 7
    starts = [tuple(int(x) for x in cells[k]) for k in order[:n_uavs]]
    far = cells[dist[cells[:, 0], cells[:, 1]] >= 6]
    picks = rng.choice(len(far), size=n_victims, replace=False)
    victims = sorted(tuple(int(x) for x in far[k]) for k in picks)
    text = ", ".join(f"{k}={v}" for k, v in params.items())
    name = f"{i:02d}-{kind}"
    description = f"{kind} layout, generator seed {1000 + i} ({text})"
    return name, description, blocked, starts, victims


def mission_text(name: str, description: str, starts: list, victims: list) -> str:
    fleet = "\n".join(
        f"  - {{id: uav{k + 1}, start: [{r}, {c}]}}" for k, (r, c) in enumerate(starts)
    )
    vics = ", ".join(f"[{r}, {c}]" for r, c in victims)
    return (
        f"name: {name}\n"
        f"description: >\n  {description}\n"
        f"world:\n  map: maps/{name}.map\n  cell_size_m: 2.0\n  victims: [{vics}]\n"
        f"fleet:\n{fleet}\n"
        "sensor: {range_cells: 1, sectors: 72}\n"
        "planner: {seed: 0}\n"
        "limits: {max_steps: 3000}\n"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    parser.add_argument("--out", type=Path, default=ROOT)
    args = parser.parse_args(argv)
    stale = []
    if not args.check:
        (args.out / "maps").mkdir(parents=True, exist_ok=True)
    for i in range(LAYOUTS):
        name, description, blocked, starts, victims = layout(i)
        yaml_path = args.out / f"{name}.yaml"
        map_path = args.out / "maps" / f"{name}.map"
        text = mission_text(name, description, starts, victims)
        if args.check:
            same = (
                yaml_path.is_file()
                and yaml_path.read_text() == text
                and map_path.is_file()
                and np.array_equal(load_movingai(map_path), blocked)
            )
            if not same:
                stale.append(name)
            continue
        save_movingai(map_path, blocked)
        yaml_path.write_text(text)
        print(
            f"{name}: {blocked.shape[0]}x{blocked.shape[1]}, {int((~blocked).sum())} free, "
            f"{len(starts)} UAVs, {len(victims)} victims"
        )
    if stale:
        print(f"stale missions (re-run without --check): {', '.join(stale)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
