"""MissionEngine: the one decision loop that bench and fly both drive (docs/architecture.md).

Pure: the engine holds the shared belief, positions, found victims and counters, asks the
planner for actions, makes them admissible and reserved, and scores each joint step with Eq. 20.
The driver executes the moves (bench on the truth, fly with setpoints) and hands back what each
UAV perceived where it actually is.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from swarmctl.planning.belief import FREE, BeliefMap
from swarmctl.planning.planner import Planner
from swarmctl.planning.reservations import resolve
from swarmctl.planning.reward import RewardParams, step_reward
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import ACTIONS, STAY, Cell
from swarmctl.wire.sensor import Observation, SensorModel

STOP_WHEN = ("explored", "victims")


@dataclass(frozen=True)
class EngineConfig:
    """One mission as the planner sees it.

    Attributes:
        shape: grid ``(rows, cols)``.
        agents: agent ids in fleet order (reservation priority).
        starts: start cell of every agent.
        sensor: the range sensor model (inverse model of the belief).
        n_victims: victims to find (the mission knows how many it looks for).
        max_steps: joint-step limit.
        stop_when: ``explored`` = every victim found and no reachable frontier left (or no
            reachable frontier at all); ``victims`` = every victim found (or no frontier left).
        reward: Eq. 20 constants.
        battery_steps: moves an agent may make before its battery is depleted (None = no
            limit); the engine then fails it with ``-r_d``.
    """

    shape: tuple[int, int]
    agents: tuple[str, ...]
    starts: Mapping[str, Cell]
    sensor: SensorModel
    n_victims: int
    max_steps: int
    stop_when: str = "explored"
    reward: RewardParams = field(default_factory=RewardParams)
    battery_steps: int | None = None

    def __post_init__(self) -> None:
        if self.stop_when not in STOP_WHEN:
            raise ValueError(f"stop_when must be one of {STOP_WHEN}, got {self.stop_when!r}")
        if len(set(self.agents)) != len(self.agents) or not self.agents:
            raise ValueError("agents must be distinct and non-empty")
        missing = [a for a in self.agents if a not in self.starts]
        if missing:
            raise ValueError(f"no start cell for {missing}")
        if len({tuple(self.starts[a]) for a in self.agents}) != len(self.agents):
            raise ValueError("two agents share a start cell")


class StepReport(NamedTuple):
    """What one joint step did: cells reached, victims found, rewards, collisions (a named
    tuple: immutable, and built at every joint step)."""

    step: int
    positions: dict[str, Cell]
    new_victims: dict[Cell, str]
    rewards: dict[str, float]
    wall_collisions: tuple[str, ...]
    failed: tuple[str, ...]


#: one decision: (joint step, agent, from cell, to cell)
Decision = tuple[int, str, Cell, Cell]


class MissionEngine:
    """Shared belief + planner + reservations + Eq. 20 for one mission."""

    def __init__(self, config: EngineConfig, planner: Planner) -> None:
        self.config = config
        self.planner = planner
        self.belief = BeliefMap(config.shape, config.sensor)
        self.positions: dict[str, Cell] = {a: tuple(config.starts[a]) for a in config.agents}
        self.live: tuple[str, ...] = tuple(config.agents)
        self.lost: set[str] = set()
        self.failed: dict[str, str] = {}
        self.step = 0
        self.done = False
        self.done_reason = ""
        self.found_victims: dict[Cell, tuple[str, int]] = {}
        self._trace: list[Decision] = []
        self.collisions = 0
        self.revisits = 0
        self.collisions_by_agent: dict[str, int] = {a: 0 for a in config.agents}
        self.revisits_by_agent: dict[str, int] = {a: 0 for a in config.agents}
        self.moves_by_agent: dict[str, int] = {a: 0 for a in config.agents}
        self._visited: set[Cell] = set()
        self._pending: dict[str, tuple[Cell, Cell]] = {}
        self._refused: frozenset[str] = frozenset()
        self._collided: frozenset[str] = frozenset()
        self._started = False
        self._reachable_key: tuple[int, int, tuple[str, ...]] | None = None
        #: (belief.closed, live agents, frontier cell) of the last search that found one
        self._frontier_proof: tuple[int, tuple[str, ...], int] | None = None
        #: Eq. 20 of a step that found no victim, indexed by failed * 4 + refused * 2 + revisit:
        #: step_reward's own answers, asked once, so scoring a step is mostly table lookups
        self._plain_rewards = tuple(
            step_reward(
                config.reward,
                failed=bool(k & 4),
                new_victims=0,
                refused=bool(k & 2),
                revisit=bool(k & 1),
            )
            for k in range(8)
        )

    # ----------------------------------------------------------------- views
    @property
    def explored_cells(self) -> int:
        """Known-free cells of the belief."""
        return self.belief.free_count

    def frontier_cells(self) -> np.ndarray:
        return self.belief.frontier_cells()

    def target_of(self, agent: str) -> Cell | None:
        return self.planner.target_of(agent)

    @property
    def decisions_made(self) -> int:
        """Decisions so far (one per live agent per joint step): an index for
        :meth:`decisions_since`."""
        return len(self._trace)

    def decisions_since(self, index: int) -> list[Decision]:
        """The decisions made after the first ``index`` ones, oldest first (a copy)."""
        return self._trace[index:]

    @property
    def trace(self) -> tuple[Decision, ...]:
        """Every decision of the mission, oldest first."""
        return tuple(self._trace)

    def view(self) -> PlannerView:
        live, positions = self.live, self.positions
        # every agent live (the usual case): the same keys in the same order, copied whole
        here = dict(positions) if len(live) == len(positions) else {a: positions[a] for a in live}
        # positional: built twice per joint step, and keywords double the cost
        return PlannerView(
            self.belief,
            live,
            here,
            self.found_victims,
            self.config.n_victims,
            self.step,
            self._refused,
            self._collided,
        )

    # ----------------------------------------------------------------- loop
    def start(self, observations: Mapping[str, Observation]) -> None:
        """Integrate the first perception at the start cells and reset the planner."""
        if self._started:
            raise RuntimeError("engine already started")
        self._started = True
        self.planner.reset(self.config.shape, self.config.agents, self.config.n_victims)
        live = list(self.live)
        self._visited.update(self.positions[a] for a in live)
        self._observe(live, [observations[a] for a in live])
        self._check_done()

    def decide(self) -> dict[str, Cell]:
        """Next cell of every live agent: admissible on the belief and reserved."""
        if not self._started:
            raise RuntimeError("start() first")
        if self.done or not self.live:
            return {}
        actions = self.planner.propose(self.view())
        live, positions = self.live, self.positions
        allowed = self.belief.move_allowed
        proposed: dict[str, Cell] = {}
        for a in live:
            here = positions[a]
            action = int(actions.get(a, STAY))
            if action == STAY:  # staying needs no check: the agent keeps its cell either way
                proposed[a] = here
                continue
            dr, dc = ACTIONS[action]  # grid.apply_action, without the call
            nxt = (here[0] + dr, here[1] + dc)
            proposed[a] = nxt if allowed(here, nxt) else here
        end, refused = resolve(live, positions, proposed)
        self._refused = frozenset(refused)
        for a in refused:
            self.collisions += 1
            self.collisions_by_agent[a] += 1
        pending = self._pending = {}
        record = self._trace.append
        step = self.step
        for a in live:
            here, to = positions[a], end[a]
            pending[a] = (here, to)
            record((step, a, here, to))
        return end

    def advance(self, observations: Mapping[str, Observation]) -> StepReport:
        """Integrate the perception at the cells reached, score the step, learn, check done.

        One joint step in named parts, each over the agents in fleet order: :meth:`_move`
        (where each one is now, and which moves the truth did not execute), :meth:`_observe`
        (belief and victims), :meth:`_drain_battery` and :meth:`_score` (Eq. 20); then the
        planner learns from the rewards.
        """
        if not self._pending:
            raise RuntimeError("decide() before advance()")
        pending, self._pending = self._pending, {}
        agents = [a for a in self.live if a in pending]
        try:
            perceived = [observations[a] for a in agents]
        except KeyError:
            missing = [a for a in agents if a not in observations]
            raise ValueError(
                f"advance() needs an observation of every live agent, missing {missing}"
            ) from None
        self.step += 1
        walls, revisits = self._move(agents, pending, perceived)
        found = self._observe(agents, perceived)
        depleted = self._drain_battery(agents)
        rewards = self._score(agents, walls, revisits, found, depleted)
        self.planner.learn(self.view(), rewards, frozenset(depleted))
        self._check_done()
        new_victims = {v: a for a, cells in zip(agents, found, strict=True) for v in cells}
        return StepReport(
            self.step, dict(self.positions), new_victims, rewards, tuple(walls), tuple(depleted)
        )

    def _move(
        self,
        agents: list[str],
        pending: Mapping[str, tuple[Cell, Cell]],
        perceived: list[Observation],
    ) -> tuple[list[str], list[str]]:
        """Every agent is where its perception says; a move into a visited cell is a revisit.
        Returns the agents whose move the truth did not execute (an unseen wall: counted as
        collisions and handed to the planner as ``collided`` at the next decision) and the
        agents that revisited."""
        positions, visited = self.positions, self._visited
        moves, revisits_of = self.moves_by_agent, self.revisits_by_agent
        walls: list[str] = []
        revisits: list[str] = []
        for a, obs in zip(agents, perceived, strict=True):
            before, intended = pending[a]
            reached = obs.cell  # plain ints (Observation makes them so)
            if reached != before:
                moves[a] += 1
                if reached != intended:  # not the granted move (fly: a drift): see below
                    self._frontier_proof = None
                if reached in visited:
                    revisits_of[a] += 1
                    revisits.append(a)
                else:
                    visited.add(reached)
            if intended != before and reached != intended:
                walls.append(a)
                self.collisions_by_agent[a] += 1
            positions[a] = reached
        self.revisits += len(revisits)
        self.collisions += len(walls)
        self._collided = frozenset(walls)
        return walls, revisits

    def _drain_battery(self, agents: list[str]) -> list[str]:
        """Agents whose battery ran out with this move: they fail and leave."""
        limit = self.config.battery_steps
        if limit is None:
            return []
        depleted = [a for a in agents if self.moves_by_agent[a] >= limit]
        for a in depleted:
            self._leave(a)
            self.failed[a] = "battery depleted"
        return depleted

    def _score(
        self,
        agents: list[str],
        walls: list[str],
        revisits: list[str],
        found: list[list[Cell]],
        depleted: list[str],
    ) -> dict[str, float]:
        """Eq. 20 for every agent that moved this step."""
        params, refused, plain = self.config.reward, self._refused, self._plain_rewards
        rewards: dict[str, float] = {}
        for a, cells in zip(agents, found, strict=True):
            failed, held, revisit = a in depleted, a in refused or a in walls, a in revisits
            if cells:
                rewards[a] = step_reward(
                    params, failed=failed, new_victims=len(cells), refused=held, revisit=revisit
                )
            else:
                rewards[a] = plain[failed * 4 + held * 2 + revisit]
        return rewards

    # ----------------------------------------------------------------- faults
    def fail(self, agent: str, reason: str) -> None:
        """The agent failed (fly: battery, vehicle fault): ``-r_d`` learning update, leaves."""
        if agent not in self.live:
            return
        self._leave(agent)
        self.failed[agent] = reason
        self.planner.learn(self.view(), {agent: -self.config.reward.failure}, frozenset([agent]))
        self._check_done()

    def lose(self, agent: str) -> None:
        """Link lost: out of decisions, its cell and target released (it may rejoin)."""
        if agent not in self.live:
            return
        self._leave(agent)
        self.lost.add(agent)
        self._check_done()

    def rejoin(self, agent: str, observation: Observation) -> None:
        """A lost agent is back at ``observation.cell``: it perceives and decides again."""
        if agent not in self.lost:
            raise ValueError(f"{agent} is not lost")
        cell = observation.cell
        if any(self.positions[b] == cell for b in self.live):
            raise ValueError(f"{agent} rejoins on the cell of another agent: {cell}")
        self.lost.discard(agent)
        self._frontier_proof = None  # it comes back elsewhere: its old cells may be cut off
        self.live = tuple(a for a in self.config.agents if a in self.live or a == agent)
        self.positions[agent] = cell
        self._visited.add(cell)
        self._observe([agent], [observation])
        if self.done and self.done_reason == "fleet_lost":
            self.done, self.done_reason = False, ""
        self._check_done()

    # ----------------------------------------------------------------- internals
    def _leave(self, agent: str) -> None:
        self.live = tuple(a for a in self.live if a != agent)
        self._pending.pop(agent, None)
        self.planner.remove(agent)

    def _observe(self, agents: list[str], perceived: list[Observation]) -> list[list[Cell]]:
        """Integrate each agent's perception into the shared belief, in fleet order; per agent
        the victims it found first (credited to it at this step, so a victim two UAVs see
        counts once). One call for the fleet, not one per agent: joint steps are the
        environments' hot loop."""
        positions, known = self.positions, self.found_victims
        self.belief.perceive(perceived, [positions[a] for a in agents])
        found: list[list[Cell]] = []
        for agent, obs in zip(agents, perceived, strict=True):
            new: list[Cell] = []
            for v in obs.victims:
                if v not in known:
                    known[v] = (agent, self.step)
                    new.append(v)
            found.append(new)
        return found

    def has_reachable_frontier(self) -> bool:
        """Some live agent can still reach a non-blacklisted frontier.

        A True answer holds while the belief, the blacklist (which only grows) and the live
        agents stay the same: agents only move between known-free neighbours, and such a move
        can be undone, so the cells they can reach do not change. Remembering it spares the
        search in the steps that see nothing new (the environments' random agents, mostly).

        The last search's answer also outlives belief changes that turn no known-free cell
        blocked (``belief.closed`` unchanged), for the same live agents, if they all stood on
        known-free cells: the known-free cells then only grew and every move since can be
        undone, so the cell the search reached the frontier from is still reachable, and while
        the frontier cell it found is still one and not blacklisted, a new search would find
        a goal too. (A UAV that ends a step on a cell it was not granted drops that answer.)
        """
        belief = self.belief
        key = (belief.version, len(belief.blacklist), self.live)
        if key == self._reachable_key:
            return True
        proof = self._frontier_proof
        if (
            proof is not None
            and proof[0] == belief.closed
            and proof[1] == self.live
            and proof[2] in belief.frontier.cells
            and proof[2] not in belief.blacklist
        ):
            self._reachable_key = key
            return True
        if not belief.frontier.cells - belief.blacklist:
            return False
        if any(self._route_reaches_frontier(a) for a in self.live):
            found = True
        else:
            starts = [belief.graph.index(self.positions[a]) for a in self.live]
            search = belief.paths.search(
                starts, belief.frontier.cells, 1, excluded=belief.blacklist
            )
            found = bool(search.goals)
            cells = belief.cells
            if found and all(cells[i] == FREE for i in starts):
                # every agent on a known-free cell: the moves that follow stay reversible
                self._frontier_proof = (belief.closed, self.live, int(search.goals[0][0]))
        self._reachable_key = key if found else None
        return found

    def _route_reaches_frontier(self, agent: str) -> bool:
        """The planner's current route of ``agent`` is still admissible on the belief and ends
        next to a live frontier: a cheap proof that a frontier is reachable."""
        route = self.planner.route_of(agent)
        if route is None:
            return False
        target, path = route
        belief = self.belief
        if target not in belief.frontier.cells or target in belief.blacklist or not path:
            return False
        graph = belief.graph
        here = self.positions[agent]
        for i in path:
            nxt = graph.cell(i)
            if nxt != here and not belief.move_allowed(here, nxt):
                return False
            here = nxt
        return target in graph.faces[path[-1]]

    def _check_done(self) -> None:
        cfg = self.config
        if not self.live:
            self.done, self.done_reason = True, "fleet_lost"
            return
        all_found = len(self.found_victims) >= cfg.n_victims
        if cfg.stop_when == "victims" and all_found:
            self.done, self.done_reason = True, "victims"
        elif not self.has_reachable_frontier():
            self.done, self.done_reason = True, "explored"
        elif self.step >= cfg.max_steps:
            self.done, self.done_reason = True, "max_steps"
        else:
            self.done, self.done_reason = False, ""
