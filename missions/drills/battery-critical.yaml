name: drill-battery-critical
description: >
  Drill: the quickstart tunnel with three UAVs; UAV 1's battery drops to critical mid-search (battery-critical.faults.yaml).
world:
  map: ../maps/quickstart.map
  cell_size_m: 2.0
  victims: [[9, 33], [2, 20]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [10, 1]}
  - {id: uav3, start: [5, 1]}
sensor: {range_cells: 1, sectors: 72}
flight: {altitude_m: 1.5, speed_mps: 2.0, arrival_tolerance_m: 0.3, setpoint_rate_hz: 20}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 1000}
