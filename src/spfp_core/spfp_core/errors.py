"""Errors of spfp_core. Each says what was wrong and with which value."""

from __future__ import annotations


class SpfpError(Exception):
    """Base class of every error raised by spfp_core."""


class ProjectionError(SpfpError):
    """A point lies outside the tube around a curve where the projection (4) is well defined."""


class ConfigError(SpfpError, ValueError):
    """A scenario or parameter value is invalid. `field` names the offending entry."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


class ControlError(SpfpError):
    """A control law was evaluated where it is not defined (for example dG = 0 in (19))."""
