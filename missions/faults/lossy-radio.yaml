# A poor radio for every vehicle: 10 % loss each way and 150 +- 50 ms latency.
seed: 7
faults:
  - {kind: packet_loss, vehicle: all, direction: both, percent: 10}
  - {kind: latency, vehicle: all, ms: 150, jitter_ms: 50}
