# A small sweep: swarmctl sweep docs/examples/sweep-ray.yaml --executor ray --address local
# Generated worlds need no files on the Ray workers (docs/sweep.md).
name: sweep-ray
worlds:
  - {kind: roadmap, seed: 3, rows: 32, cols: 32}
  - {kind: maze, seed: 3, rows: 25, cols: 25}
victims: 2
algorithms: [gwo-iql, uce]
fleet_sizes: [2, 3]
sensor_ranges: [1, 2]
runs: 2
