"""Aerodynamics (drag, rotor drag, lift, ground effect) and downwash, against hand numbers.

Hand numbers for the paper's airframe (docs/physics.md): m = 3.23 kg, g = 9.81 m/s^2,
body drag c = (0.0135, 0.0135, 0.0227) N/(m/s)^2, k_d = 5.57e-4, k_z = 1.087e-3
N/((rad/s)(m/s)), k_h = 0.01323 N/(m/s)^2, c_T = 3.13e-5 N s^2, R = 0.12 m.

- Falling flat with the rotors stopped, quadratic drag: ``v(t) = v_t tanh(g t / v_t)``
  with ``v_t = sqrt(m g / c_z) = sqrt(31.6863 / 0.0227) = 37.362 m/s``.
- Cheeseman-Bennett ``1 / (1 - (R / 4 z)^2)``: z = 0.1 m -> 1/(1 - 0.09) = 1.098901;
  z = 0.2 m -> 1/(1 - 0.0225) = 1.023018; z = 0.4 m -> 1/(1 - 0.005625) = 1.005657;
  below z = R/2 = 0.06 m held at 4/3.
- Rotor drag at hover (w = 503.076 rad/s on every rotor), level, 1 m/s along x:
  ``F_x = -4 k_d w = -1.120855 N``. Climbing at 1 m/s, blade element + momentum theory
  per rotor (A = pi R^2 = 0.0452389 m^2, 2 rho A = 0.110835 kg/m, kappa = sqrt(c_T / 2 rho A)
  = 0.0168048 m/s, alpha = c_T + k_z kappa = 4.956682e-5): the induced velocity solves
  0.110835 v^2 + 0.657679 v - 11.99784 = 0, v = 7.85213 m/s, so T = 0.110835 v (v + 1)
  = 7.70393 N against c_T w^2 = 7.92157 N: ``F_z = 4 (7.70393 - 7.92157) = -0.8706 N``
  (the linear ``-4 k_z w`` = -2.19 N without the induced velocity's drop).
- Translational lift at 2 m/s edgewise: ``4 k_h 2^2 = 0.21168 N``.
- Still air, 3 m/s wind along x, body drag only: ``F_x = c_x 3^2 = 0.1215 N``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.scene.builder import build_scene
from mjswarm.scene.mission import mission_from_dict
from mjswarm.sim.simulation import Simulation
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.aero import Aerodynamics, ground_effect_ratio
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.downwash import (
    B_DECAY,
    S_SPREAD,
    centreline_velocity,
    downwash_velocity,
    half_width,
)
from mjswarm.vehicle.forces import ForceContext, SubstepState
from mjswarm.vehicle.physics import physics_settings

W_HOVER = 503.076
G = 9.81


def _state(pos, vel=(0, 0, 0), w=W_HOVER, omega=(0, 0, 0), rot=None) -> SubstepState:
    pos = np.atleast_2d(np.asarray(pos, dtype=np.float64))
    n = pos.shape[0]
    rot = np.tile(np.eye(3), (n, 1, 1)) if rot is None else np.asarray(rot, dtype=np.float64)
    quat = np.tile([1.0, 0, 0, 0], (n, 1))
    return SubstepState(
        pos=pos,
        quat=quat,
        rot=rot,
        vel=np.broadcast_to(np.asarray(vel, dtype=np.float64), (n, 3)).copy(),
        omega=np.broadcast_to(np.asarray(omega, dtype=np.float64), (n, 3)).copy(),
        rotor_speed=np.full((n, 4), float(w)),
    )


def _force(n: int = 1, **terms) -> Aerodynamics:
    flags = dict.fromkeys(
        ("body_drag", "rotor_drag", "translational_lift", "ground_effect", "downwash"), False
    )
    flags.update(terms)
    f = Aerodynamics(**flags)
    f.reset(ForceContext(n=n, airframe=Airframe.default(), dt_physics=0.002, seed=0))
    return f


# ------------------------------------------------------------------ ground effect
@pytest.mark.parametrize(("height", "ratio"), [(0.1, 1.098901), (0.2, 1.023018), (0.4, 1.005657)])
def test_ground_effect_thrust_ratio_matches_cheeseman_bennett(height, ratio) -> None:
    f = _force(ground_effect=True)
    force, torque = f(_state([0.0, 0.0, height]))
    t_free = 4 * 3.13e-5 * W_HOVER**2
    assert (t_free + force[0, 2]) / t_free == pytest.approx(ratio, rel=0.02)
    assert (t_free + force[0, 2]) / t_free == pytest.approx(ratio, rel=1e-5)
    assert torque == pytest.approx(np.zeros((1, 3)), abs=1e-12)  # level: all rotors alike


def test_ground_effect_is_bounded_near_the_floor_and_vanishes_high_up() -> None:
    assert ground_effect_ratio(np.array([0.0, 0.03, 0.06]), 0.12) == pytest.approx([4 / 3] * 3)
    assert ground_effect_ratio(np.array([20.0]), 0.12)[0] == pytest.approx(1.0, abs=3e-6)
    # tilted 30 deg about x: the rotor on +y is higher than the one on -y, so the lower
    # side pushes harder and the torque rolls the drone back towards level (about -x)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    rot = np.array([[[1, 0, 0], [0, c, -s], [0, s, c]]])
    _, torque = _force(ground_effect=True)(_state([0, 0, 0.2], rot=rot))
    assert torque[0, 0] < 0


# ------------------------------------------------------------------ drag terms
def test_rotor_drag_and_inflow_at_hover() -> None:
    f = _force(rotor_drag=True)
    force, torque = f(_state([0, 0, 10], vel=(1.0, 0, 0)))
    assert force[0] == pytest.approx([-4 * 5.57e-4 * W_HOVER, 0, 0], rel=1e-9)
    assert force[0, 0] == pytest.approx(-1.120855, rel=1e-5)
    assert torque == pytest.approx(np.zeros((1, 3)), abs=1e-12)
    force, _ = f(_state([0, 0, 10], vel=(0, 0, 1.0)))
    assert force[0, 2] == pytest.approx(-0.8706, rel=2e-4)
    # no change in hover; small climbs: the slope -k_z w / (2 (1 + k_z / (4 rho A kappa)))
    force, _ = f(_state([0, 0, 10]))
    assert force[0, 2] == pytest.approx(0.0, abs=1e-12)
    force, _ = f(_state([0, 0, 10], vel=(0, 0, 1e-4)))
    slope = -4 * 1.087e-3 * W_HOVER / (2 * (1 + 1.087e-3 / (2 * 0.110835 * 0.0168048)))
    assert force[0, 2] / 1e-4 == pytest.approx(slope, rel=1e-3)
    # a large inflow takes at most the rotors' own thrust (zero at the blades' zero incidence)
    force, _ = f(_state([0, 0, 10], vel=(0, 0, 100.0)))
    assert force[0, 2] == pytest.approx(-4 * 3.13e-5 * W_HOVER**2, rel=1e-9)


def test_rotor_drag_of_a_yawing_rotor_acts_against_the_rate() -> None:
    """Spinning about z at 1 rad/s, each rotor moves at 0.23 m/s tangentially: the drag
    torque is ``-4 k_d w l^2 = -4 * 5.57e-4 * 503.076 * 0.0529 = -0.059293 N m``."""
    _, torque = _force(rotor_drag=True)(_state([0, 0, 10], omega=(0, 0, 1.0)))
    assert torque[0] == pytest.approx([0, 0, -0.059293], rel=1e-4)


def test_translational_lift_and_body_drag_in_wind() -> None:
    force, _ = _force(translational_lift=True)(_state([0, 0, 10], vel=(2.0, 0, 0)))
    assert force[0] == pytest.approx([0, 0, 0.21168], rel=1e-9)
    windy = Aerodynamics(
        body_drag=True,
        rotor_drag=False,
        translational_lift=False,
        ground_effect=False,
        downwash=False,
        wind={"mean": [3.0, 0, 0]},
    )
    windy.reset(ForceContext(n=1, airframe=Airframe.default(), dt_physics=0.002, seed=0))
    force, _ = windy(_state([0, 0, 10], w=0.0))
    assert force[0] == pytest.approx([0.0135 * 9, 0, 0], rel=1e-9)


class _Zero:
    """Controller stub: rotors off."""

    def reset(self, state: DroneState) -> None:
        del state

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        del ref
        return np.zeros((state.n, 4))

    def applied(self, wrench: np.ndarray) -> None:
        del wrench


class _Hold:
    def reset(self, state: DroneState, world: object) -> None:
        del state, world

    def plan(self, state: DroneState, world: object) -> Reference:
        del world
        return Reference.hold(state.pos, np.zeros(state.n))


def _mission(physics: dict, z: float = 20.0, top: float = 40.0) -> dict:
    return {
        "name": "aero",
        "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, top]},
        "drones": {"start": [[0, 0, z]]},
        "formation": {"offsets": [[0, 0, 0]]},
        "target": {"pos": [0, 0, z]},
        "physics": {"contacts": False, **physics},
    }


def test_falling_drone_reaches_the_analytic_terminal_velocity() -> None:
    aero = {k: False for k in ("rotor_drag", "translational_lift", "ground_effect", "downwash")}
    mission = mission_from_dict(
        _mission({"aero": {**aero, "body_drag": True}}, z=900.0, top=1000.0)
    )
    sim = Simulation(build_scene(mission), controller=_Zero(), planner=_Hold())
    v_t = math.sqrt(3.23 * G / 0.0227)
    assert v_t == pytest.approx(37.362, rel=1e-4)
    sim.run(2.0)
    assert -sim.drone_state().vel[0, 2] == pytest.approx(v_t * math.tanh(G * 2.0 / v_t), rel=0.02)
    sim.run(18.0)
    assert -sim.drone_state().vel[0, 2] == pytest.approx(v_t, rel=0.02)
    assert -sim.drone_state().vel[0, 2] == pytest.approx(v_t * math.tanh(G * 20.0 / v_t), rel=2e-3)


def test_realistic_hover_in_steady_wind_stays_near_its_start() -> None:
    mission = mission_from_dict(_mission({"preset": "realistic", "wind": {"mean": [3, 0, 0]}}))
    sim = Simulation(build_scene(mission))
    sim.run(2.0)
    pos = sim.drone_state().pos[0]
    assert np.all(np.isfinite(pos))
    assert np.linalg.norm(pos - [0, 0, 20]) < 1.0


# ------------------------------------------------------------------ downwash
R_E = 0.24  # lumped disc radius of the paper's airframe, 2 R


def test_downwash_stated_values() -> None:
    v_h = 5.0
    # at the disc: the momentum-theory induced velocity; far above it: nothing
    assert centreline_velocity(0.0, v_h, R_E) == pytest.approx(v_h)
    assert centreline_velocity(-100.0, v_h, R_E) == pytest.approx(0.0, abs=1e-4)
    # near field: U_n(R_e) = v_h (1 + 1/sqrt(2)) (below the jet form there)
    assert centreline_velocity(R_E, v_h, R_E) == pytest.approx(v_h * (1 + 2**-0.5))
    # far field: the round jet, U = B U_J d / x with U_J = 2 v_h, d = sqrt(2) R_e
    x = 30 * R_E
    assert centreline_velocity(x, v_h, R_E) == pytest.approx(
        B_DECAY * 2 * v_h * math.sqrt(2) * R_E / x
    )
    assert centreline_velocity(x, v_h, R_E) == pytest.approx(0.54681 * v_h, rel=1e-4)
    # spreading: b = S x far downstream (Hussein et al. 1994: 0.094), R_e / sqrt 2 near
    assert half_width(x, R_E) == pytest.approx(S_SPREAD * x)
    assert half_width(0.1, R_E) == pytest.approx(R_E / math.sqrt(2))
    # the profile: half the centreline speed at r = b (floor 0 to compare exactly)
    axis = np.array([[0, 0, -1.0], [0, 0, -1.0]])
    thrust = 2 * 1.225 * math.pi * R_E**2 * v_h**2  # gives v_h back
    pos = np.array([[0, 0, 0.0], [half_width(x, R_E), 0, -x]])
    u = downwash_velocity(
        pos, axis, np.array([thrust, 0.0]), prop_radius=0.12, air_density=1.225, u_min=0.0
    )
    assert -u[1, 2] == pytest.approx(0.5 * 0.54681 * v_h, rel=1e-4)
    assert u[0] == pytest.approx(np.zeros(3))  # no wash up onto the source from a thrustless drone


def test_downwash_is_finite_continuous_and_zero_far_away() -> None:
    v_h = 8.45
    xs = np.linspace(-5.0, 50.0, 200001)
    u = centreline_velocity(xs, v_h, R_E)
    assert np.all(np.isfinite(u)) and u.max() <= 2 * v_h
    # no jump: the steepest slope is the near form's at the disc, v_h / R_e
    step = xs[1] - xs[0]
    assert np.abs(np.diff(u)).max() <= 1.001 * v_h / R_E * step
    axis = np.array([[0, 0, -1.0]] * 2)
    thrust = np.array([31.69, 31.69])
    for far in ([0, 0, -2000.0], [300.0, 0, -5.0], [0, 0, 500.0]):
        pos = np.array([[0, 0, 0.0], far])
        u2 = downwash_velocity(pos, axis, thrust, prop_radius=0.12, air_density=1.225, u_min=0.1)
        assert np.all(u2 == 0.0)
    # coincident drones: finite
    pos = np.zeros((2, 3))
    u3 = downwash_velocity(pos, axis, thrust, prop_radius=0.12, air_density=1.225, u_min=0.1)
    assert np.all(np.isfinite(u3))


def test_downwash_pushes_a_drone_below_down_and_is_weaker_than_its_weight() -> None:
    """Two paper drones 1 m apart vertically, both hovering: the lower one's force.

    v_h = sqrt(31.6863 / (2 * 1.225 * pi * 0.24^2)) = 8.455 m/s; at x = 1 m the near
    form gives 8.455 (1 + 1/sqrt(1.0576)) = 16.68 m/s, the jet form 16.41 * 8.455 * 0.24
    = 33.3 m/s: 16.68 m/s. Body drag 0.0227 * 16.68^2 = 6.31 N down, rotor inflow
    limited by the rotors' thrust: the total stays within the lower drone's weight
    plus its thrust, and is zero 30 m to the side.
    """
    f = _force(n=2, body_drag=True, rotor_drag=True, downwash=True)
    state = _state([[0, 0, 11.0], [0, 0, 10.0]])
    force, _ = f(state)
    assert force[0] == pytest.approx(np.zeros(3), abs=1e-9) or force[0, 2] <= 0
    assert force[1, 2] < -6.0
    assert force[1, 2] >= -(3.23 * G + 4 * 3.13e-5 * W_HOVER**2) - 1e-9
    f = _force(n=2, body_drag=True, rotor_drag=True, downwash=True)  # a fresh wake
    force, _ = f(_state([[0, 0, 11.0], [30.0, 0, 10.0]]))
    assert force == pytest.approx(np.zeros((2, 3)), abs=1e-12)


def test_physics_keys_are_checked() -> None:
    s = physics_settings("realistic")
    assert s.aero is not None and s.aero.downwash and s.motors.enabled
    assert physics_settings("ideal").ideal
    with pytest.raises(ConfigError, match=r"physics.aero.body_drag: expected true or false"):
        physics_settings("ideal", aero={"body_drag": 1})
    with pytest.raises(ConfigError, match="physics.aero.drag: unknown key"):
        physics_settings("ideal", aero={"drag": True})
    with pytest.raises(ConfigError, match="physics.aero.air_density"):
        physics_settings("realistic", aero={"air_density": -1})
    with pytest.raises(ConfigError, match="physics.wind: the wind acts through"):
        physics_settings("ideal", wind={"mean": [1, 0, 0]})
    with pytest.raises(ConfigError, match="physics.wind.mean"):
        physics_settings("realistic", wind={"mean": [1, 0]})
