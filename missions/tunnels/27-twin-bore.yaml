name: 27-twin-bore
description: >
  twin-bore layout, generator seed 1027 (rows=15, cols=75, bore_cells=2, pillar_cells=3, segments=5, bend_cells=0, cross_every=2, dead_ends=2, adit_cells=3)
world:
  map: maps/27-twin-bore.map
  cell_size_m: 2.0
  victims: [[5, 19], [5, 38], [8, 22], [9, 23], [9, 30], [9, 41], [9, 67]]
fleet:
  - {id: uav1, start: [4, 1]}
  - {id: uav2, start: [4, 2]}
  - {id: uav3, start: [5, 1]}
  - {id: uav4, start: [5, 2]}
  - {id: uav5, start: [4, 3]}
  - {id: uav6, start: [5, 3]}
  - {id: uav7, start: [4, 4]}
  - {id: uav8, start: [5, 4]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
