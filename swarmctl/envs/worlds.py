"""Missions for the environments from a Moving AI map or a generated layout.

A bundled mission or any mission file is already a world; a bare ``.map`` file or a generator
spec has no fleet and no victims, so they are placed here: the UAVs on the free cells nearest
the map's first free cell (the "portal"), the victims drawn among the other reachable cells.
The result goes through the mission loader like a file would, so every check of a mission
file applies.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from swarmctl.mission import Mission, mission_from_text
from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.world.generate import generate
from swarmctl.world.maps import load_movingai


def _place(
    blocked: np.ndarray, agents: int, victims: int, seed: int
) -> tuple[list[list[int]], list[list[int]]]:
    free = np.argwhere(~blocked)
    if len(free) < agents + victims:
        raise ValueError(
            f"the map has {len(free)} free cells, too few for {agents} UAVs and {victims} victims"
        )
    portal = (int(free[0][0]), int(free[0][1]))
    dist = distance_field(~blocked, [portal])
    reach = np.argwhere(dist != UNREACHABLE)
    order = np.lexsort((reach[:, 1], reach[:, 0], dist[reach[:, 0], reach[:, 1]]))
    if len(order) < agents + victims:
        raise ValueError("too few cells reachable from the first free cell")
    starts = [[int(x) for x in reach[i]] for i in order[:agents]]
    rest = order[agents:]
    picks = np.random.default_rng(seed).choice(len(rest), size=victims, replace=False)
    return starts, [[int(x) for x in reach[rest[k]]] for k in sorted(picks)]


def world_mission(
    world: Mapping[str, Any] | str | Path,
    agents: int = 4,
    victims: int = 3,
    seed: int = 0,
    max_steps: int = 5000,
    name: str | None = None,
) -> Mission:
    """A mission on a Moving AI ``.map`` file or on ``generate`` parameters
    (``{"kind": "tunnel", "seed": 3, "rows": 64, "cols": 64}``), with ``agents`` UAVs and
    ``victims`` victims placed from ``seed``."""
    if agents < 1 or victims < 0:
        raise ValueError("need at least one UAV and no negative victim count")
    if isinstance(world, Mapping):
        spec = dict(world)
        params = {k: v for k, v in spec.items() if k not in ("kind", "seed")}
        blocked = generate(str(spec["kind"]), int(spec.get("seed", 0)), **params)
        spec.setdefault("seed", 0)
        world_doc: dict[str, Any] = {"generate": spec}
        default_name = f"{spec['kind']}-{spec['seed']}"
    else:
        path = Path(world).resolve()
        blocked = load_movingai(path)
        world_doc = {"map": str(path)}
        default_name = path.stem
    starts, cells = _place(blocked, agents, victims, seed)
    doc = {
        "name": name or default_name,
        "world": {**world_doc, "victims": cells},
        "fleet": [{"id": f"uav{i + 1}", "start": s} for i, s in enumerate(starts)],
        "limits": {"max_steps": max_steps},
    }
    return mission_from_text(yaml.safe_dump(doc, sort_keys=False), doc["name"], Path.cwd())
