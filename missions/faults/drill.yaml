# Every fault kind once, on a three-vehicle fleet (system ids 1..3), in simulated seconds.
# sitl-mock --count 3 --faults missions/faults/drill.yaml   (or a mission with 3 UAVs)
seed: 0
faults:
  - {kind: packet_loss, vehicle: 1, direction: both, percent: 20, from_s: 0, to_s: 60}
  - {kind: latency, vehicle: all, ms: 150, jitter_ms: 50, from_s: 10, to_s: 90}
  - {kind: gps_loss, vehicle: 1, at_s: 10}
  - {kind: sensor_dropout, vehicle: 2, from_s: 20, to_s: 30}
  - {kind: link_cut, vehicle: 2, from_s: 30, to_s: 45}
  - {kind: battery_critical, vehicle: 1, at_s: 40}
  - {kind: motor_failure, vehicle: 3, at_s: 50}
