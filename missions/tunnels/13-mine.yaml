name: 13-mine
description: >
  mine layout, generator seed 1013 (rows=30, cols=47, pillar_cells=3, entry_cells=1, collapsed_fraction=0.22, unmined_fraction=0.19, drift_cells=8)
world:
  map: maps/13-mine.map
  cell_size_m: 2.0
  victims: [[4, 41], [9, 14], [17, 36], [19, 25], [22, 13], [24, 29], [25, 25]]
fleet:
  - {id: uav1, start: [5, 1]}
  - {id: uav2, start: [5, 2]}
  - {id: uav3, start: [5, 3]}
  - {id: uav4, start: [5, 4]}
  - {id: uav5, start: [5, 5]}
  - {id: uav6, start: [5, 6]}
  - {id: uav7, start: [5, 7]}
  - {id: uav8, start: [5, 8]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
