"""BeliefMap.integrate remembers the scans it applied (by object) and skips re-applying one
while nothing changed since: the belief must come out exactly as without that memory."""

from __future__ import annotations

import dataclasses

import numpy as np

from swarmctl.planning.belief import BLOCKED, FREE, BeliefMap
from swarmctl.wire.sensor import Observation, Scan
from swarmctl.world import Collapse, World, generate

from .conftest import SENSOR


def _state(belief: BeliefMap) -> tuple:
    return (
        bytes(belief.cells),
        belief.version,
        belief.free_count,
        frozenset(belief.frontier.cells),
        frozenset(belief.blacklist),
    )


def test_reused_observations_give_the_belief_of_fresh_equal_ones_also_when_cells_collapse():
    blocked = generate("maze", 4, rows=24, cols=24)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(7)
    fallen = tuple((int(r), int(c)) for r, c in free[rng.choice(len(free), 30, replace=False)])
    world = World(blocked, [], [Collapse(fallen, at_s=50.0)])
    cells = [(int(r), int(c)) for r, c in free[rng.choice(len(free), 40, replace=False)]]
    cached, fresh = BeliefMap(world.shape, SENSOR), BeliefMap(world.shape, SENSOR)
    repeats = 0
    for k in range(600):  # cells seen again and again, before and after the collapse
        cell = cells[int(rng.integers(len(cells)))]
        obs = world.observe(cell, 0.0 if k < 300 else 60.0, SENSOR)  # the same cached object
        copy = dataclasses.replace(obs)  # equal, never the same object
        assert copy is not obs
        changed = cached.integrate(obs)
        assert changed == fresh.integrate(copy)
        repeats += not changed
        cached.blacklist_unobservable(cell)
        fresh.blacklist_unobservable(cell)
        assert _state(cached) == _state(fresh)
    assert repeats > 300  # the skipped path was taken


def test_an_observation_applied_again_after_a_newer_one_wins_again():
    world = World(np.zeros((5, 5), dtype=bool), [])
    seen = world.observe((2, 2), 0.0, SENSOR)
    belief = BeliefMap(world.shape, SENSOR)
    assert belief.integrate(seen)
    assert belief.integrate(seen) == []  # nothing new: nothing changes
    version = belief.version
    walled = np.zeros((5, 5), dtype=bool)
    walled[2, 2] = True
    wall = World(walled, []).observe((2, 1), 0.0, SENSOR)
    belief.integrate(wall)  # a later scan shows (2, 2) as a wall
    assert belief.version == version + 1
    assert belief.cells[2 * 5 + 2] == BLOCKED
    assert belief.integrate(seen)  # the older scan again: its cells are back
    assert belief.cells[2 * 5 + 2] == FREE


def test_a_scan_showing_a_cell_both_free_and_blocked_is_applied_every_time():
    # one ray reports a wall in the cell the other rays pass freely (a real lidar can)
    distances = [SENSOR.max_distance_cm() + 1] * SENSOR.sectors
    distances[0] = 150
    odd = Observation(cell=(2, 2), scan=Scan(tuple(distances), SENSOR.max_distance_cm()))
    belief = BeliefMap((5, 5), SENSOR)
    first = belief.integrate(odd)
    version = belief.version
    assert belief.integrate(odd) and belief.version == version + 1
    assert belief.integrate(odd) and belief.version == version + 2
    assert first


def test_perceive_gives_the_belief_of_integrate_and_blacklist_one_by_one():
    blocked = generate("maze", 5, rows=24, cols=24)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(11)
    fallen = tuple((int(r), int(c)) for r, c in free[rng.choice(len(free), 30, replace=False)])
    world = World(blocked, [], [Collapse(fallen, at_s=50.0)])
    cells = [(int(r), int(c)) for r, c in free[rng.choice(len(free), 30, replace=False)]]
    batched, single = BeliefMap(world.shape, SENSOR), BeliefMap(world.shape, SENSOR)
    for k in range(300):  # joint steps of four UAVs, cells seen again and again
        here = [cells[int(i)] for i in rng.integers(len(cells), size=4)]
        seen = [world.observe(c, 0.0 if k < 150 else 60.0, SENSOR) for c in here]
        batched.perceive(seen, here)
        for obs, cell in zip(seen, here, strict=True):
            single.integrate(obs)
            single.blacklist_unobservable(cell)
        assert _state(batched) == _state(single)


def _collapsing_maze_walk(seed: int):
    """A belief fed the scans of random cells of a 24x24 maze whose cells collapse at 50 s
    (known-free cells turn blocked): yields after every integration."""
    blocked = generate("maze", seed, rows=24, cols=24)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(seed)
    fallen = tuple((int(r), int(c)) for r, c in free[rng.choice(len(free), 30, replace=False)])
    world = World(blocked, [], [Collapse(fallen, at_s=50.0)])
    belief = BeliefMap(world.shape, SENSOR)
    for k in range(300):
        r, c = free[int(rng.integers(len(free)))]
        belief.integrate(world.observe((int(r), int(c)), 0.0 if k < 150 else 60.0, SENSOR))
        yield belief, rng


def test_information_gains_from_the_cached_frame_equal_a_count_on_the_current_map():
    from swarmctl.planning.scoring import information_gains

    for belief, rng in _collapsing_maze_walk(5):
        rows, cols = belief.shape
        cells = rng.choice(rows * cols, 12, replace=False).tolist()
        covered = rng.choice(rows * cols, 2, replace=False).tolist()
        for radius in (1, 2):
            unknown = belief.state == 0
            hidden = np.zeros_like(unknown)
            for t in covered:
                tr, tc = divmod(t, cols)
                hidden[
                    max(0, tr - radius) : tr + radius + 1, max(0, tc - radius) : tc + radius + 1
                ] = True
            counts = []
            for i in cells:
                r, c = divmod(i, cols)
                window = (
                    slice(max(0, r - radius), r + radius + 1),
                    slice(max(0, c - radius), c + radius + 1),
                )
                counts.append(int((unknown[window] & ~hidden[window]).sum()))
            assert information_gains(belief, cells, radius, covered).tolist() == counts
            plain = [
                int(
                    unknown[
                        max(0, i // cols - radius) : i // cols + radius + 1,
                        max(0, i % cols - radius) : i % cols + radius + 1,
                    ].sum()
                )
                for i in cells
            ]
            assert information_gains(belief, cells, radius).tolist() == plain


def test_path_searches_after_integrations_equal_searches_on_a_fresh_copy_of_the_map():
    """The belief tells its path finder only the cells that turned known-free or stopped being
    so (an unknown cell seen blocked moves no path): its searches stay those of a fresh one."""
    from swarmctl.planning.paths import PathFinder

    for belief, rng in _collapsing_maze_walk(6):
        free = np.flatnonzero(np.frombuffer(belief.cells, dtype=np.uint8) == FREE)
        fresh = PathFinder(belief.graph, bytearray(belief.cells), FREE)
        sources = [int(x) for x in rng.choice(free, 2, replace=False)]
        goals = frozenset(belief.frontier.cells)
        for k in (1, 0):
            ours, ref = belief.paths.search(sources, goals, k), fresh.search(sources, goals, k)
            assert ours.goals == ref.goals
            assert [ours.path_to(g[2]) for g in ours.goals] == [
                ref.path_to(g[2]) for g in ref.goals
            ]
