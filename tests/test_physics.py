"""Rigid-body physics of one quadrotor, checked against numbers worked out by hand.

The rotors are driven through the simulator's own actuation path: a one-drone
mission is built, and a controller stub asks for the wrench that the paper's
eq. 5 gives for the wanted rotor speeds. The mixer turns it back into speeds
(checked to be the wanted ones) and :meth:`Simulation._physics` applies the
rotor forces through ``qfrc_applied`` at every physics substep.

Hand numbers (Table 1 of the paper, Izz = 0.30 as decided in PAPER-NOTES):
m = 3.23 kg, g = 9.81 m/s^2, c_T = 3.13e-5 N s^2, c_d = 7.5e-7 N m s^2,
l = 0.23 m, J_tp = 6e-5 kg m^2, I = diag(0.11, 0.19, 0.30) kg m^2.
Hover: w_h = sqrt(m g / (4 c_T)) = sqrt(31.6863 / 1.252e-4) = 503.076 rad/s.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjswarm.scene.builder import build_model
from mjswarm.scene.mission import mission_from_dict
from mjswarm.sim.simulation import Simulation
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe

MASS = 3.23
G = 9.81
C_T = 3.13e-5
C_D = 7.5e-7
ARM = 0.23
J_TP = 6e-5
INERTIA = np.array([0.11, 0.19, 0.30])
W_MAX = 711.3
W_HOVER = 503.076  # rad/s, worked out in the module docstring
Z0 = 10.0


def eq5_wrench(w: np.ndarray) -> np.ndarray:
    """The paper's eq. 5 for rotor speeds ``w`` (4,), written out term by term."""
    w1, w2, w3, w4 = (float(x) ** 2 for x in w)
    return np.array(
        [
            C_T * (w1 + w2 + w3 + w4),
            ARM * C_T * (w4 - w2),
            ARM * C_T * (w3 - w1),
            C_D * (-w1 + w2 - w3 + w4),
        ]
    )


class FixedWrench:
    """Controller stub: always asks for the same wrench."""

    def __init__(self, wrench: np.ndarray) -> None:
        self.wrench = np.asarray(wrench, dtype=np.float64).reshape(1, 4)
        self.told: np.ndarray | None = None

    def reset(self, state: DroneState) -> None:
        del state

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        del ref
        return np.repeat(self.wrench, state.n, axis=0)

    def applied(self, wrench: np.ndarray) -> None:
        self.told = wrench.copy()


class HoldPlanner:
    """Planner stub: hold the current position."""

    def reset(self, state: DroneState, world: object) -> None:
        del state, world

    def plan(self, state: DroneState, world: object) -> Reference:
        del world
        return Reference.hold(state.pos, np.zeros(state.n))


def one_drone(wrench: np.ndarray, *, dt: float = 0.001, control_hz: float = 100.0) -> Simulation:
    """A free drone at rest at (0, 0, Z0), contacts off, under a fixed wrench."""
    mission = mission_from_dict(
        {
            "name": "one",
            "timing": {"duration": 1.0, "dt_physics": dt, "control_hz": control_hz},
            "arena": {"lower": [-50, -50, 0], "upper": [50, 50, 50]},
            "drones": {"start": [[0.0, 0.0, Z0]]},
            "leader": {"path": "hover"},
            "controller": {"type": "baseline"},
            "physics": {"contacts": False},
        },
        origin="test",
    )
    return Simulation(
        build_model(mission), mission, controller=FixedWrench(wrench), planner=HoldPlanner()
    )


def at_speeds(w: list[float] | np.ndarray, **kwargs: float) -> Simulation:
    """A one-drone simulation whose controller asks for rotor speeds ``w``."""
    return one_drone(eq5_wrench(np.asarray(w)), **kwargs)


def run_checked(sim: Simulation, w: list[float] | np.ndarray, ticks: int) -> None:
    """Step ``ticks`` control ticks, checking the mixer held the wanted speeds."""
    for _ in range(ticks):
        sim.step()
        np.testing.assert_allclose(sim.rotor_speed[0], w, rtol=1e-9)


