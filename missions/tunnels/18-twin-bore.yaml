name: 18-twin-bore
description: >
  twin-bore layout, generator seed 1018 (rows=18, cols=71, bore_cells=3, pillar_cells=4, segments=7, bend_cells=0, cross_every=2, dead_ends=4, adit_cells=7)
world:
  map: maps/18-twin-bore.map
  cell_size_m: 2.0
  victims: [[6, 7], [10, 63], [12, 25], [12, 58], [12, 66], [14, 8], [14, 10], [14, 60]]
fleet:
  - {id: uav1, start: [4, 1]}
  - {id: uav2, start: [4, 2]}
  - {id: uav3, start: [5, 1]}
  - {id: uav4, start: [5, 2]}
  - {id: uav5, start: [4, 3]}
  - {id: uav6, start: [5, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
