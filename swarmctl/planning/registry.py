"""Planner names -> implementations: ``make_planner(name, params, seed)``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from swarmctl.errors import UserError
from swarmctl.planning.algorithms.cme import CME, CMEParams
from swarmctl.planning.algorithms.coordinated import Coordinated, CoordinatedParams
from swarmctl.planning.algorithms.gwo import GWOParams, GWOPlanner
from swarmctl.planning.algorithms.gwo_iql import GWOIQL, GWOIQLParams
from swarmctl.planning.algorithms.iql import IQL, PlainIQLParams
from swarmctl.planning.algorithms.minpos import MinPos, MinPosParams
from swarmctl.planning.algorithms.nearest_frontier import NearestFrontier, NearestFrontierParams
from swarmctl.planning.algorithms.random import RandomParams, RandomSearch
from swarmctl.planning.algorithms.uce import UCE, UCEParams
from swarmctl.planning.learner import QLearningPlanner
from swarmctl.planning.params import parse_params
from swarmctl.planning.planner import Planner

#: name -> (planner class, parameter dataclass); ALGORITHMS keeps the paper's table order
_PLANNERS: dict[str, tuple[type, type]] = {
    "random": (RandomSearch, RandomParams),
    "gwo": (GWOPlanner, GWOParams),
    "uce": (UCE, UCEParams),
    "cme": (CME, CMEParams),
    "nearest-frontier": (NearestFrontier, NearestFrontierParams),
    "minpos": (MinPos, MinPosParams),
    "iql": (IQL, PlainIQLParams),
    "gwo-iql": (GWOIQL, GWOIQLParams),
    "coordinated": (Coordinated, CoordinatedParams),
}

ALGORITHMS: tuple[str, ...] = tuple(_PLANNERS)


def params_class(name: str) -> type:
    """The parameter dataclass of planner ``name`` (for docs and validation)."""
    return _lookup(name)[1]


def _lookup(name: str) -> tuple[type, type]:
    try:
        return _PLANNERS[name]
    except KeyError:
        raise UserError(
            f"planner.algorithm: unknown algorithm {name!r} (valid: {', '.join(ALGORITHMS)})"
        ) from None


def learns(name: str) -> bool:
    """Planner ``name`` learns Q-tables (it can save them and start from saved ones)."""
    return issubclass(_lookup(name)[0], QLearningPlanner)


def seed_free(name: str) -> bool:
    """Planner ``name`` decides the same for every seed (it draws nothing at random)."""
    return not _lookup(name)[0].draws_from_seed


def make_planner(name: str, params: Mapping[str, Any] | None = None, seed: int = 0) -> Planner:
    """A fresh planner; ``params`` are validated (UserError names ``planner.params.<key>``)."""
    cls, params_cls = _lookup(name)
    return cls(parse_params(params_cls, params), int(seed))
