name: 10-mine
description: >
  mine layout, generator seed 1010 (rows=38, cols=35, pillar_cells=4, entry_cells=2, collapsed_fraction=0.28, unmined_fraction=0.3, drift_cells=9)
world:
  map: maps/10-mine.map
  cell_size_m: 2.0
  victims: [[14, 30], [16, 10], [32, 10], [33, 32], [34, 26]]
fleet:
  - {id: uav1, start: [13, 1]}
  - {id: uav2, start: [13, 2]}
  - {id: uav3, start: [14, 1]}
  - {id: uav4, start: [14, 2]}
  - {id: uav5, start: [13, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
