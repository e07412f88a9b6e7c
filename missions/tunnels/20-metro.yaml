name: 20-metro
description: >
  metro layout, generator seed 1020 (rows=54, cols=49, stations=7, station_cells=7, tunnel_cells=1, extra_links=0, sidings=4)
world:
  map: maps/20-metro.map
  cell_size_m: 2.0
  victims: [[20, 7], [26, 16], [26, 39], [27, 44], [28, 29], [33, 6], [34, 6]]
fleet:
  - {id: uav1, start: [39, 3]}
  - {id: uav2, start: [39, 4]}
  - {id: uav3, start: [40, 3]}
  - {id: uav4, start: [40, 4]}
  - {id: uav5, start: [39, 5]}
  - {id: uav6, start: [40, 5]}
  - {id: uav7, start: [41, 3]}
  - {id: uav8, start: [41, 4]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