# ------------------------------------------------------------------ airframe
def test_airframe_constants_are_table_1() -> None:
    af = Airframe.default()
    assert af.mass == pytest.approx(MASS)
    np.testing.assert_allclose(af.inertia, INERTIA, rtol=1e-12)
    assert af.thrust_coeff == pytest.approx(C_T)
    assert af.drag_coeff == pytest.approx(C_D)
    assert af.arm_length == pytest.approx(ARM)
    assert af.rotor_inertia == pytest.approx(J_TP)
    assert af.max_rotor_speed == pytest.approx(W_MAX)
    assert af.gravity == pytest.approx(G)
    # "+" layout: rotor 1 on +x, 2 on -y, 3 on -x, 4 on +y
    np.testing.assert_allclose(
        af.rotor_pos, [[ARM, 0, 0], [0, -ARM, 0], [-ARM, 0, 0], [0, ARM, 0]], atol=1e-12
    )


def test_hover_speed_by_hand() -> None:
    by_hand = math.sqrt(3.23 * 9.81 / (4 * 3.13e-5))
    assert by_hand == pytest.approx(W_HOVER, abs=1e-3)
    assert Airframe.default().hover_rotor_speed == pytest.approx(by_hand, rel=1e-12)


def test_allocation_is_eq_5() -> None:
    lct = ARM * C_T
    expected = np.array(
        [
            [C_T, C_T, C_T, C_T],
            [0.0, -lct, 0.0, lct],
            [-lct, 0.0, lct, 0.0],
            [-C_D, C_D, -C_D, C_D],
        ]
    )
    np.testing.assert_allclose(Airframe.default().allocation, expected, rtol=1e-12, atol=1e-18)


def test_scene_drone_reads_the_same_airframe() -> None:
    sim = one_drone(np.zeros(4))
    ref = Airframe.default()
    got = sim.airframe
    assert got.mass == ref.mass
    np.testing.assert_array_equal(got.inertia, ref.inertia)
    np.testing.assert_array_equal(got.rotor_pos, ref.rotor_pos)
    np.testing.assert_array_equal(got.rotor_spin, ref.rotor_spin)


# --------------------------------------------------------------------- hover
def test_hover_holds_altitude() -> None:
    w = [W_HOVER] * 4
    sim = at_speeds(w)
    run_checked(sim, w, ticks=100)  # 1 s at 100 Hz
    assert sim.time == pytest.approx(1.0)
    assert abs(sim.data.qpos[2] - Z0) < 1e-3
    np.testing.assert_allclose(sim.data.qpos[:2], 0.0, atol=1e-9)
    np.testing.assert_allclose(sim.data.qvel, 0.0, atol=1e-6)


def test_ten_percent_over_hover_speed_climbs_at_0_21_g() -> None:
    w = [1.1 * W_HOVER] * 4
    sim = at_speeds(w)
    run_checked(sim, w, ticks=20)  # 0.2 s
    # thrust 1.21 m g: a_z = (1.21 - 1) g = 2.0601 m/s^2
    a_z = sim.data.qvel[2] / sim.time
    assert a_z == pytest.approx(0.21 * 9.81, rel=0.01)
    t = sim.time
    assert sim.data.qpos[2] - Z0 == pytest.approx(0.5 * 0.21 * 9.81 * t * t, rel=0.02)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of wxyz quaternions."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def axis_quat(axis: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0] = math.cos(angle / 2)
    q[1 + axis] = math.sin(angle / 2)
    return q


