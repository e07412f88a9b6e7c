"""The truth model: maps, generated layouts, hazards over time, and what a UAV perceives."""

from __future__ import annotations

from swarmctl.world.generate import generate
from swarmctl.world.hazards import Collapse, Fire, Hazard, HazardSchedule, Smoke
from swarmctl.world.maps import load_movingai, save_movingai
from swarmctl.world.truth import World

__all__ = [
    "Collapse",
    "Fire",
    "Hazard",
    "HazardSchedule",
    "Smoke",
    "World",
    "generate",
    "load_movingai",
    "save_movingai",
]
