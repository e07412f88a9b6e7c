name: 26-metro
description: >
  metro layout, generator seed 1026 (rows=50, cols=42, stations=6, station_cells=8, tunnel_cells=2, extra_links=0, sidings=4)
world:
  map: maps/26-metro.map
  cell_size_m: 2.0
  victims: [[11, 33], [31, 24], [45, 9], [45, 11]]
fleet:
  - {id: uav1, start: [27, 7]}
  - {id: uav2, start: [27, 8]}
  - {id: uav3, start: [28, 7]}
  - {id: uav4, start: [28, 8]}
  - {id: uav5, start: [27, 9]}
  - {id: uav6, start: [28, 9]}
  - {id: uav7, start: [29, 7]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
