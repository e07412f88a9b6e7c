"""Victims drawn per run: a placement the planners cannot be tuned to (issue 14).

A fixed victim far down one branch measures which branch a planner explores last; a placement
drawn from the run's seed, uniformly over the cells a victim could be in, measures search. The
cells are the reachable free cells no hazard ever blocks (so every victim can be found) outside
what any start's sensor already shows (a victim seen before the first move is no search).
The draw has its own stream, ``[seed, VICTIM_STREAM]``, apart from the planners' ``[seed,
agent]`` streams, so drawing victims changes no planner's random choices.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarmctl.wire.grid import Cell
from swarmctl.wire.sensor import SensorModel, visible_free_cells
from swarmctl.world.truth import World

#: second word of the victim draw's seed: "vict" in ASCII
VICTIM_STREAM = 0x76696374


def victim_candidates(world: World, starts: Sequence[Cell], sensor: SensorModel) -> np.ndarray:
    """``(k, 2)`` cells a drawn victim may occupy, in row-major order."""
    allowed = world.observable_cells(list(starts), sensor).copy()
    blocked = world.blocked_at(0.0)
    for start in starts:
        seen = visible_free_cells(blocked, start, sensor)
        allowed[seen[:, 0], seen[:, 1]] = False
        allowed[start] = False
    return np.argwhere(allowed)


def draw_victims(
    world: World, starts: Sequence[Cell], sensor: SensorModel, count: int, seed: int
) -> tuple[Cell, ...]:
    """``count`` distinct victim cells drawn uniformly from :func:`victim_candidates`, sorted.

    Raises:
        ValueError: fewer candidate cells than ``count``.
    """
    cells = victim_candidates(world, starts, sensor)
    if len(cells) < count:
        raise ValueError(
            f"only {len(cells)} reachable free cells lie outside the starts' sensing reach, "
            f"cannot draw {count} victims"
        )
    rng = np.random.default_rng([int(seed), VICTIM_STREAM])
    picked = cells[np.sort(rng.choice(len(cells), size=count, replace=False))]
    return tuple((int(r), int(c)) for r, c in picked)
