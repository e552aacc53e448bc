"""Controllers: state and references in, desired body wrench ``(N, 4)`` out.

:data:`CONTROLLERS` names every controller a mission (``controller.type``) or
the command line (``--controller``) can choose. Add one with::

    CONTROLLERS.register("mine", ControllerType(MySettings, build_mine))

where ``MySettings`` is a frozen dataclass (the mission's ``controller.mine``
section fills it) and ``build_mine(airframe, settings, dt_control)`` returns a
:class:`~mjswarm.control.base.Controller`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mjswarm.control.base import Controller
from mjswarm.control.baseline import BaselineController, BaselineGains
from mjswarm.control.mpc import MPCController, MPCSettings
from mjswarm.registry import Registry
from mjswarm.settings import settings_from_mapping
from mjswarm.vehicle.airframe import Airframe

__all__ = ["CONTROLLERS", "Controller", "ControllerType"]


@dataclass(frozen=True)
class ControllerType:
    """A registered controller.

    Attributes:
        settings: its settings dataclass (defaults when the mission gives none).
        build: ``(airframe, settings, dt_control) -> Controller``.
    """

    settings: type
    build: Callable[[Airframe, Any, float], Controller]

    def settings_from(self, value: Any, where: str = "controller") -> Any:
        """Settings from an instance, a raw mapping (checked strictly) or None (defaults)."""
        return settings_from_mapping(self.settings, value, where)


CONTROLLERS: Registry[ControllerType] = Registry("controller")
CONTROLLERS.register(
    "mpc", ControllerType(MPCSettings, lambda af, s, dt: MPCController(af, s, dt=dt))
)
CONTROLLERS.register(
    "baseline", ControllerType(BaselineGains, lambda af, s, dt: BaselineController(af, s))
)
