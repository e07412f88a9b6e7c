# UAV 3 loses a motor mid-search: it falls and disarms; the rest of the fleet carries on.
faults:
  - {kind: motor_failure, vehicle: 3, at_s: 50}
