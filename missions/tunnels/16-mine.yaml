name: 16-mine
description: >
  mine layout, generator seed 1016 (rows=37, cols=37, pillar_cells=4, entry_cells=1, collapsed_fraction=0.14, unmined_fraction=0.22, drift_cells=5)
world:
  map: maps/16-mine.map
  cell_size_m: 2.0
  victims: [[11, 29], [17, 35]]
fleet:
  - {id: uav1, start: [6, 1]}
  - {id: uav2, start: [6, 2]}
  - {id: uav3, start: [6, 3]}
  - {id: uav4, start: [6, 4]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
