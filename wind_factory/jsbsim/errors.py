"""The JSBSim boundary's errors (no ``jsbsim`` import)."""

from __future__ import annotations

from ..errors import InputError


class AircraftLoadError(InputError):
    """An aircraft that does not exist, that JSBSim cannot load, or that this package cannot
    trim; the message is one line naming the file and the reason."""
