name: 03-twin-bore
description: >
  twin-bore layout, generator seed 1003 (rows=19, cols=64, bore_cells=1, pillar_cells=3, segments=4, bend_cells=3, cross_every=1, dead_ends=4, adit_cells=6)
world:
  map: maps/03-twin-bore.map
  cell_size_m: 2.0
  victims: [[5, 24], [7, 59], [9, 45], [9, 49], [10, 15]]
fleet:
  - {id: uav1, start: [7, 2]}
  - {id: uav2, start: [7, 3]}
  - {id: uav3, start: [7, 4]}
  - {id: uav4, start: [7, 5]}
  - {id: uav5, start: [7, 6]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
