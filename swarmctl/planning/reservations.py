"""Reservations: no two UAVs end a joint step in one cell or pass through each other.

Proposals are granted in fleet order of priority. A proposal loses (the UAV holds) when its
cell is the end cell of an agent already kept, when it swaps cells with another agent, or when
two diagonal moves cross the same square (both would meet at its centre). A holding agent's end
cell is its own cell, which may in turn refuse a later proposal, so the check repeats until
nothing changes (at most one pass per agent).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from swarmctl.wire.grid import Cell


def _crosses(a0: Cell, a1: Cell, b0: Cell, b1: Cell) -> bool:
    """True for a swap, or two diagonals crossing the same 2x2 square."""
    if a1 == b0 and b1 == a0:
        return True
    if a0[0] == a1[0] or a0[1] == a1[1] or b0[0] == b1[0] or b0[1] == b1[1]:
        return False  # a hold or a straight move crosses nothing but in a swap
    return (
        (a0[0], a1[1]) == b0
        and (a1[0], a0[1]) == b1
        or (a1[0], a0[1]) == b0
        and (a0[0], a1[1]) == b1
    )


def resolve(
    order: Sequence[str], current: Mapping[str, Cell], proposed: Mapping[str, Cell]
) -> tuple[dict[str, Cell], set[str]]:
    """Granted end cells of every agent in ``order`` and the set of agents made to hold.

    Guarantees: end cells are pairwise distinct (given distinct current cells), no two agents
    swap or cross, and an agent only ever keeps its proposal or its current cell.
    """
    end: dict[str, Cell] = {}
    # holders first: a UAV that does not move owns its cell whatever its priority
    holders: set[Cell] = set()
    for a in order:
        here = current[a]
        end[a] = cell = proposed.get(a, here)
        if cell == here:
            holders.add(here)
    refused: set[str] = set()
    while True:  # a pass per refusal: the refused UAV holds, and its cell may refuse another
        taken = set(holders)
        kept: list[tuple[Cell, Cell]] = []  # (from, to) of the moves granted so far
        loser = None
        for a, cell in end.items():
            here = current[a]
            if cell == here:
                continue
            if cell in taken:
                loser = a
                break
            # a crossing needs b0 on this move's target or, for a diagonal, on one of its
            # corners: checked first, so most pairs cost no call
            corners = (here[0], cell[1]), (cell[0], here[1])
            for b0, b1 in kept:
                if (b0 == cell or b0 in corners) and _crosses(here, cell, b0, b1):
                    loser = a
                    break
            if loser is not None:
                break
            taken.add(cell)
            kept.append((here, cell))
        if loser is None:
            return end, refused
        here = current[loser]
        end[loser] = here
        refused.add(loser)
        holders.add(here)
