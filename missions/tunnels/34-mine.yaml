name: 34-mine
description: >
  mine layout, generator seed 1034 (rows=37, cols=50, pillar_cells=4, entry_cells=1, collapsed_fraction=0.07, unmined_fraction=0.28, drift_cells=5)
world:
  map: maps/34-mine.map
  cell_size_m: 2.0
  victims: [[1, 33], [5, 31], [6, 9], [6, 44], [7, 41], [33, 17], [34, 9]]
fleet:
  - {id: uav1, start: [16, 1]}
  - {id: uav2, start: [16, 2]}
  - {id: uav3, start: [16, 3]}
  - {id: uav4, start: [16, 4]}
  - {id: uav5, start: [16, 5]}
  - {id: uav6, start: [16, 6]}
  - {id: uav7, start: [15, 6]}
  - {id: uav8, start: [16, 7]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
