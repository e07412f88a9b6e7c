name: 02-metro
description: >
  metro layout, generator seed 1002 (rows=50, cols=46, stations=7, station_cells=7, tunnel_cells=2, extra_links=2, sidings=3)
world:
  map: maps/02-metro.map
  cell_size_m: 2.0
  victims: [[24, 38], [38, 18]]
fleet:
  - {id: uav1, start: [37, 6]}
  - {id: uav2, start: [37, 7]}
  - {id: uav3, start: [38, 6]}
  - {id: uav4, start: [38, 7]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
