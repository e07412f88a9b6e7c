"""Headless mission driver: the MissionEngine against the world's truth, one joint step at a time.

Used by ``swarmctl bench`` (many runs in a process pool) and by tests. Each joint step: the
engine decides; each move is executed on the truth at ``t = step * step_duration_s`` (a move into
a cell blocked at ``t`` is not executed: the UAV stays, a wall collision); each UAV perceives at
the cell it is in (``World.observe``); the engine advances. A UAV whose cell a hazard covers
fails. The battery (``mission.battery_steps`` moves) fails a UAV inside the engine.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from swarmctl.mission import Mission
from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.registry import make_planner
from swarmctl.wire.grid import Cell
from swarmctl.wire.sensor import Observation, SensorModel
from swarmctl.world.truth import World


@dataclass
class RunResult:
    """Metrics of one headless run (the paper's Tables 1-2 columns and more)."""

    scenario: str
    algorithm: str
    seed: int
    agents: int
    victims: int
    steps: int
    steps_to_first_victim: int | None
    steps_to_all_victims: int | None
    steps_to_full_map: int | None
    moves_to_first_victim: int | None  # the same points in moves summed over the UAVs
    moves_to_all_victims: int | None
    moves_to_full_map: int | None
    explored_curve: list[int]  # known-free cells after each joint step (index 0 = after start)
    moves_curve: list[int]  # moves summed over the UAVs after each joint step (holds excluded)
    reachable_cells: int
    collisions: int
    revisits: int
    decisions: int
    compute_time_s: float  # process time spent in engine.decide/advance
    mission_time_s: float  # steps * mission.step_duration_s
    success: bool  # all victims found within max_steps
    done_reason: str
    victim_cells: tuple[Cell, ...] = ()  # where this run's victims were (drawn per run or not)
    trace: list[tuple[int, str, Cell, Cell]] | None = None


def engine_config(mission: Mission, stop_when: str = "explored") -> EngineConfig:
    """The engine's view of ``mission``: what bench, the environments and training share."""
    world = mission.world
    return EngineConfig(
        shape=world.shape,
        agents=tuple(mission.starts),
        starts=mission.starts,
        sensor=mission.sensor,
        n_victims=len(world.victims),
        max_steps=mission.limits.max_steps,
        stop_when=stop_when,
        battery_steps=mission.battery_steps,
    )


def fail_in_hazards(engine: MissionEngine, world: World, t_s: float) -> None:
    """Every live UAV whose cell a hazard blocks at ``t_s`` fails (before the next decision)."""
    blocked = world.blocked_at(t_s)
    for a in engine.live:
        if blocked[engine.positions[a]]:
            engine.fail(a, "hazard")


def execute_moves(
    engine: MissionEngine,
    world: World,
    sensor: SensorModel,
    moves: Mapping[str, Cell],
    t_s: float,
) -> dict[str, Observation]:
    """Execute the decided moves on the truth at ``t_s`` and perceive where each UAV is: a move
    into a cell blocked at ``t_s`` is not executed (the UAV stays, a wall collision).

    The check is :func:`~swarmctl.wire.grid.move_allowed`'s rule (target inside and free, a
    neighbour, no cut corner) on the world's flat wall bytes: the numpy scalar reads it replaces
    were about a tenth of an environment step's bytecodes."""
    walls = world.walls_at(t_s)
    rows, cols = world.shape
    positions = engine.positions
    observe = world.observe
    observations = {}
    for a, target in moves.items():
        here = positions[a]
        cell = here
        if target != here:
            r, c = here
            tr, tc = target
            dr, dc = tr - r, tc - c
            if (
                0 <= tr < rows
                and 0 <= tc < cols
                and -1 <= dr <= 1
                and -1 <= dc <= 1
                and not walls[tr * cols + tc]
                and (not (dr and dc) or not (walls[tr * cols + c] or walls[r * cols + tc]))
            ):
                cell = target
        observations[a] = observe(cell, t_s, sensor)
    return observations


def run_mission(
    mission: Mission,
    algorithm: str | None = None,
    seed: int | None = None,
    params: Mapping[str, Any] | None = None,
    stop_when: str = "explored",
    keep_trace: bool = False,
) -> RunResult:
    """Fly ``mission`` headless with its planner (or the one given) and measure it.

    ``steps_to_full_map`` is the step at which no reachable frontier was left (every cell
    reachable from the starts is then known), None if the run stopped otherwise.
    """
    if algorithm is not None or seed is not None or params is not None:
        mission = mission.with_planner(algorithm, seed, params)
    spec = mission.planner
    world = mission.world
    sensor = mission.sensor
    starts = mission.starts
    agents = tuple(starts)
    planner = make_planner(spec.algorithm, spec.params, spec.seed)
    if spec.qtable_in is not None:
        planner.load(spec.qtable_in)
    engine = MissionEngine(engine_config(mission, stop_when), planner)
    dt = mission.step_duration_s
    clock = time.process_time
    spent = 0.0

    t0 = clock()
    engine.start({a: world.observe(starts[a], 0.0, sensor) for a in agents})
    spent += clock() - t0
    curve = [engine.explored_cells]
    moved = [0]
    first_victim: int | None = 0 if engine.found_victims else None
    decisions = 0
    while not engine.done:
        t_s = engine.step * dt
        fail_in_hazards(engine, world, t_s)
        if engine.done:
            break
        t0 = clock()
        moves = engine.decide()
        spent += clock() - t0
        decisions += len(moves)
        observations = execute_moves(engine, world, sensor, moves, t_s)
        t0 = clock()
        engine.advance(observations)
        spent += clock() - t0
        curve.append(engine.explored_cells)
        moved.append(sum(engine.moves_by_agent.values()))
        if first_victim is None and engine.found_victims:
            first_victim = engine.step

    n_victims = len(world.victims)
    all_found = len(engine.found_victims) >= n_victims
    steps_all = max((s for _, s in engine.found_victims.values()), default=0) if all_found else None
    steps_full = engine.step if engine.done_reason == "explored" else None
    if spec.qtable_out is not None:
        planner.save(spec.qtable_out)

    def moves_at(step: int | None) -> int | None:
        return None if step is None else moved[step]

    return RunResult(
        scenario=mission.name,
        algorithm=spec.algorithm,
        seed=spec.seed,
        agents=len(agents),
        victims=n_victims,
        steps=engine.step,
        steps_to_first_victim=first_victim,
        steps_to_all_victims=steps_all,
        steps_to_full_map=steps_full,
        moves_to_first_victim=moves_at(first_victim),
        moves_to_all_victims=moves_at(steps_all),
        moves_to_full_map=moves_at(steps_full),
        explored_curve=curve,
        moves_curve=moved,
        reachable_cells=int(world.reachable(list(starts.values())).sum()),
        collisions=engine.collisions,
        revisits=engine.revisits,
        decisions=decisions,
        compute_time_s=spent,
        mission_time_s=engine.step * dt,
        success=all_found,
        done_reason=engine.done_reason,
        victim_cells=world.victims,
        trace=list(engine.trace) if keep_trace else None,
    )
