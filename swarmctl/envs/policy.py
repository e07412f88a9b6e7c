"""A project planner as a policy in :class:`~swarmctl.envs.parallel.TunnelRescueParallelEnv`.

The planner sees what it sees in bench: it is reset, told every reward and every UAV that
leaves, and proposes from the engine's own view. The environment's engine then does with its
proposals what bench's engine does, so an episode reproduces ``swarmctl bench`` for the same
planner and seed (``tests/envs/test_policy.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from swarmctl.envs.parallel import TunnelRescueParallelEnv
from swarmctl.planning.planner import Planner
from swarmctl.planning.registry import make_planner


class PlannerPolicy:
    """``actions = policy(obs)`` for a registered planner (``random``, ``gwo-iql``, ...).

    Args:
        algorithm: a planner name, or a :class:`Planner` instance (e.g. with loaded tables).
        params: planner parameters (``planner.params`` of a mission).
        seed: the planner's seed (bench's run seed).
    """

    def __init__(
        self, algorithm: str | Planner, params: Mapping[str, Any] | None = None, seed: int = 0
    ) -> None:
        self.planner = (
            algorithm if isinstance(algorithm, Planner) else make_planner(algorithm, params, seed)
        )
        self.env: TunnelRescueParallelEnv | None = None

    def reset(
        self, env: TunnelRescueParallelEnv, seed: int | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Reset ``env`` with this policy's planner following the episode."""
        self.env = env
        return env.reset(seed=seed, options={"planner": self.planner})

    def __call__(self, observations: Mapping[str, Any] | None = None) -> dict[str, int]:
        """The planner's actions for the live agents (it reads the engine's view, which holds
        everything in the observations and more: the whole shared map)."""
        if self.env is None:
            raise RuntimeError("PlannerPolicy.reset(env) first")
        engine = self.env.sim._require()
        if engine.done:
            return {}
        return {a: int(x) for a, x in self.planner.propose(engine.view()).items()}
