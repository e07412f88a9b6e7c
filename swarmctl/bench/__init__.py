"""``swarmctl bench`` and ``swarmctl sweep``: planners run headless on missions, many times, on
this machine or on Ray, and their tables, figures and targets."""
