"""A random agent in the tunnel: python docs/examples/random_agent.py (docs/envs.md)."""

import numpy as np

from swarmctl.envs import TunnelRescueParallelEnv

env = TunnelRescueParallelEnv(render_mode="ansi")  # the bundled quickstart tunnel, 2 UAVs
obs, infos = env.reset(seed=0)
rng = np.random.default_rng(0)
returns = dict.fromkeys(env.possible_agents, 0.0)
while env.agents:  # a UAV leaves when it fails; all leave when the mission ends
    actions = {a: rng.choice(np.flatnonzero(infos[a]["action_mask"])) for a in env.agents}
    obs, rewards, terminations, truncations, infos = env.step(actions)
    returns = {a: returns[a] + rewards.get(a, 0.0) for a in returns}
print(env.render())
print("returns (Eq. 20):", returns)
