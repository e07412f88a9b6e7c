name: 23-metro
description: >
  metro layout, generator seed 1023 (rows=44, cols=45, stations=6, station_cells=10, tunnel_cells=2, extra_links=2, sidings=2)
world:
  map: maps/23-metro.map
  cell_size_m: 2.0
  victims: [[8, 30], [27, 16]]
fleet:
  - {id: uav1, start: [12, 12]}
  - {id: uav2, start: [12, 13]}
  - {id: uav3, start: [13, 12]}
  - {id: uav4, start: [13, 13]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
