name: 01-mine
description: >
  mine layout, generator seed 1001 (rows=41, cols=44, pillar_cells=4, entry_cells=1, collapsed_fraction=0.1, unmined_fraction=0.27, drift_cells=5)
world:
  map: maps/01-mine.map
  cell_size_m: 2.0
  victims: [[4, 36], [6, 13], [10, 36], [21, 17], [22, 16], [29, 26]]
fleet:
  - {id: uav1, start: [21, 1]}
  - {id: uav2, start: [21, 2]}
  - {id: uav3, start: [21, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
