"""The one exception family of mjswarm.

Every error that a user can cause (a bad mission file, an unknown key, a NaN,
a missing file) is raised as a subclass of :class:`MjswarmError`; the CLI turns
these into a one-line message and exit code 2. Anything else is a bug.
"""

from __future__ import annotations


class MjswarmError(Exception):
    """Base class of every error mjswarm raises on purpose."""


class ConfigError(MjswarmError):
    """A mission, scene or controller setting is malformed or out of range."""


class SceneError(MjswarmError):
    """A scene file cannot be read, parsed or compiled."""


class FlightError(MjswarmError):
    """The run itself failed (it diverged, or its planner found no way to the goal): the
    command line's exit code 1, not 2 (the input was valid)."""


class NoPassageError(FlightError):
    """The planner proved there is no way to the goal that the drones fit through."""


class RecordingError(MjswarmError):
    """A recorded run (``.npz``) is missing, truncated, foreign or from the future."""
