"""swarmctl: a MAVLink drone-swarm mission controller for search and rescue in tunnels."""

__version__ = "0.1.0"
