name: 04-mine
description: >
  mine layout, generator seed 1004 (rows=38, cols=34, pillar_cells=2, entry_cells=1, collapsed_fraction=0.08, unmined_fraction=0.18, drift_cells=6)
world:
  map: maps/04-mine.map
  cell_size_m: 2.0
  victims: [[5, 28], [13, 11], [17, 25], [22, 9], [23, 22], [31, 12], [31, 19], [34, 19]]
fleet:
  - {id: uav1, start: [7, 1]}
  - {id: uav2, start: [7, 2]}
  - {id: uav3, start: [7, 3]}
  - {id: uav4, start: [7, 4]}
  - {id: uav5, start: [7, 5]}
  - {id: uav6, start: [7, 6]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
