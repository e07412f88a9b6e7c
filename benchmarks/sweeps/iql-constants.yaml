# Sensitivity of gwo-iql to the Q-learning constants the paper leaves open (issue 14.4), and the
# two readings of "GWO guidance" (consulted per target, or at every exploratory action).
# 2 x 2 x 2 x 2 x 2 = 32 points x 6 paper missions x 5 runs = 960 runs, victims drawn per run.
name: iql-constants
missions:
  - ../../missions/paper/maze-1.yaml
  - ../../missions/paper/maze-2.yaml
  - ../../missions/paper/maze-3.yaml
  - ../../missions/paper/road-1.yaml
  - ../../missions/paper/road-2.yaml
  - ../../missions/paper/road-3.yaml
algorithms: [gwo-iql]
params:
  alpha: [0.1, 0.5]
  gamma: [0.9, 0.99]
  epsilon_start: [0.2, 0.6]
  q_init: [null, 0.0]
  consult: [per-target, per-action]
runs: 5
seed: 0
victim_placement: random
