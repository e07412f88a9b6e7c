"""Wire code both sides of the link need: grid geometry, the range-sensor model, MAVLink 2 signing,
transports and endpoints. It imports nothing else from swarmctl, so the controller (``swarmctl``)
and the mock vehicles (``sitl_mock``) share it without either knowing the other (tested in
tests/core/test_import_rules.py)."""
