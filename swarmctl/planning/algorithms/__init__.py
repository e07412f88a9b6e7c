"""One module per planner; :mod:`swarmctl.planning.registry` maps names to them."""
