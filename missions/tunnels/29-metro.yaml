name: 29-metro
description: >
  metro layout, generator seed 1029 (rows=49, cols=54, stations=4, station_cells=10, tunnel_cells=2, extra_links=0, sidings=4)
world:
  map: maps/29-metro.map
  cell_size_m: 2.0
  victims: [[10, 37], [16, 39], [27, 32], [27, 44], [29, 38], [35, 38]]
fleet:
  - {id: uav1, start: [36, 3]}
  - {id: uav2, start: [36, 4]}
  - {id: uav3, start: [37, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
