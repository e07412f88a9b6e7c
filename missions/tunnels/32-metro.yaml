name: 32-metro
description: >
  metro layout, generator seed 1032 (rows=47, cols=54, stations=6, station_cells=7, tunnel_cells=1, extra_links=2, sidings=3)
world:
  map: maps/32-metro.map
  cell_size_m: 2.0
  victims: [[6, 30], [6, 31], [20, 8], [20, 16], [24, 14], [27, 43], [28, 37], [30, 15]]
fleet:
  - {id: uav1, start: [27, 3]}
  - {id: uav2, start: [27, 4]}
  - {id: uav3, start: [27, 5]}
  - {id: uav4, start: [27, 6]}
  - {id: uav5, start: [26, 6]}
  - {id: uav6, start: [27, 7]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
