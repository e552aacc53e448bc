"""The realistic preset's aerodynamics inside the compiled substeps (mjswarm.kernels.aero,
mjswarm.kernels.substeps.substeps_in_air).

- A reference loop written here, MuJoCo's Python steps and a NumPy aerodynamics from
  docs/physics.md's formulas (body drag, rotor drag and axial inflow by momentum theory,
  translational lift, Cheeseman-Bennett, the lumped-disc downwash every 10 ms, the Dryden
  filter on the wind's own matrices and noise stream), flies three drones (one in
  another's wake, one near the floor) as the compiled substeps do, to 1e-9 m.
- (tests/test_substeps.py: a simulation in ``realistic`` physics records the same arrays,
  bit for bit, with its substeps compiled, one at a time and beside a Python force.)
- Hand values of the compiled formulas: the ground effect's gain, the rotor inflow's
  thrust at a known climb, the wind's gust and the Dryden step on known noise.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjswarm.kernels import aero as ka
from mjswarm.kernels import substeps as ks
from mjswarm.vehicle.aero import Aerodynamics
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.forces import ForceContext
from mjswarm.vehicle.wind import Wind

N, SUBSTEPS, TICKS, DT = 3, 5, 60, 0.002
XML = f"""
<mujoco>
  <option timestep="{DT}" integrator="Euler"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="d0" pos="0 0 3"><freejoint/><geom type="sphere" size="0.05" mass="3.23"/></body>
    <body name="d1" pos="0.1 0 2"><freejoint/><geom type="sphere" size="0.05" mass="3.23"/></body>
    <body name="d2" pos="3 0 0.15"><freejoint/><geom type="sphere" size="0.05" mass="3.23"/></body>
  </worldbody>
</mujoco>
"""
AF = Airframe.default()
C_T, R_PROP = AF.thrust_coeff, AF.prop_radius
K_D, K_Z = (float(v) for v in AF.rotor_drag)
RHO = 1.225
ALLOC_T = np.ascontiguousarray(AF.allocation.T)
SPIN = np.ascontiguousarray(AF.rotor_spin, dtype=np.float64)
J_TP = AF.rotor_inertia
WIND = {
    "mean": [1.5, -0.5, 0.0],
    "gusts": [{"start": 0.1, "duration": 0.3, "amplitude": [0, 2.0, -1.0]}],
    "turbulence": {"sigma": 1.0},
}


def _world() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_string(XML)
    d = mujoco.MjData(m)
    d.qvel[0:6] = [0.5, 0.2, 0.1, 0.3, -0.2, 0.4]  # drone 0 moves and turns
    d.qvel[12:18] = [1.0, 0.0, -0.2, 0.0, 0.0, 1.0]  # drone 2 yaws near the floor
    mujoco.mj_forward(m, d)
    return m, d


def _commands(tick: int) -> np.ndarray:
    step = np.array([[3.0, -2.0, 1.0, 0.0], [0.0, 1.0, -1.0, 2.0], [-4.0, 4.0, 2.0, 1.0]])
    return AF.hover_rotor_speed + step * (1.0 + math.sin(0.3 * tick))


def _force() -> Aerodynamics:
    f = Aerodynamics(wind=WIND)
    f.reset(ForceContext(n=N, airframe=AF, dt_physics=DT, seed=5))
    return f


# ------------------------------------------------------------------ the reference (NumPy)
def _inflow_change(w: np.ndarray, climb: np.ndarray) -> np.ndarray:
    """T(w, V) - c_T w^2 by momentum theory: T = alpha w^2 - k_z w (V + v) = 2 rho A v (v + V)."""
    two_rho_a = 2 * RHO * math.pi * R_PROP**2
    kappa = math.sqrt(C_T / two_rho_a)
    alpha = C_T + K_Z * kappa
    v_c = np.minimum(np.maximum(climb, -kappa * w), alpha * w / K_Z)
    # 2 rho A v^2 + (2 rho A V + k_z w) v + k_z w V - alpha w^2 = 0, the positive root
    b = two_rho_a * v_c + K_Z * w
    c = K_Z * w * v_c - alpha * w**2
    v = (np.sqrt(b**2 - 4 * two_rho_a * c) - b) / (2 * two_rho_a)
    return two_rho_a * v * (v + v_c) - C_T * w**2


def _wash(pos: np.ndarray, rot: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The lumped discs' wakes (R_e = 2 R) at every other drone, floor 0.1 m/s."""
    r_e = 2 * R_PROP
    out = np.zeros((N, 3))
    for j in range(N):
        axis = -rot[j][:, 2]
        v_h = math.sqrt(C_T * float(w[j] @ w[j]) / (2 * RHO * math.pi * r_e**2))
        for i in range(N):
            if i == j:
                continue
            rel = pos[i] - pos[j]
            x = float(axis @ rel)
            r2 = float(rel @ rel) - x * x
            b = max(r_e / math.sqrt(2), 0.094 * x)
            near = v_h * (1 + x / math.sqrt(x * x + r_e * r_e))
            far = 5.8 * 2 * v_h * math.sqrt(2) * r_e / x if x > 0 else math.inf
            u = min(near, far) * math.exp(-math.log(2) * r2 / b**2) - 0.1
            if u > 0 and r2 < 16 * b * b:
                out[i] += u * axis
    return out


