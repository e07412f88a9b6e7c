name: 17-metro
description: >
  metro layout, generator seed 1017 (rows=56, cols=55, stations=5, station_cells=10, tunnel_cells=2, extra_links=2, sidings=1)
world:
  map: maps/17-metro.map
  cell_size_m: 2.0
  victims: [[10, 27], [24, 31], [24, 33], [32, 9], [35, 23]]
fleet:
  - {id: uav1, start: [22, 4]}
  - {id: uav2, start: [22, 5]}
  - {id: uav3, start: [23, 4]}
  - {id: uav4, start: [23, 5]}
  - {id: uav5, start: [22, 6]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
