"""One root exception for the package; one subclass per area a user can get wrong."""

from __future__ import annotations


class UsvGuidanceError(Exception):
    """Root of every error a user can cause (bad file, bad argument).

    ``source`` names the file (or stream) and ``field`` the key, line or item, so
    that the CLI can print one line that says where the problem is.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        super().__init__(message)
        self.message = message
        self.source = source
        self.field = field

    def __str__(self) -> str:
        where = ": ".join(part for part in (self.source, self.field) if part)
        return f"{where}: {self.message}" if where else self.message


class ScenarioError(UsvGuidanceError):
    """A scenario file is malformed or describes an impossible situation."""


class PlannerError(UsvGuidanceError):
    """A planner name or parameter is unknown or out of range."""
