"""Research environments over the bench's world, sensor, hazards and reward (docs/envs.md).

``TunnelRescueParallelEnv`` (PettingZoo) and ``TunnelRescueEnv`` (Gymnasium) need the ``envs``
extra (``pip install 'swarmctl[envs]'``); they are imported on first use, so the rest of
swarmctl never needs PettingZoo or Gymnasium.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "TunnelRescueParallelEnv": "swarmctl.envs.parallel",
    "TunnelRescueEnv": "swarmctl.envs.single",
    "PlannerPolicy": "swarmctl.envs.policy",
    "RescueSim": "swarmctl.envs.core",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'swarmctl.envs' has no attribute {name!r}")
    try:
        return getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as exc:
        if exc.name in ("pettingzoo", "gymnasium"):
            raise ModuleNotFoundError(
                f"swarmctl.envs.{name} needs {exc.name}: pip install 'swarmctl[envs]'",
                name=exc.name,
            ) from None
        raise
