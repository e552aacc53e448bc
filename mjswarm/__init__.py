"""mjswarm: multi-quadrotor formation flight in MuJoCo."""

from __future__ import annotations

__version__ = "0.1.0"

from mjswarm.errors import ConfigError, MjswarmError, RecordingError, SceneError

__all__ = ["ConfigError", "MjswarmError", "RecordingError", "SceneError", "__version__"]
