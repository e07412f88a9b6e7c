name: 35-metro
description: >
  metro layout, generator seed 1035 (rows=43, cols=45, stations=7, station_cells=7, tunnel_cells=1, extra_links=2, sidings=2)
world:
  map: maps/35-metro.map
  cell_size_m: 2.0
  victims: [[22, 23], [22, 32], [35, 11]]
fleet:
  - {id: uav1, start: [32, 4]}
  - {id: uav2, start: [32, 5]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
