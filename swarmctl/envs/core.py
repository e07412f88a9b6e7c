"""The environments' simulation: the bench's MissionEngine on the world's truth, stepped by
actions that come from outside (a learner, a random agent, a wrapped planner).

Nothing here re-implements the mission: the engine makes the actions admissible and reserved
and scores them with Eq. 20, and ``swarmctl.bench.simulate`` executes them on the truth exactly as
``swarmctl bench`` does (hazard failures before each decision, moves into a cell blocked at
that time not executed). The only new piece is :class:`ActionPlanner`, a planner whose
proposals are the actions handed to :meth:`RescueSim.step` and which collects the rewards the
engine gives it. This module needs neither PettingZoo nor Gymnasium.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np

from swarmctl.bench.simulate import engine_config, execute_moves, fail_in_hazards
from swarmctl.mission import Mission, load_mission
from swarmctl.planning.belief import BLOCKED, FREE
from swarmctl.planning.engine import MissionEngine
from swarmctl.planning.planner import Planner
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import ACTIONS, N_ACTIONS, Cell

#: ``done_reason`` values of the engine that end the episode as a termination; any other
#: (``max_steps``) is a truncation.
TERMINAL_REASONS = ("victims", "explored", "fleet_lost")
DEFAULT_PATCH_RADIUS = 2


def default_mission_path() -> Path:
    """The bundled quickstart mission: a small twin-bore tunnel, two UAVs, two victims."""
    from swarmctl.bench.runs import suite_dir

    return suite_dir() / "quickstart.yaml"


def as_mission(world: Mission | str | Path | Mapping[str, object] | None) -> Mission:
    """A mission from what an environment was given: a :class:`Mission`, a mission file, a
    Moving AI ``.map`` file or ``generate`` parameters (``{"kind": "tunnel", "seed": 3}``; these
    two with :func:`~swarmctl.envs.worlds.world_mission`'s defaults), None for the quickstart."""
    from swarmctl.envs.worlds import world_mission

    if world is None:
        return load_mission(default_mission_path())
    if isinstance(world, Mission):
        return world
    if isinstance(world, Mapping):
        return world_mission(world)
    if Path(world).suffix == ".map":
        return world_mission(world)
    return load_mission(world)


class ActionPlanner(Planner):
    """A planner that proposes the actions it was given and keeps the rewards it is handed.

    ``follower`` (a real planner) is told everything a planner driven by the engine is told
    (reset, learn, remove), so it can act in the environment exactly as it acts in bench.
    """

    name = "external"

    def __init__(self) -> None:
        self.actions: Mapping[str, int] = {}
        self.rewards: dict[str, float] = {}
        self.follower: Planner | None = None

    def reset(self, shape: tuple[int, int], agents: tuple[str, ...], n_victims: int) -> None:
        self.rewards = {}
        if self.follower is not None:
            self.follower.reset(shape, agents, n_victims)

    def propose(self, view: PlannerView) -> dict[str, int]:
        return dict(self.actions)

    def learn(
        self, view: PlannerView, rewards: Mapping[str, float], terminal: frozenset[str]
    ) -> None:
        gained = self.rewards
        for agent, r in rewards.items():
            gained[agent] = gained.get(agent, 0.0) + r
        if self.follower is not None:
            self.follower.learn(view, rewards, terminal)

    def remove(self, agent: str) -> None:
        if self.follower is not None:
            self.follower.remove(agent)

    def target_of(self, agent: str) -> Cell | None:
        return None if self.follower is None else self.follower.target_of(agent)

    def route_of(self, agent: str) -> tuple[int, list[int]] | None:
        return None if self.follower is None else self.follower.route_of(agent)


class StepOutcome(NamedTuple):
    """What one joint step did to the agents that were live before it (a named tuple:
    immutable and cheap to build at every step).

    ``rewards`` sums what the engine handed out in the step: the Eq. 20 value of the move and,
    for a UAV a hazard then covers, the ``-r_d`` of its failure. ``left`` maps the agents that
    failed in the step to the reason (``battery depleted``, ``hazard``).
    """

    rewards: dict[str, float]
    left: dict[str, str]
    done: bool
    truncated: bool


#: action -> (d_row, d_col) of its target and of the two side cells a diagonal may not cut
#: (both the target again for a straight move)
_MASK_CELLS = tuple(
    ((dr, dc), (dr, 0 if dr and dc else dc), (0 if dr and dc else dr, dc)) for dr, dc in ACTIONS
)
#: base-3 weight of each action's cell in the code of a 3x3 belief neighbourhood
_POW3 = 3 ** np.arange(N_ACTIONS, dtype=np.int64)


def _admissible_by_code() -> np.ndarray:
    """``(3**9, 9)`` bool: for every 3x3 belief neighbourhood (its code: digit k is the state
    of action k's cell) the actions the belief admits. A table, because one lookup per agent
    is cheaper than checking 27 cells per step."""
    digits = np.arange(3**N_ACTIONS)[:, None] // _POW3 % 3
    cells = [[ACTIONS.index(c) for c in cells] for cells in _MASK_CELLS]  # (9, 3)
    return (digits == FREE)[:, cells].all(axis=2)


#: int8 as the masks handed out, so a lookup is the mask itself
_ADMISSIBLE = _admissible_by_code().view(np.int8)
#: the mask of an agent no longer live
_STAY_ONLY = np.eye(1, N_ACTIONS, dtype=np.int8)[0]


class RescueSim:
    """One mission, resettable, stepped with one action per live UAV.

    Args:
        mission: see :func:`as_mission` (default: the bundled quickstart).
        stop_when: the engine's end condition, ``explored`` (bench's default: every victim
            found and nothing reachable left unknown) or ``victims``.
        patch_radius: half-width of the local belief patch in each observation.
    """

    def __init__(
        self,
        mission: Mission | str | Path | Mapping[str, object] | None = None,
        stop_when: str = "explored",
        patch_radius: int = DEFAULT_PATCH_RADIUS,
    ) -> None:
        if patch_radius < 1:
            raise ValueError(f"patch_radius must be at least 1, got {patch_radius}")
        self.mission = as_mission(mission)
        self.stop_when = stop_when
        self.config = engine_config(self.mission, stop_when)
        self.agents_all: tuple[str, ...] = self.config.agents
        self.patch_radius = int(patch_radius)
        self.planner = ActionPlanner()
        self.engine: MissionEngine | None = None
        rows, cols = self.config.shape
        r = self.patch_radius
        self._padded = np.full((rows + 2 * r, cols + 2 * r), BLOCKED, dtype=np.uint8)
        self._width = cols + 2 * r
        side = 2 * r + 1
        flat_padded = self._padded.reshape(-1)
        #: window k is the (side, side) patch whose first cell is padded flat cell k: a view of
        #: the padded map, so one fancy index gathers every agent's patch
        self._windows = np.lib.stride_tricks.as_strided(
            flat_padded,
            shape=(flat_padded.size - (side - 1) * (self._width + 1), side, side),
            strides=(1, self._width, 1),
            writeable=False,
        )
        #: the code of an agent's 3x3 neighbourhood (see _admissible_by_code) is this weighted
        #: sum of its flattened patch
        self._code_weights = np.zeros(side * side, dtype=np.int64)
        self._code_weights[[(r + dr) * side + r + dc for dr, dc in ACTIONS]] = _POW3
        #: flat offset in the padded map -> action leading there (positions are distinct)
        self._action_of_offset = {dr * self._width + dc: k for k, (dr, dc) in enumerate(ACTIONS)}
        self._index = {a: i for i, a in enumerate(self.agents_all)}
        self._has_hazards = bool(self.mission.world.hazards.hazards)
        self._step_s = self.mission.step_duration_s
        self._cells: list[Cell] = []  # every agent's cell, fleet order
        self._positions: np.ndarray | None = None
        self._corners: list[int] = []  # first cell of every agent's patch in the padded map
        self._live_agents: tuple[str, ...] = ()  # engine.live at the last _sync
        self._live: np.ndarray | None = None  # live_mask(), built when asked
        #: (agent index, patch corner) of the live agents
        self._live_corners: list[tuple[int, int]] = []
        self._gone: list[int] = []  # fleet indices of the agents that left
        self._padded_version = -1

    # ----------------------------------------------------------------- dynamics
    @property
    def n_victims(self) -> int:
        return self.config.n_victims

    @property
    def live(self) -> tuple[str, ...]:
        """Agents still in the mission (empty once it is over)."""
        engine = self._require()
        return () if engine.done else engine.live

    def reset(self, follower: Planner | None = None) -> None:
        """Start the mission again from its start cells; ``follower`` is a planner that is to
        act in it (see :class:`ActionPlanner`)."""
        self.planner = ActionPlanner()
        self.planner.follower = follower
        world, sensor = self.mission.world, self.mission.sensor
        engine = MissionEngine(self.config, self.planner)
        engine.start({a: world.observe(self.config.starts[a], 0.0, sensor) for a in engine.live})
        if not engine.done:  # as bench: the hazards are checked before each decision
            fail_in_hazards(engine, world, 0.0)
        self.engine = engine
        self.planner.rewards = {}
        self._padded_version = -1
        self._sync()

    def step(self, actions: Mapping[str, int]) -> StepOutcome:
        """One joint step; agents without an action hold (action 0)."""
        engine = self._require()
        if engine.done:
            return StepOutcome({}, {}, True, engine.done_reason not in TERMINAL_REASONS)
        before = engine.live
        self.planner.actions = actions
        self.planner.rewards = {}
        world, sensor = self.mission.world, self.mission.sensor
        t_s = engine.step * self._step_s
        moves = engine.decide()
        engine.advance(execute_moves(engine, world, sensor, moves, t_s))
        # without hazards no cell a UAV can reach is ever blocked: the check would find nothing
        if self._has_hazards and not engine.done:
            fail_in_hazards(engine, world, engine.step * self._step_s)
        gained, failed = self.planner.rewards, engine.failed
        rewards = {a: gained.get(a, 0.0) for a in before}
        left = {a: failed[a] for a in before if a in failed} if failed else {}
        self._sync()
        done = engine.done
        return StepOutcome(rewards, left, done, done and engine.done_reason not in TERMINAL_REASONS)

    def _require(self) -> MissionEngine:
        if self.engine is None:
            raise RuntimeError("reset() the environment first")
        return self.engine

    def _sync(self) -> None:
        """This step's cells, patch corners and live agents (the position and live arrays are
        built anew when asked, so arrays handed out before stay as they were) and the padded
        belief when it changed."""
        engine = self._require()
        positions, live = engine.positions, engine.live
        width = self._width
        self._cells = cells = [positions[a] for a in self.agents_all]
        # (row, col) in the map is (row + r, col + r) in the padded map, whose patch starts at
        # (row, col)
        self._corners = corners = [row * width + col for row, col in cells]
        self._positions = None
        self._live_agents = live
        self._live = None
        if len(live) == len(self.agents_all):
            self._live_corners = list(enumerate(corners))
            self._gone = []
        else:
            agents = self.agents_all
            self._live_corners = [(i, f) for i, f in enumerate(corners) if agents[i] in live]
            self._gone = [i for i, a in enumerate(agents) if a not in live]
        if engine.belief.version != self._padded_version:
            rows, cols = self.config.shape
            r = self.patch_radius
            self._padded[r : r + rows, r : r + cols] = engine.belief.state
            self._padded_version = engine.belief.version

    # ----------------------------------------------------------------- observations
    def patches(self) -> np.ndarray:
        """``(agents, 2r+1, 2r+1)`` belief around every agent (row 0 = south), outside the map
        ``BLOCKED``: 0 unknown, 1 free, 2 blocked (``planning.frontier``)."""
        return self._windows[self._corners]

    def positions(self) -> np.ndarray:
        """``(agents, 2)`` cells of every possible agent (its last cell once it left); a new
        array after every step."""
        if self._positions is None:
            self._positions = np.array(self._cells, dtype=np.int64)
        return self._positions

    def cells(self) -> list[Cell]:
        """Every possible agent's cell in fleet order (as :meth:`positions`, as tuples)."""
        return self._cells

    def live_mask(self) -> np.ndarray:
        """``(agents,)`` still in the mission; a new array after every step."""
        if self._live is None:
            live = self._live_agents
            self._live = np.array([a in live for a in self.agents_all], dtype=bool)
        return self._live

    def gone(self) -> list[int]:
        """Fleet indices of the agents no longer in the mission (empty while all fly)."""
        return self._gone

    def found_victims(self) -> int:
        return len(self._require().found_victims)

    def action_masks(self, patches: np.ndarray | None = None) -> np.ndarray:
        """``(agents, 9)`` int8: 1 where the action is admissible on the belief (known free, no
        cut corner) and its cell is not held by another live agent: the learner's admissible
        set. Stay is always 1; agents no longer live get only stay. ``patches`` (this step's
        :meth:`patches`) spares gathering the belief again: the mask's cells lie inside them."""
        if patches is None:
            patches = self.patches()
        n = len(self.agents_all)
        mask = _ADMISSIBLE[patches.reshape(n, -1).dot(self._code_weights)]
        live = self._live_corners
        action_of = self._action_of_offset
        for x, (i, fa) in enumerate(live):  # each pair once: a neighbour holds a cell
            for j, fb in live[x + 1 :]:
                k = action_of.get(fb - fa)
                if k is not None:
                    mask[i, k] = 0
                    mask[j, action_of[fa - fb]] = 0
        for i in self._gone:
            mask[i] = _STAY_ONLY
        return mask


def check_actions(actions: Mapping[str, object], live: Collection[str]) -> dict[str, int]:
    """Actions as ints in ``0..8`` for live agents; anything else is a ValueError naming it."""
    out: dict[str, int] = {}
    for agent, action in actions.items():
        if agent not in live:
            continue
        if type(action) is int and 0 <= action < N_ACTIONS:  # the common case, checked fast
            out[agent] = action
            continue
        try:
            value = int(action)  # type: ignore[call-overload]
        except (TypeError, ValueError):
            raise ValueError(f"action of {agent}: expected an integer, got {action!r}") from None
        if not 0 <= value < N_ACTIONS or value != action:
            raise ValueError(f"action of {agent}: must be an integer in 0..8, got {action!r}")
        out[agent] = value
    return out
