name: 07-mine
description: >
  mine layout, generator seed 1007 (rows=28, cols=35, pillar_cells=4, entry_cells=2, collapsed_fraction=0.21, unmined_fraction=0.14, drift_cells=6)
world:
  map: maps/07-mine.map
  cell_size_m: 2.0
  victims: [[2, 20], [17, 32], [25, 19]]
fleet:
  - {id: uav1, start: [7, 1]}
  - {id: uav2, start: [7, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
