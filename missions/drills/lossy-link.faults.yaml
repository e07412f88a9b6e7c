# A poor radio for every vehicle, the whole flight: 20 % loss each way, 100 +- 50 ms latency.
seed: 3
faults:
  - {kind: packet_loss, vehicle: all, direction: both, percent: 20}
  - {kind: latency, vehicle: all, ms: 100, jitter_ms: 50}