def _aero(pos, rot, vel, omega, w, v_air) -> tuple[np.ndarray, np.ndarray]:
    """docs/physics.md's aerodynamics: world force and body torque of every drone."""
    force, torque = np.zeros((N, 3)), np.zeros((N, 3))
    c_body = np.asarray(AF.body_drag)
    for i in range(N):
        v_b = rot[i].T @ (vel[i] - v_air[i])
        f_b = -c_body * v_b * np.linalg.norm(v_b)
        for k, r in enumerate(AF.rotor_pos):
            v_k = v_b + np.cross(omega[i], r)
            f_k = -w[i, k] * K_D * np.array([v_k[0], v_k[1], 0.0])
            f_k[2] += _inflow_change(w[i, k : k + 1], v_k[2:3])[0]
            f_k[2] += AF.translational_lift * (v_k[0] ** 2 + v_k[1] ** 2)
            z = max(pos[i, 2] + (rot[i] @ r)[2], R_PROP / 2)
            f_k[2] += C_T * w[i, k] ** 2 * (1 / (1 - (R_PROP / (4 * z)) ** 2) - 1)
            f_b = f_b + f_k
            torque[i] += np.cross(r, f_k)
        force[i] = rot[i] @ f_b
    return force, torque


def _reference() -> tuple[np.ndarray, np.ndarray]:
    m, d = _world()
    qfrc = d.qfrc_applied.reshape(N, 6)
    qpos, qvel = d.qpos.reshape(N, 7), d.qvel.reshape(N, 6)
    wind = Wind(_force().wind, N, DT, 5)  # the wind's matrices, start and noise stream
    mean, gusts, state, phi_t, l_t, out_t = wind.kernel_args()
    x = state.copy()
    rng = np.random.default_rng(np.random.SeedSequence([5, 8785]))
    rng.standard_normal((N, 5))  # the stationary start's draw
    wash, wash_time = np.zeros((N, 3)), -math.inf
    for tick in range(TICKS):
        w = _commands(tick)
        u = (w * w) @ ALLOC_T
        jt = J_TP * (w @ SPIN)
        torque0 = np.stack([u[:, 1] + jt * qvel[:, 4], u[:, 2] - jt * qvel[:, 3], u[:, 3]], 1)
        for _ in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            t = d.time
            rot = d.xmat[1:].reshape(N, 3, 3)
            gust = np.zeros(3)
            for g in gusts:
                s = (t - g[0]) / g[1]
                if 0 <= s <= 1:
                    gust += 0.5 * (1 - math.cos(2 * math.pi * s)) * g[2:]
            x = x @ phi_t + rng.standard_normal((N, 5)) @ l_t
            v_air = mean + gust + x @ out_t
            if t - wash_time >= 0.009:  # every 10 ms, held in between
                wash, wash_time = _wash(qpos[:, :3].copy(), rot, w), t
            force, torque = _aero(qpos[:, :3], rot, qvel[:, :3], qvel[:, 3:], w, v_air + wash)
            qfrc[:, 0:3] = rot[:, :, 2] * u[:, 0:1] + force
            qfrc[:, 3:6] = torque0 + torque
            mujoco.mj_step2(m, d)
    return d.qpos.copy(), d.qvel.copy()


