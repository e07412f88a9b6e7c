name: 31-mine
description: >
  mine layout, generator seed 1031 (rows=41, cols=45, pillar_cells=4, entry_cells=2, collapsed_fraction=0.22, unmined_fraction=0.24, drift_cells=10)
world:
  map: maps/31-mine.map
  cell_size_m: 2.0
  victims: [[2, 12], [8, 11], [10, 35], [27, 17], [28, 17]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
  - {id: uav3, start: [2, 1]}
  - {id: uav4, start: [2, 2]}
  - {id: uav5, start: [1, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
