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
from typing import TYPE_CHECKING, Any

from mjswarm.control.settings import BaselineGains, MPCSettings
from mjswarm.registry import Registry
from mjswarm.settings import settings_from_mapping

if TYPE_CHECKING:
    from mjswarm.control.base import Controller
    from mjswarm.vehicle.airframe import Airframe

__all__ = ["CONTROLLERS", "ControllerType"]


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


def _mpc(airframe: Airframe, settings: MPCSettings, dt: float) -> Controller:
    from mjswarm.control.mpc import MPCController

    return MPCController(airframe, settings, dt=dt)


def _baseline(airframe: Airframe, settings: BaselineGains, dt: float) -> Controller:
    from mjswarm.control.baseline import BaselineController

    return BaselineController(airframe, settings)


#: Controllers by name. The shipped ones import their code only when built, so that
#: reading a mission (which fills their settings) runs no controller code.
CONTROLLERS: Registry[ControllerType] = Registry("controller")
CONTROLLERS.register("mpc", ControllerType(MPCSettings, _mpc))
CONTROLLERS.register("baseline", ControllerType(BaselineGains, _baseline))