def _compiled() -> tuple[np.ndarray, np.ndarray]:
    m, d = _world()
    f = _force()
    args = f.kernel_args()
    noise = np.zeros((SUBSTEPS, N, 5))
    ncon, text = ks.ncon_view(d), np.zeros(1024, dtype=np.uint8)
    params = np.array([J_TP, 1.0, 1.0, 1e9])
    base, thrust = np.zeros((N, 3)), np.zeros(N)
    for tick in range(TICKS):
        w = _commands(tick)
        f.draw(noise)
        done = ks.substeps_in_air(
            m._address, d._address, SUBSTEPS, True, ncon, d.mocap_pos,
            np.zeros(0, dtype=np.int64), np.zeros((0, 3)), d.qfrc_applied.reshape(N, 6),
            d.xmat[1:], d.qvel.reshape(N, 6), w, (w * w) @ ALLOC_T, w.copy(), SPIN, ALLOC_T,
            params, False, thrust, text, True, float(d.time), d.qpos.reshape(N, 7), base,
            *args[:5], noise, *args[6:],
        )  # fmt: skip
        assert done == SUBSTEPS, ks.error_text(text)
    return d.qpos.copy(), d.qvel.copy()


def test_the_compiled_aerodynamics_fly_as_the_formulas_in_numpy() -> None:
    ref_pos, ref_vel = _reference()
    pos, vel = _compiled()
    # the drones moved off their starts, the one near the floor and the one in the wake
    # as the formulas move them (summation orders differ: rounding only)
    assert np.abs(pos - _world()[1].qpos).max() > 0.05
    np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vel, ref_vel, rtol=0, atol=1e-8)


def test_the_reference_feels_each_term() -> None:
    """The reference's drones are where the terms matter: the lower drone is in the upper
    one's wake, the third is in ground effect (so the comparison above tests them)."""
    _, d = _world()
    pos = d.qpos.reshape(N, 7)[:, :3].copy()
    rot = d.xmat[1:].reshape(N, 3, 3)
    w = _commands(0)
    wash = _wash(pos, rot, w)
    assert wash[1, 2] < -5.0 and np.all(wash[2] == 0.0)
    assert -0.2 < wash[0, 2] < 0.0  # the lower disc's inflow, 1 m above it
    still = np.zeros((N, 3))
    force, _ = _aero(pos, rot, np.zeros((N, 3)), np.zeros((N, 3)), w, still)
    assert force[2, 2] > 0.2 * 3.23 * 9.81 * 0.05  # the floor's cushion at 0.15 m


# ------------------------------------------------------------------ hand values
def test_the_compiled_formulas_at_hand_values() -> None:
    # Cheeseman-Bennett at z = 0.1 m, R = 0.12: 1 / (1 - 0.3^2) - 1 = 0.0989011; held at R/2
    assert ka.ground_gain(0.1, 0.06, 0.03**2) == pytest.approx(0.09 / 0.91, rel=1e-12)
    assert ka.ground_gain(0.01, 0.06, 0.03**2) == pytest.approx(1 / 3, rel=1e-12)
    # climbing at 1 m/s at 503.076 rad/s: T = 7.70393 N against c_T w^2 = 7.92157 N
    two_rho_a = 2 * 1.225 * math.pi * 0.12**2
    kappa = math.sqrt(3.13e-5 / two_rho_a)
    change = ka.axial_change(503.076, 1.0, 3.13e-5, 1.087e-3, two_rho_a, kappa,
                             3.13e-5 + 1.087e-3 * kappa)  # fmt: skip
    assert change == pytest.approx(7.70393 - 7.92157, abs=2e-5)
    # a gust of 2 m/s along y for 0.3 s from 0.1 s: 1 m/s a quarter of the way in
    gusts = np.array([[0.1, 0.3, 0.0, 2.0, 0.0]])
    out = np.zeros(3)
    ka.gusts_at(0.175, gusts, out)
    assert out == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)
    # the Dryden step on known noise: x <- x Phi^T + n L^T, v = mean + x C^T
    eye, half = np.eye(5), 0.5 * np.eye(5)
    out_t = np.zeros((5, 3))
    out_t[0, 0] = out_t[1, 1] = out_t[3, 2] = 2.0
    state = np.array([[1.0, 2.0, 3.0, 4.0, 5.0]])
    noise = np.array([[1.0, -1.0, 0.0, 2.0, 0.0]])
    v = np.zeros((1, 3))
    ka.wind_step(0.0, np.array([1.0, 0.0, 0.0]), np.zeros((0, 5)), True, state, noise,
                 half, eye, out_t, v)  # fmt: skip
    np.testing.assert_array_equal(state, [[1.5, 0.0, 1.5, 4.0, 2.5]])
    np.testing.assert_array_equal(v, [[4.0, 0.0, 8.0]])