@pytest.mark.parametrize(
    ("roll", "pitch", "yaw"), [(0.3, 0.0, 0.0), (0.0, -0.4, 0.0), (0.2, 0.25, 1.1)]
)
def test_thrust_follows_the_body_z_axis(roll: float, pitch: float, yaw: float) -> None:
    w = [W_HOVER] * 4
    sim = at_speeds(w)
    q = quat_mul(axis_quat(2, yaw), quat_mul(axis_quat(1, pitch), axis_quat(0, roll)))
    sim.data.qpos[3:7] = q
    run_checked(sim, w, ticks=2)
    acc = sim.data.qvel[0:3] / sim.time
    u1_m = 9.81  # hover thrust over mass
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    expected = np.array(
        [
            (cr * sp * cy + sr * sy) * u1_m,
            (cr * sp * sy - sr * cy) * u1_m,
            cr * cp * u1_m - 9.81,
        ]
    )
    np.testing.assert_allclose(acc, expected, atol=1e-3 * 9.81)
    # no torque: the attitude did not move
    np.testing.assert_allclose(sim.data.qvel[3:6], 0.0, atol=1e-9)


# ----------------------------------------------------------------- torques
def angular_acceleration(sim: Simulation) -> np.ndarray:
    """Mean body angular acceleration since rest [rad/s^2]."""
    return sim.data.qvel[3:6] / sim.time


def test_pure_yaw() -> None:
    d = 50.0
    w = [W_HOVER - d, W_HOVER + d, W_HOVER - d, W_HOVER + d]
    sim = at_speeds(w)
    run_checked(sim, w, ticks=1)  # 10 ms from rest
    # U4 = c_d (2 (w_h + d)^2 - 2 (w_h - d)^2) = 8 c_d w_h d = 0.150923 N m
    u4 = 8 * 7.5e-7 * W_HOVER * d
    assert eq5_wrench(np.array(w))[3] == pytest.approx(u4, rel=1e-9)
    alpha = angular_acceleration(sim)
    assert alpha[2] == pytest.approx(u4 / 0.30, rel=0.01)  # 0.503 rad/s^2
    assert abs(alpha[0]) < 1e-6 and abs(alpha[1]) < 1e-6
    # thrust 4 c_T (w_h^2 + d^2): equal to the weight at first order in d
    a_z = sim.data.qvel[2] / sim.time
    assert a_z == pytest.approx(4 * C_T * d * d / MASS, rel=0.01)


def test_roll_torque_sign_and_size() -> None:
    d = 50.0
    w = [W_HOVER, W_HOVER - d, W_HOVER, W_HOVER + d]  # rotor 4 (+y) over rotor 2 (-y)
    sim = at_speeds(w)
    run_checked(sim, w, ticks=1)
    alpha = angular_acceleration(sim)
    # l c_T (w4^2 - w2^2) / Ixx = 0.23 * 3.13e-5 * 4 w_h d / 0.11 = 6.5848 rad/s^2
    expected = ARM * C_T * ((W_HOVER + d) ** 2 - (W_HOVER - d) ** 2) / 0.11
    assert alpha[0] > 0
    assert alpha[0] == pytest.approx(expected, rel=0.02)
    assert abs(alpha[1]) < 1e-3 * expected


def test_pitch_torque_sign_and_size() -> None:
    d = 50.0
    w = [W_HOVER - d, W_HOVER, W_HOVER + d, W_HOVER]  # rotor 3 (-x) over rotor 1 (+x)
    sim = at_speeds(w)
    run_checked(sim, w, ticks=1)
    alpha = angular_acceleration(sim)
    # l c_T (w3^2 - w1^2) / Iyy = 3.8123 rad/s^2
    expected = ARM * C_T * ((W_HOVER + d) ** 2 - (W_HOVER - d) ** 2) / 0.19
    assert alpha[1] > 0
    assert alpha[1] == pytest.approx(expected, rel=0.02)
    assert abs(alpha[0]) < 1e-3 * expected


def test_negative_roll_and_pitch() -> None:
    d = 40.0
    w = [W_HOVER + d, W_HOVER + d, W_HOVER - d, W_HOVER - d]  # 2 over 4, 1 over 3
    sim = at_speeds(w)
    run_checked(sim, w, ticks=1)
    alpha = angular_acceleration(sim)
    dw2 = (W_HOVER + d) ** 2 - (W_HOVER - d) ** 2
    assert alpha[0] == pytest.approx(-ARM * C_T * dw2 / 0.11, rel=0.02)
    assert alpha[1] == pytest.approx(-ARM * C_T * dw2 / 0.19, rel=0.02)


