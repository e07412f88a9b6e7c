"""Small worlds and a driver for planning tests (no mission files needed)."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.registry import make_planner
from swarmctl.wire.grid import move_allowed
from swarmctl.wire.sensor import SensorModel
from swarmctl.world import World, generate

SENSOR = SensorModel(range_cells=1.0, cell_size_m=2.0)


def parse(rows: list[str]) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """``#`` wall, ``.`` free, ``V`` victim; row 0 is the first string."""
    blocked = np.array([[ch == "#" for ch in r] for r in rows], dtype=bool)
    victims = [(r, c) for r, row in enumerate(rows) for c, ch in enumerate(row) if ch == "V"]
    return blocked, victims


ROOMS = [
    "##########",
    "#....#..V#",
    "#.##.#.#.#",
    "#.#..#.#.#",
    "#.#.##.#.#",
    "#...V....#",
    "####.###.#",
    "#V.......#",
    "##########",
]


def drive(
    world: World,
    starts: dict,
    algorithm: str,
    seed: int = 0,
    max_steps: int = 2000,
    params: dict | None = None,
    stop_when: str = "explored",
) -> MissionEngine:
    """Run an engine on the truth the way simulate.run_mission does (static world)."""
    config = EngineConfig(
        shape=world.shape,
        agents=tuple(starts),
        starts=starts,
        sensor=SENSOR,
        n_victims=len(world.victims),
        max_steps=max_steps,
        stop_when=stop_when,
    )
    engine = MissionEngine(config, make_planner(algorithm, params or {}, seed))
    engine.start({a: world.observe(c, 0.0, SENSOR) for a, c in starts.items()})
    while not engine.done:
        moves = engine.decide()
        obs = {}
        for a, cell in moves.items():
            here = engine.positions[a]
            reached = cell if move_allowed(world.blocked, here, cell) else here
            obs[a] = world.observe(reached, 0.0, SENSOR)
        engine.advance(obs)
    return engine


@pytest.fixture
def rooms() -> World:
    blocked, victims = parse(ROOMS)
    return World(blocked, victims)


@pytest.fixture(scope="session")
def maze() -> World:
    blocked = generate("maze", 3, rows=15, cols=15)
    free = np.argwhere(~blocked)
    return World(
        blocked, [tuple(int(x) for x in free[-1]), tuple(int(x) for x in free[len(free) // 2])]
    )
