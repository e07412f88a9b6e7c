name: 05-metro
description: >
  metro layout, generator seed 1005 (rows=47, cols=41, stations=7, station_cells=10, tunnel_cells=2, extra_links=0, sidings=2)
world:
  map: maps/05-metro.map
  cell_size_m: 2.0
  victims: [[8, 9], [31, 7], [37, 30], [38, 15]]
fleet:
  - {id: uav1, start: [2, 6]}
  - {id: uav2, start: [2, 7]}
  - {id: uav3, start: [3, 6]}
  - {id: uav4, start: [3, 7]}
  - {id: uav5, start: [2, 8]}
  - {id: uav6, start: [3, 8]}
  - {id: uav7, start: [4, 6]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