# -------------------------------------------------------------- gyroscopic
def test_body_wrench_gyroscopic_term_is_minus_omega_cross_h() -> None:
    af = Airframe.default()
    rng = np.random.default_rng(20240101)
    speed = rng.uniform(0.0, W_MAX, size=(64, 4))
    omega = rng.normal(scale=3.0, size=(64, 3))
    out = af.body_wrench(speed, omega)
    for k in range(64):
        w = speed[k]
        big_omega = -w[0] + w[1] - w[2] + w[3]
        h = np.array([0.0, 0.0, -J_TP * big_omega])
        torque = eq5_wrench(w)[1:] + (-np.cross(omega[k], h))
        np.testing.assert_allclose(out[k, :3], [0.0, 0.0, eq5_wrench(w)[0]], atol=1e-12)
        np.testing.assert_allclose(out[k, 3:], torque, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gyroscopic_torque_in_the_simulator(sign: float) -> None:
    # rotors 2 and 4 (spin +1) faster: Omega = -w1 + w2 - w3 + w4 = 4 d
    d = sign * 100.0
    w = [W_HOVER - d, W_HOVER + d, W_HOVER - d, W_HOVER + d]
    p = 5.0  # rad/s about body x
    sim = at_speeds(w, control_hz=500.0)  # 2 ms ticks
    sim.data.qvel[3] = p
    run_checked(sim, w, ticks=1)
    big_omega = 4 * d
    # tau_y = -(omega x h)_y with h = -J_tp Omega e_z: -J_tp Omega p
    tau_y = -J_TP * big_omega * p
    alpha_y = sim.data.qvel[4] / sim.time
    assert abs(tau_y / 0.19) > 0.6  # rad/s^2: well above what the tolerance hides
    assert alpha_y == pytest.approx(tau_y / 0.19, rel=0.02)


# ------------------------------------------------------------------ energy
def test_free_fall_conserves_mechanical_energy() -> None:
    sim = one_drone(np.zeros(4))
    e0 = MASS * 9.81 * Z0
    sim.run(1.0)
    np.testing.assert_array_equal(sim.rotor_speed, 0.0)
    v = sim.data.qvel[0:3]
    z = sim.data.qpos[2]
    energy = 0.5 * MASS * float(v @ v) + MASS * 9.81 * z
    assert abs(energy - e0) / e0 < 1e-3
    assert z == pytest.approx(Z0 - 0.5 * 9.81, abs=0.01)  # fell g t^2 / 2 = 4.905 m
    assert v[2] == pytest.approx(-9.81, rel=1e-9)


def test_free_spin_in_zero_gravity_conserves_rotational_energy() -> None:
    sim = one_drone(np.zeros(4))
    sim.model.opt.gravity[:] = 0.0
    omega0 = np.array([1.0, 2.0, 3.0])  # not about a principal axis: it tumbles
    sim.data.qvel[3:6] = omega0
    k0 = 0.5 * float(omega0 @ (INERTIA * omega0))
    l0 = float(np.linalg.norm(INERTIA * omega0))
    sim.run(1.0)
    omega = sim.data.qvel[3:6].copy()
    assert not np.allclose(omega, omega0, atol=0.1)  # it did tumble
    k1 = 0.5 * float(omega @ (INERTIA * omega))
    assert abs(k1 - k0) / k0 < 5e-3
    assert abs(float(np.linalg.norm(INERTIA * omega)) - l0) / l0 < 5e-3
    # world-frame angular momentum is a constant vector, not only in size
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, sim.data.qpos[3:7])
    l_world = rot.reshape(3, 3) @ (INERTIA * omega)
    np.testing.assert_allclose(l_world, INERTIA * omega0, atol=5e-3 * l0)
    np.testing.assert_allclose(sim.data.qvel[0:3], 0.0, atol=1e-12)
