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
lists them with their sources. Everything is batched over drones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.settings import check_boolean, check_number, settings_from_mapping
from mjswarm.vehicle.downwash import downwash_velocity
from mjswarm.vehicle.forces import FORCES, ForceContext, SubstepState
from mjswarm.vehicle.wind import Wind, WindSettings

__all__ = ["Aerodynamics", "ground_effect_ratio"]

#: the downwash is re-evaluated this often [s] (the control period of the paper's missions)
#: and held in between: a wake takes longer than this to travel between drones
DOWNWASH_INTERVAL = 0.01

#: ratio of the rotor height held at the lower end of Cheeseman-Bennett's range, z / R
GROUND_EFFECT_MIN_HEIGHT = 0.5


def ground_effect_ratio(height: np.ndarray, prop_radius: float) -> np.ndarray:
    """Cheeseman-Bennett ``T_IGE / T_OGE = 1 / (1 - (R / 4 z)^2)``, z held at ``>= R / 2``."""
    z = np.maximum(np.asarray(height, dtype=np.float64), GROUND_EFFECT_MIN_HEIGHT * prop_radius)
    q = prop_radius / (4.0 * z)
    return 1.0 / (1.0 - q * q)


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
    momentum theory does not describe) ``V`` is held at those ends.

    Args:
        w: ``(N, 4)`` rotor speeds [rad/s].
        climb: ``(N, 4)`` each rotor's velocity along its axis relative to the air [m/s].
        c_t, k_z: thrust coefficient [N s^2] and blade-element inflow slope [N s/m].
        two_rho_a: ``2 rho A`` of one rotor disc [kg/m].

    Returns:
        ``(N, 4)``: ``T(w, V) - c_T w^2`` [N].
    """
    kappa = math.sqrt(c_t / two_rho_a)
    alpha = c_t + k_z * kappa
    bw = k_z * w
    v_c = np.clip(climb, -kappa * w, alpha * w / k_z) if k_z > 0 else climb
    b = two_rho_a * v_c + bw
    c = bw * v_c - alpha * w * w
    v = (np.sqrt(np.maximum(b * b - 4.0 * two_rho_a * c, 0.0)) - b) / (2.0 * two_rho_a)
    return two_rho_a * v * (v + v_c) - c_t * w * w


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
        run["af"] = af
        run["wind"] = (
            None if self.wind.calm else Wind(self.wind, n, context.dt_physics, context.seed)
        )
        r = np.asarray(af.rotor_pos, dtype=np.float64)  # (4, 3)
        run["rotor_pos"] = r
        # omega x r_i for the four rotors at once: omega (N, 3) @ cross_t (3, 12)
        cross_t = np.zeros((3, 12))
        for i in range(4):
            for k in range(3):
                e = np.zeros(3)
                e[k] = 1.0
                cross_t[k, 3 * i : 3 * i + 3] = np.cross(e, r[i])
        run["cross_t"] = cross_t
        # sum_i r_i x F_i: F (N, 12) @ moment_t (12, 3)
        moment_t = np.zeros((12, 3))
        for i in range(4):
            for k in range(3):
                e = np.zeros(3)
                e[k] = 1.0
                moment_t[3 * i + k] = np.cross(r[i], e)
        # [sum_i F_i | sum_i r_i x F_i] in one product: F (N, 12) @ (12, 6)
        run["wrench_t"] = np.hstack([np.tile(np.eye(3), (4, 1)), moment_t])
        run["rotor_z_t"] = np.ascontiguousarray(r.T)  # (3, 4)
        k_d, k_z = (float(v) for v in af.rotor_drag)
        run["k_rotor"] = np.array([k_d, k_d, 0.0])
        # axial inflow: blade element + momentum theory per rotor (see axial_thrust)
        run["k_z"] = k_z
        run["two_rho_a"] = 2.0 * self.air_density * math.pi * af.prop_radius**2
        run["c_body"] = np.asarray(af.body_drag, dtype=np.float64)
        run["wash"] = None
        run["no_torque"] = np.zeros((n, 3))
        run["ge_const"] = (af.prop_radius / 4.0) ** 2
        run["no_torque"].setflags(write=False)
        run["wash_time"] = -math.inf
        run["wash_every"] = max(context.dt_physics, DOWNWASH_INTERVAL) - 0.5 * context.dt_physics

    def air_velocity(self, state: SubstepState) -> np.ndarray | None:
        """World air velocity ``(N, 3)`` at each drone (wind + downwash), None if still.

        The wind advances every call (every substep); the downwash is re-evaluated
        every :data:`DOWNWASH_INTERVAL` of simulated time and held in between.
        """
        run = self._run
        wind: Wind | None = run["wind"]
        v_air = None if wind is None else wind.step(state.time)
        if self.downwash and state.pos.shape[0] > 1:
            if state.time - run["wash_time"] >= run["wash_every"] or state.time < run["wash_time"]:
                af = run["af"]
                w = state.rotor_speed
                thrust = af.thrust_coeff * np.einsum("ij,ij->i", w, w)
                run["wash"] = downwash_velocity(
                    np.ascontiguousarray(state.pos),
                    -np.ascontiguousarray(state.rot[:, :, 2]),
                    thrust,
                    prop_radius=af.prop_radius,
                    air_density=self.air_density,
                    u_min=self.downwash_floor,
                )
                run["wash_time"] = state.time
            wash = run["wash"]
            v_air = wash if v_air is None else v_air + wash
        return v_air

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        run = self._run
        if not run:
            raise ConfigError("aero force: reset() must be called before the first substep")
        af = run["af"]
        rot = state.rot
        n = rot.shape[0]
        v_air = self.air_velocity(state)
        v_rel = state.vel if v_air is None else state.vel - v_air
        v_b = np.matmul(v_rel[:, None, :], rot)[:, 0, :]  # body frame: R^T v, (N, 3)
        f_b = np.zeros((n, 3))
        torque = run["no_torque"]
        if self.body_drag:
            speed = np.sqrt(np.einsum("ni,ni->n", v_b, v_b))
            f_b -= run["c_body"] * v_b * speed[:, None]
        w = state.rotor_speed  # (N, 4)
        if self.rotor_drag or self.translational_lift or self.ground_effect:
            f_i = np.zeros((n, 4, 3))
            fz = f_i[:, :, 2]
            if self.rotor_drag or self.translational_lift:
                v_i = (state.omega @ run["cross_t"]).reshape(n, 4, 3)
                v_i += v_b[:, None, :]
                if self.rotor_drag:
                    np.multiply(v_i, run["k_rotor"], out=f_i)
                    f_i *= -w[:, :, None]
                    fz += axial_thrust_change(
                        w, v_i[:, :, 2], af.thrust_coeff, run["k_z"], run["two_rho_a"]
                    )
                if self.translational_lift:
                    lift = af.translational_lift * (v_i[:, :, 0] ** 2 + v_i[:, :, 1] ** 2)
                    lift *= w > 0
                    fz += lift
            if self.ground_effect:
                height = state.pos[:, 2:3] + rot[:, 2, :] @ run["rotor_z_t"]  # (N, 4)
                # (ratio - 1) c_T w^2 with ratio = 1 / (1 - q^2): c_T w^2 q^2 / (1 - q^2)
                np.maximum(height, GROUND_EFFECT_MIN_HEIGHT * af.prop_radius, out=height)
                np.square(height, out=height)
                q2 = run["ge_const"] / height
                q2 /= 1.0 - q2
                q2 *= w
                q2 *= w
                fz += af.thrust_coeff * q2
            wrench = f_i.reshape(n, 12) @ run["wrench_t"]
            f_b += wrench[:, 0:3]
            torque = wrench[:, 3:6]
        force = np.matmul(rot, f_b[:, :, None])[:, :, 0]
        return force, torque


def terminal_speed(weight: float, coeff: float) -> float:
    """``sqrt(W / c)`` [m/s]: the speed at which quadratic drag ``c v^2`` equals ``W``."""
    if weight <= 0 or coeff <= 0:
        raise ConfigError("terminal_speed: weight and coefficient must be > 0")
    return math.sqrt(weight / coeff)
