name: 33-twin-bore
description: >
  twin-bore layout, generator seed 1033 (rows=21, cols=86, bore_cells=2, pillar_cells=5, segments=5, bend_cells=2, cross_every=2, dead_ends=1, adit_cells=6)
world:
  map: maps/33-twin-bore.map
  cell_size_m: 2.0
  victims: [[6, 23], [13, 22], [16, 38], [17, 64]]
fleet:
  - {id: uav1, start: [5, 1]}
  - {id: uav2, start: [5, 2]}
  - {id: uav3, start: [6, 1]}
  - {id: uav4, start: [6, 2]}
  - {id: uav5, start: [5, 3]}
  - {id: uav6, start: [6, 3]}
  - {id: uav7, start: [5, 4]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
