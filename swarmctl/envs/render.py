"""Pictures of a running environment: an RGB array and a text map, north up.

Both show the fleet's belief (what the UAVs know), the true victims (found or not) and the
UAVs; the truth's walls the UAVs have not seen yet stay unknown.
"""

from __future__ import annotations

import numpy as np

from swarmctl.envs.core import RescueSim

CELL_PX = 8
#: belief state (unknown, free, blocked) -> RGB
_BELIEF_RGB = np.array([[60, 60, 60], [230, 230, 220], [20, 20, 30]], dtype=np.uint8)
_AGENT_RGB = np.array([40, 110, 230], dtype=np.uint8)
_VICTIM_RGB = np.array([220, 40, 40], dtype=np.uint8)
_FOUND_RGB = np.array([40, 170, 60], dtype=np.uint8)


def rgb_array(sim: RescueSim, cell_px: int = CELL_PX) -> np.ndarray:
    """``(rows * cell_px, cols * cell_px, 3)`` uint8 image, north (the last row) up."""
    engine = sim._require()
    image = _BELIEF_RGB[engine.belief.state].copy()
    for v in sim.mission.world.victims:
        image[v] = _FOUND_RGB if v in engine.found_victims else _VICTIM_RGB
    for a in engine.live:
        image[engine.positions[a]] = _AGENT_RGB
    image = np.repeat(np.repeat(image, cell_px, axis=0), cell_px, axis=1)
    return np.ascontiguousarray(image[::-1])


def ansi(sim: RescueSim) -> str:
    """The belief as text, north up: ``?`` unknown, ``.`` free, ``#`` blocked, ``V`` a victim
    not found yet, ``v`` a found one, ``1``-``9`` the UAVs in fleet order; then one status line."""
    engine = sim._require()
    grid = [list(row) for row in engine.belief.to_rows()]
    for v in sim.mission.world.victims:
        grid[v[0]][v[1]] = "v" if v in engine.found_victims else "V"
    for i, a in enumerate(sim.agents_all):
        if a in engine.live:
            r, c = engine.positions[a]
            grid[r][c] = str(i + 1) if i < 9 else "U"
    lines = ["".join(row) for row in reversed(grid)]
    status = (
        f"step {engine.step}  victims {len(engine.found_victims)}/{sim.n_victims}  "
        f"live {len(engine.live)}/{len(sim.agents_all)}"
    )
    return "\n".join(lines + [status]) + "\n"
