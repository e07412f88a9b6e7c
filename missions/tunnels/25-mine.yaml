name: 25-mine
description: >
  mine layout, generator seed 1025 (rows=39, cols=47, pillar_cells=3, entry_cells=2, collapsed_fraction=0.09, unmined_fraction=0.15, drift_cells=7)
world:
  map: maps/25-mine.map
  cell_size_m: 2.0
  victims: [[1, 12], [9, 44], [11, 28], [12, 25], [24, 38], [24, 45], [25, 29], [32, 27]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
  - {id: uav3, start: [2, 1]}
  - {id: uav4, start: [2, 2]}
  - {id: uav5, start: [1, 3]}
  - {id: uav6, start: [2, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
