"""Aerodynamics at every physics substep: drag, rotor drag, lift, ground effect, downwash.

:class:`Aerodynamics` is a :class:`~mjswarm.vehicle.forces.Force` (registered as
``aero`` in :data:`~mjswarm.vehicle.forces.FORCES`). From each drone's velocity
relative to the air ``v_r = v - v_air`` (``v_air``: the wind, :mod:`mjswarm.vehicle.wind`,
plus the other drones' downwash, :mod:`mjswarm.vehicle.downwash`), in the body frame:

- parasitic (body) drag, quadratic: ``F = -c ⊙ v_r |v_r|`` with the airframe's
  ``body_drag`` ``c = 0.5 rho C_D A`` per body axis;
- rotor drag (H-force and induced drag), linear in each rotor's own air-relative
  velocity ``v_i = v_r + omega x r_i`` and its speed ``w_i``: ``F_i = -w_i k_d v_i,xy``
  (the form of RotorPy, Folk et al. 2023, after Martin & Salaün 2010 and Faessler et al.
  2018), applied at the rotor, so it also turns the body;
- axial inflow (with rotor drag): the thrust at ``w_i`` in axial flow ``v_i,z`` from
  blade element and momentum theory (:func:`axial_thrust_change`), smooth, zero in
  hover, never below zero thrust;
- translational lift: ``+k_h |v_i,xy|^2`` along body z at every spinning rotor (RotorPy's
  low-speed form);
- ground effect: Cheeseman & Bennett (1955), ``T / T_inf = 1 / (1 - (R / 4 z)^2)`` per
  rotor at height ``z`` of its hub above the floor (z = 0), with ``z`` held at
  ``>= R / 2`` where the formula leaves its range (the ratio is bounded by 4/3).

The coefficients are the airframe's (:class:`~mjswarm.vehicle.airframe.Airframe`:
``body_drag``, ``rotor_drag``, ``translational_lift``, ``prop_radius``); docs/physics.md
lists them with their sources. Everything is batched over drones. The arithmetic, with the
wind's step and the downwash, is :mod:`mjswarm.kernels.aero` (compiled): the simulator runs
it inside its compiled physics substeps (:func:`mjswarm.kernels.substeps.substeps_in_air`)
where this is its only force, and through :meth:`Aerodynamics.__call__` beside a Python
force of the user's or the onboard sensors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.kernels import aero as ka
from mjswarm.settings import check_boolean, check_number, settings_from_mapping
from mjswarm.vehicle.forces import FORCES, ForceContext, SubstepState
from mjswarm.vehicle.wind import Wind, WindSettings

__all__ = ["Aerodynamics", "axial_thrust_change", "ground_effect_ratio"]

#: the downwash is re-evaluated this often [s] (the control period of the paper's missions)
#: and held in between: a wake takes longer than this to travel between drones
DOWNWASH_INTERVAL = 0.01

#: ratio of the rotor height held at the lower end of Cheeseman-Bennett's range, z / R
GROUND_EFFECT_MIN_HEIGHT = 0.5


def ground_effect_ratio(height: np.ndarray, prop_radius: float) -> np.ndarray:
    """Cheeseman-Bennett ``T_IGE / T_OGE = 1 / (1 - (R / 4 z)^2)``, z held at ``>= R / 2``
    (:func:`mjswarm.kernels.aero.ground_gain`, plus one)."""
    z = np.asarray(height, dtype=np.float64)
    out = np.empty(z.shape)
    lowest, q2_const = GROUND_EFFECT_MIN_HEIGHT * prop_radius, (prop_radius / 4.0) ** 2
    ka.ground_gain_all(np.ravel(z), lowest, q2_const, out.reshape(-1))
    return out + 1.0


def _inflow(c_t: float, k_z: float, two_rho_a: float) -> tuple[float, float]:
    """``kappa = sqrt(c_T / (2 rho A))`` and ``alpha = c_T + k_z kappa``."""
    kappa = math.sqrt(c_t / two_rho_a)
    return kappa, c_t + k_z * kappa


def axial_thrust_change(
    w: np.ndarray, climb: np.ndarray, c_t: float, k_z: float, two_rho_a: float
) -> np.ndarray:
    """Thrust change of rotors at speed ``w`` in axial flow, blade element + momentum theory.

    A rotor at speed ``w`` climbing at ``V`` relative to the air (the air coming down
    through it at ``V``) has, with the linear blade-element thrust and the momentum-theory
    induced velocity ``v`` (Leishman, *Principles of Helicopter Aerodynamics*, 2006, ch. 2-3),

        T = alpha w^2 - k_z w (V + v) = 2 rho A v (v + V),

    ``alpha = c_T + k_z kappa`` with ``kappa = sqrt(c_T / (2 rho A))`` so that ``T = c_T w^2``
    in hover (``V = 0``, ``v = kappa w``). ``v`` is the positive root of the quadratic
    ``2 rho A v^2 + (2 rho A V + k_z w) v + k_z w V - alpha w^2 = 0``. The thrust falls
    smoothly with ``V`` (slope ``-k_z w / (2 (1 + k_z / (4 rho A kappa)))`` at hover) and
    reaches zero at ``V = alpha w / k_z`` (the blades at zero incidence); beyond that and
    below ``V = -kappa w`` (descent into the rotor's own wake, the vortex-ring state, which
    momentum theory does not describe) ``V`` is held at those ends. The arithmetic is
    :func:`mjswarm.kernels.aero.axial_change`.

    Args:
        w: ``(N, 4)`` rotor speeds [rad/s].
        climb: ``(N, 4)`` each rotor's velocity along its axis relative to the air [m/s].
        c_t, k_z: thrust coefficient [N s^2] and blade-element inflow slope [N s/m].
        two_rho_a: ``2 rho A`` of one rotor disc [kg/m].

    Returns:
        ``(N, 4)``: ``T(w, V) - c_T w^2`` [N].
    """
    ws, vs = np.broadcast_arrays(np.asarray(w, dtype=np.float64), np.asarray(climb, np.float64))
    out = np.empty(ws.shape)
    kappa, alpha = _inflow(c_t, k_z, two_rho_a)
    ka.axial_change_all(
        np.ravel(ws), np.ravel(vs), c_t, k_z, two_rho_a, kappa, alpha, out.reshape(-1)
    )
    return out


@FORCES.register("aero")
@dataclass(frozen=True, kw_only=True)
class Aerodynamics:
    """Aerodynamic forces on every drone (each term a switch), in wind.

    Attributes:
        body_drag: parasitic drag of the body.
        rotor_drag: rotor drag (H-force, induced drag) and induced inflow.
        translational_lift: the rotors' extra thrust in edgewise flow.
        ground_effect: Cheeseman-Bennett thrust gain near the floor.
        downwash: the other drones' rotor wakes.
        air_density: rho [kg/m^3].
        downwash_floor: speed subtracted from every wake so that it ends [m/s].
        wind: the wind (:class:`~mjswarm.vehicle.wind.WindSettings` or its mapping).
    """

    body_drag: bool = True
    rotor_drag: bool = True
    translational_lift: bool = True
    ground_effect: bool = True
    downwash: bool = True
    air_density: float = 1.225
    downwash_floor: float = 0.1
    wind: Any = None
    _run: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("body_drag", "rotor_drag", "translational_lift", "ground_effect", "downwash"):
            check_boolean(getattr(self, name), name)
        check_number(self.air_density, "air_density", positive=True)
        check_number(self.downwash_floor, "downwash_floor", minimum=0.001)
        wind = settings_from_mapping(WindSettings, self.wind, "wind")
        object.__setattr__(self, "wind", wind)

    @property
    def any_term(self) -> bool:
        """Some term that feels the air is on (wind acts through these)."""
        return self.body_drag or self.rotor_drag or self.translational_lift or self.downwash

    def reset(self, context: ForceContext) -> None:
        af = context.airframe
        n = context.n
        run = self._run
        run.clear()
        wind = None if self.wind.calm else Wind(self.wind, n, context.dt_physics, context.seed)
        run["wind"] = wind
        k_d, k_z = (float(v) for v in af.rotor_drag)
        c_t = float(af.thrust_coeff)
        two_rho_a = 2.0 * self.air_density * math.pi * af.prop_radius**2
        p = np.zeros(ka.AIR_PARAMS)
        for index, on in (
            (ka.BODY, self.body_drag),
            (ka.ROTOR, self.rotor_drag),
            (ka.LIFT, self.translational_lift),
            (ka.GROUND, self.ground_effect),
            (ka.WASH, self.downwash),
            (ka.WIND, wind is not None),
            (ka.TURB, wind is not None and wind.turbulent),
        ):
            p[index] = 1.0 if on else 0.0
        p[ka.CX : ka.CZ + 1] = np.asarray(af.body_drag, dtype=np.float64)
        p[ka.K_D], p[ka.K_Z], p[ka.C_T], p[ka.TWO_RHO_A] = k_d, k_z, c_t, two_rho_a
        p[ka.KAPPA], p[ka.ALPHA] = _inflow(c_t, k_z, two_rho_a)
        p[ka.K_H], p[ka.PROP_R] = af.translational_lift, af.prop_radius
        p[ka.GE_MIN] = GROUND_EFFECT_MIN_HEIGHT * af.prop_radius
        p[ka.GE_CONST] = (af.prop_radius / 4.0) ** 2
        p[ka.RHO], p[ka.U_MIN] = self.air_density, self.downwash_floor
        p[ka.WASH_EVERY] = max(context.dt_physics, DOWNWASH_INTERVAL) - 0.5 * context.dt_physics
        p[ka.WASH_TIME] = -math.inf
        p[ka.DT] = context.dt_physics
        run["params"] = p
        if wind is not None:
            mean, gusts, state, phi_t, l_t, out_t = wind.kernel_args()
        else:  # calm air: unread by the kernel (params[WIND] is 0)
            mean, gusts, state = np.zeros(3), np.zeros((0, 5)), np.zeros((n, 5))
            phi_t, l_t, out_t = np.zeros((5, 5)), np.zeros((5, 5)), np.zeros((5, 3))
        # what mjswarm.kernels.aero.air_wrench takes after the state and the rotors: the
        # parameters, the rotors' positions, the wind, the noise, the held downwash
        run["args"] = (
            p, np.ascontiguousarray(af.rotor_pos, dtype=np.float64), mean, gusts, state,
            np.zeros((n, 5)), phi_t, l_t, out_t, np.zeros((n, 3)),
        )  # fmt: skip
        run["out"] = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))

    def kernel_args(self) -> tuple[np.ndarray, ...]:
        """The arrays of :func:`mjswarm.kernels.aero.air_wrench` after the rotors' speeds
        (the noise ``(N, 5)`` among them, replaced per substep by the compiled substeps),
        and its three scratch arrays: the air velocity, the force, the torque."""
        run = self._run
        if not run:
            raise ConfigError("aero force: reset() must be called before the first substep")
        return (*run["args"], *run["out"])

    def draw(self, out: np.ndarray) -> None:
        """The turbulence's noise of the next ``out.shape[0]`` substeps into ``out``
        ``(K, N, 5)`` (nothing without turbulence)."""
        wind: Wind | None = self._run["wind"]
        if wind is not None:
            wind.draw(out)

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        args = self.kernel_args()
        n = state.pos.shape[0]
        noise = args[5]
        self.draw(noise[None])
        force, torque = np.zeros((n, 3)), np.zeros((n, 3))
        ka.air_wrench(
            float(state.time), np.array(state.pos), np.array(state.rot).reshape(n, 9),
            np.array(state.vel), np.array(state.omega), np.array(state.rotor_speed), *args[:-2],
            force, torque,
        )  # fmt: skip
        return force, torque


def terminal_speed(weight: float, coeff: float) -> float:
    """``sqrt(W / c)`` [m/s]: the speed at which quadratic drag ``c v^2`` equals ``W``."""
    if weight <= 0 or coeff <= 0:
        raise ConfigError("terminal_speed: weight and coefficient must be > 0")
    return math.sqrt(weight / coeff)
