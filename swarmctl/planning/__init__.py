"""Pure planning: belief map, frontiers, paths, reservations, reward, IQL + GWO and baselines.

Nothing here does I/O or reads a clock: ``bench`` and ``fly`` drive the same code.
"""
