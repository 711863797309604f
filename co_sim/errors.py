"""Errors of the co-simulation layer, rooted in the project's ``FtcError``."""

from ftc_component.errors import ConfigurationError, FtcError

__all__ = [
    "CoSimError",
    "UsageError",
    "ScenarioError",
    "VehicleError",
    "FmuBuildError",
    "PlantError",
    "LogError",
]


class CoSimError(FtcError):
    """Root of the errors raised by ``co_sim``."""


class UsageError(CoSimError, ValueError):
    """A command-line argument or input file is invalid (exit code 2)."""


class ScenarioError(UsageError, ConfigurationError):
    """A scenario (built-in, file or override) fails validation."""


class VehicleError(UsageError, ConfigurationError):
    """A vehicle file (built-in or the user's) fails validation."""


class FmuBuildError(CoSimError, RuntimeError):
    """The plant FMU could not be built."""


class PlantError(CoSimError, RuntimeError):
    """The plant returned an error or discarded a step during a run."""


class LogError(UsageError):
    """An MCAP log is missing, unreadable, truncated or of another schema."""
