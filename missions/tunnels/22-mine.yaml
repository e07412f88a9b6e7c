name: 22-mine
description: >
  mine layout, generator seed 1022 (rows=41, cols=34, pillar_cells=3, entry_cells=2, collapsed_fraction=0.2, unmined_fraction=0.23, drift_cells=8)
world:
  map: maps/22-mine.map
  cell_size_m: 2.0
  victims: [[8, 32], [21, 10], [30, 20], [32, 15], [33, 14], [36, 17]]
fleet:
  - {id: uav1, start: [21, 1]}
  - {id: uav2, start: [21, 2]}
  - {id: uav3, start: [22, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
