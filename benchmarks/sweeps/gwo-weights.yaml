# Sensitivity of gwo and gwo-iql to the GWO utility weights the paper never gives (issue 14.4).
# Only the ratios to w_cost matter (the search compares fitness values only), so w_cost stays 1.
# 9 weight pairs x 2 planners x 6 paper missions x 5 runs = 540 runs, victims drawn per run.
name: gwo-weights
missions:
  - ../../missions/paper/maze-1.yaml
  - ../../missions/paper/maze-2.yaml
  - ../../missions/paper/maze-3.yaml
  - ../../missions/paper/road-1.yaml
  - ../../missions/paper/road-2.yaml
  - ../../missions/paper/road-3.yaml
algorithms: [gwo, gwo-iql]
params:
  w_gain: [0.0, 0.5, 2.0]
  w_crowd: [0.0, 4.0, 16.0]
runs: 5
seed: 0
victim_placement: random
