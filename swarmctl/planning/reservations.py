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
    if a0 == a1 or b0 == b1:
        return False
    da = (a1[0] - a0[0], a1[1] - a0[1])
    db = (b1[0] - b0[0], b1[1] - b0[1])
    if not (da[0] and da[1] and db[0] and db[1]):
        return False
    return (
        (a0[0], a1[1]) == b0
        and (a1[0], a0[1]) == b1
        or (a1[0], a0[1]) == b0
        and (
            a0[0],
            a1[1],
        )
        == b1
    )


def resolve(
    order: Sequence[str], current: Mapping[str, Cell], proposed: Mapping[str, Cell]
) -> tuple[dict[str, Cell], set[str]]:
    """Granted end cells of every agent in ``order`` and the set of agents made to hold.

    Guarantees: end cells are pairwise distinct (given distinct current cells), no two agents
    swap or cross, and an agent only ever keeps its proposal or its current cell.
    """
    end = {a: proposed.get(a, current[a]) for a in order}
    refused: set[str] = set()
    changed = True
    while changed:
        changed = False
        taken: dict[Cell, str] = {}
        # holders first: a UAV that does not move owns its cell whatever its priority
        for a in order:
            if end[a] == current[a]:
                taken[end[a]] = a
        kept: list[str] = []
        for a in order:
            if end[a] == current[a]:
                continue
            cell = end[a]
            clash = cell in taken or any(
                _crosses(current[a], cell, current[b], end[b]) for b in kept
            )
            if clash:
                end[a] = current[a]
                refused.add(a)
                changed = True
                break
            taken[cell] = a
            kept.append(a)
    return end, refused
