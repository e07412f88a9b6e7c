"""The engine's cached answer to "is a frontier still reachable?" equals a fresh search after
every step: under random actions (many belief changes) and under a planner on maps where
hazards turn known-free cells blocked."""

import numpy as np
import pytest

from swarmctl.bench.runs import suite_dir
from swarmctl.bench.simulate import engine_config, execute_moves, fail_in_hazards
from swarmctl.envs.core import RescueSim
from swarmctl.mission import load_mission
from swarmctl.planning.belief import FREE
from swarmctl.planning.engine import MissionEngine
from swarmctl.planning.paths import search
from swarmctl.planning.registry import make_planner


def _fresh_answer(engine: MissionEngine) -> bool:
    belief = engine.belief
    if not belief.frontier.cells - belief.blacklist:
        return False
    starts = [belief.graph.index(engine.positions[a]) for a in engine.live]
    found = search(
        belief.graph,
        belief.cells,
        FREE,
        starts,
        belief.frontier.cells,
        1,
        excluded=belief.blacklist,
    )
    return bool(found.goals)


@pytest.mark.parametrize("mission", ["paper/road-1.yaml", "tunnel-fire.yaml"])
def test_cached_answer_equals_a_fresh_search_under_random_actions(mission):
    sim = RescueSim(suite_dir() / mission)
    rng = np.random.default_rng(7)
    changed_steps = 0
    for _ in range(2):  # episodes
        sim.reset()
        engine = sim.engine
        for _ in range(800):
            if not sim.live:
                break
            version = engine.belief.version
            sim.step({a: int(rng.integers(9)) for a in sim.live})
            if engine.live:
                assert engine.has_reachable_frontier() == _fresh_answer(engine)
                changed_steps += engine.belief.version != version
    assert changed_steps > 50  # checked after many belief changes


@pytest.mark.parametrize("algorithm", ["nearest-frontier", "gwo-iql"])
def test_cached_answer_equals_a_fresh_search_where_free_cells_close(algorithm):
    mission = load_mission(suite_dir() / "tunnel-collapse.yaml")
    world, sensor, dt = mission.world, mission.sensor, mission.step_duration_s
    engine = MissionEngine(engine_config(mission), make_planner(algorithm, {}, 0))
    engine.start({a: world.observe(mission.starts[a], 0.0, sensor) for a in engine.live})
    while not engine.done:
        t_s = engine.step * dt
        fail_in_hazards(engine, world, t_s)
        if engine.done:
            break
        engine.advance(execute_moves(engine, world, sensor, engine.decide(), t_s))
        if engine.live:
            assert engine.has_reachable_frontier() == _fresh_answer(engine)
    assert engine.belief.closed > 0  # a collapse turned known-free cells blocked
