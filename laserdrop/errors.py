"""Exceptions that reach the user as one clear line and exit code 2 (see ``cli.py``)."""


class LaserdropError(Exception):
    """Base class: a problem the user can fix (bad input, missing backend, existing output)."""


class ConfigError(LaserdropError):
    """A scene file or ``--set`` override is malformed, unknown or out of range."""


class BackendError(LaserdropError):
    """The requested Taichi arch or precision cannot be used on this machine."""


class OutputError(LaserdropError):
    """The run directory exists, is not writable, or would be overwritten."""


class PhysicsError(LaserdropError):
    """The simulation produced a state that violates the model (NaN, non-positive density, ...)."""
