name: drill-fire-smoke
description: >
  A 200 m twin-bore road tunnel with a vehicle fire in the south bore: the fire starts at 40 s
  and closes the bore within a few minutes, its smoke spreads along both bores and halves the
  sensor range. Three UAVs enter at the west portal; three victims, one in a cross-passage.
world:
  map: ../maps/tunnel-fire.map
  cell_size_m: 2.0
  victims: [[2, 70], [9, 50], [5, 64]]
  hazards:
    - {kind: fire, cell: [2, 45], start_s: 40, spread_cells_per_min: 1.5, max_radius_cells: 4}
    - {kind: smoke, cell: [2, 45], start_s: 20, spread_cells_per_min: 6, max_radius_cells: 30,
       range_scale: 0.5}
  origin: {lat_deg: 46.6581, lon_deg: 8.5917, alt_m: 1145.0}
  gps_denied: true
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [5, 2]}
  - {id: uav3, start: [10, 1]}
sensor: {range_cells: 1, sectors: 72}
flight: {altitude_m: 1.5, speed_mps: 2.0, arrival_tolerance_m: 0.3, setpoint_rate_hz: 20}
battery: {capacity_s: 1800, low_fraction: 0.25, critical_fraction: 0.10}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 3000}
