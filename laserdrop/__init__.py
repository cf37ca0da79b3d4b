"""laserdrop: SPH-ALE simulation of a laser pulse hitting a liquid tin droplet (Taichi)."""

__version__ = "0.1.0"
