name: 19-mine
description: >
  mine layout, generator seed 1019 (rows=33, cols=37, pillar_cells=2, entry_cells=1, collapsed_fraction=0.17, unmined_fraction=0.27, drift_cells=6)
world:
  map: maps/19-mine.map
  cell_size_m: 2.0
  victims: [[4, 21], [7, 15], [21, 22], [22, 14]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
  - {id: uav3, start: [1, 3]}
  - {id: uav4, start: [1, 4]}
  - {id: uav5, start: [1, 5]}
  - {id: uav6, start: [1, 6]}
  - {id: uav7, start: [1, 7]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
