"""The MPC with the rotors' lag in its models (``mpc.motor_lag``) and in realistic physics.

The rotors' first-order speed lag (:mod:`mjswarm.vehicle.motors`) delays every thrust and
torque. The paper's attitude model (a double integrator of the torque) does not know it:
with the Crazyflie's identified 0.145 s lag the attitude loop is unstable and every step of
the step scene diverges. With the lag in the model the same airframe settles.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import yaml

from mjswarm.control.gpc import GPC, lagged_double_integrator
from mjswarm.control.mpc import MPCController, lagged_chain, lagged_rotation
from mjswarm.control.settings import MPCSettings
from mjswarm.errors import ConfigError
from mjswarm.io.record import Recorder
from mjswarm.scene.builder import load_scene
from mjswarm.state import DroneState
from mjswarm.vehicle.airframe import AIRFRAMES, Airframe
from mjswarm.vehicle.forces import ConstantForce
from mjswarm.vehicle.physics import physics_settings

ROOT = Path(__file__).resolve().parent.parent
CF2_LAG = 0.145  # the Crazyflie file's airframe/motor_tau, both ways [s]


def _airframe(name: str) -> Airframe:
    import mujoco

    return Airframe.from_model(mujoco.MjModel.from_xml_path(str(AIRFRAMES.get(name))), prefix="")


# ------------------------------------------------------------------------- models
def test_lagged_rotation_is_the_first_order_lag_response() -> None:
    """From rest under a held torque u: alpha = g u (1 - e^(-t/T)) and its integrals."""
    dt, T, g, u = 0.01, 0.145, np.array([1.0 / 1.4e-5]), 2e-6
    A, B, C = lagged_rotation(dt, g, T)
    x = np.zeros(3)
    for k in range(1, 61):
        x = A @ x + B[:, 0] * u
        t, e = k * dt, math.exp(-k * dt / T)
        alpha = g[0] * u * (1.0 - e)
        rate = g[0] * u * (t - T * (1.0 - e))
        angle = g[0] * u * (0.5 * t * t - T * t + T * T * (1.0 - e))
        np.testing.assert_allclose(x, [angle, rate, alpha], rtol=1e-9)
    assert C @ x == pytest.approx(x[0])


def test_gpc_prediction_with_the_lag_is_the_hand_derived_response() -> None:
    """The augmented model's prediction of one move from rest: the lag response itself."""
    dt, T, g, u, Np = 0.01, 0.08, 50.0, 0.3, 40
    gpc = GPC(*lagged_rotation(dt, np.array([g]), T), Np=Np, Nc=3, wy=1.0, wu=1.0)
    dU = np.array([u, 0.0, 0.0])
    predicted = gpc.F @ np.zeros(gpc.n_a) + gpc.Phi @ dU
    t = dt * np.arange(1, Np + 1)
    angle = g * u * (0.5 * t * t - T * t + T * T * (1.0 - np.exp(-t / T)))
    np.testing.assert_allclose(predicted, angle, rtol=1e-9)


def test_lagged_chain_of_two_equal_lags_is_the_hand_derived_response() -> None:
    """a = 1 - e^(-s)(1 + s), s = t/T, for a unit command through two lags T."""
    dt, T = 0.01, 0.17
    A, B, _ = lagged_chain(dt, np.array([T]), np.array([T]))
    x = np.zeros(4)
    for k in range(1, 101):
        x = A @ x + B[:, 0]
        t = k * dt
        s, e = t / T, math.exp(-k * dt / T)
        acc = 1.0 - e * (1.0 + s)
        vel = t - 2.0 * T + e * (2.0 * T + t)
        pos = 0.5 * t * t - 2.0 * T * t + 3.0 * T * T - e * (3.0 * T * T + T * t)
        np.testing.assert_allclose(x[:3], [pos, vel, acc], rtol=1e-8, atol=1e-12)


def test_lagged_chain_without_second_lag_is_the_one_lag_model() -> None:
    dt, lag = 0.01, np.array([0.145, 0.05])
    A4, B4, C4 = lagged_chain(dt, lag, np.zeros(2))
    A3, B3, C3 = lagged_double_integrator(dt, lag)
    rng = np.random.default_rng(0)
    x3, x4 = np.zeros(6), np.zeros(8)
    for _ in range(50):
        u = rng.normal(size=2)
        x3, x4 = A3 @ x3 + B3 @ u, A4 @ x4 + B4 @ u
        np.testing.assert_allclose(x4[:6], x3, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(x4[6:], x3[4:], rtol=1e-12, atol=1e-12)  # a = b
    np.testing.assert_array_equal(C4[:, :6], C3)
    with pytest.raises(ConfigError, match="first > 0"):
        lagged_chain(dt, np.array([0.0]), np.array([0.1]))


# ------------------------------------------------------------------------ settings
def test_motor_lag_follows_the_physics() -> None:
    cf2, paper = _airframe("cf2"), _airframe("paper")
    auto = MPCSettings()
    assert auto.motor_lag is None
    assert auto.for_physics(physics_settings("ideal"), cf2).motor_lag == 0.0
    assert auto.for_physics(physics_settings("realistic"), cf2).motor_lag == pytest.approx(CF2_LAG)
    # the paper's airframe: the mean of its spin-up and spin-down constants
    up, down = paper.motor_tau_up, paper.motor_tau_down
    lag = auto.for_physics(physics_settings("realistic"), paper).motor_lag
    assert lag == pytest.approx(0.5 * (up + down))
    over = physics_settings("ideal", {"enabled": True, "time_constant_up": 0.04})
    assert auto.for_physics(over, cf2).motor_lag == pytest.approx(0.5 * (0.04 + CF2_LAG))
    # an explicit value is kept, whatever the physics
    assert MPCSettings(motor_lag=0.0).for_physics(physics_settings("realistic"), cf2).motor_lag == 0
    assert MPCSettings(motor_lag=0.3).for_physics(physics_settings("ideal"), cf2).motor_lag == 0.3


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf"), "0.1", True])
def test_motor_lag_rejects_bad_values(value: object) -> None:
    with pytest.raises(ConfigError, match="motor_lag"):
        MPCSettings(motor_lag=value)  # type: ignore[arg-type]


def test_paper_scenes_build_the_paper_cascade() -> None:
    """In the paper's physics the lag resolves to 0: the controller is the unlagged one."""
    from mjswarm.sim.simulation import Simulation

    for name in ("square_static", "hexagon_dynamic"):
        sim = Simulation(load_scene(ROOT / "scenes" / f"{name}.xml"))
        assert isinstance(sim.controller, MPCController)
        assert sim.controller.settings.motor_lag == 0.0
        assert sim.controller.motor_lag == 0.0


# -------------------------------------------------------------- the attitude loop
def _roll_flight(controller: MPCController, inertia: float, lag: float, roll0: float) -> float:
    """Largest |roll| [rad] over the last second of 4 s from ``roll0``: the loop against the
    exact zero-order-hold plant ``roll'' = torque / I``, ``torque' = (command - torque) / lag``.
    """
    cont = np.zeros((4, 4))
    cont[0, 1], cont[1, 2] = 1.0, 1.0 / inertia
    cont[2, 2], cont[2, 3] = -1.0 / lag, 1.0 / lag
    disc = scipy.linalg.expm(cont * controller.dt)
    A, B = disc[:3, :3], disc[:3, 3]
    x = np.array([roll0, 0.0, 0.0])
    thrust = np.array([controller.airframe.weight])
    ticks = int(round(4.0 / controller.dt))
    last = []
    for k in range(ticks):
        half = 0.5 * x[0]
        state = DroneState(
            pos=np.zeros((1, 3)),
            quat=np.array([[math.cos(half), math.sin(half), 0.0, 0.0]]),
            vel=np.zeros((1, 3)),
            omega=np.array([[x[1], 0.0, 0.0]]),
        )
        wrench = controller.attitude_wrench(state, thrust, np.zeros((1, 3)))
        controller.applied(wrench)
        x = A @ x + B * wrench[0, 1]
        if k >= ticks - int(round(1.0 / controller.dt)):
            last.append(abs(x[0]))
        if not abs(x[0]) < 1.0:
            return float("inf")
    return max(last)


def test_the_lag_destabilises_the_paper_attitude_loop_and_its_model_restores_it() -> None:
    cf2 = _airframe("cf2")
    roll0 = math.radians(2.0)
    plain = MPCController(cf2, MPCSettings(motor_lag=0.0), dt=0.01)
    lagged = MPCController(cf2, MPCSettings(motor_lag=CF2_LAG), dt=0.01)
    # the same loop without the plant's lag settles (the check of the harness)
    assert _roll_flight(MPCController(cf2, dt=0.01), cf2.inertia[0], 1e-4, roll0) < 1e-4 * roll0
    assert _roll_flight(plain, cf2.inertia[0], CF2_LAG, roll0) > roll0  # grows
    assert _roll_flight(lagged, cf2.inertia[0], CF2_LAG, roll0) < 0.01 * roll0


# ----------------------------------------------------------------- in the simulator
def _step_scene(
    tmp_path: Path, airframe: str, physics: str, *, hover: bool = False, **mpc: object
) -> Path:
    """The step scene with ``airframe`` in ``physics`` (``hover``: no step in the first 100 s)."""
    data = yaml.safe_load((ROOT / "scenes" / "step_response.yaml").read_text(encoding="utf-8"))
    data["drones"]["airframe"] = airframe
    if hover:
        data["leader"]["steps"] = [[100.0, 1.0, 0.0, 0.0, 0.0]]
    else:  # the scene's steps 4 s apart instead of 5 s (a shorter test)
        data["leader"]["steps"] = [
            [1 + 4 * k, *row[1:]] for k, row in enumerate(data["leader"]["steps"])
        ]
        data["timing"]["duration"] = 16.0
    data["physics"] = {"preset": physics}
    data["controller"]["mpc"].update(mpc)
    out = tmp_path / f"step_{airframe}_{physics}.yaml"
    out.write_text(yaml.safe_dump(data), encoding="utf-8")
    return out


def test_cf2_flies_the_step_scene_in_realistic_physics(tmp_path: Path) -> None:
    """Diverged in every step before the lag was modelled; now each step settles."""
    from mjswarm.experiments.steps import position_steps

    steps = {r.name: r for r in position_steps(_step_scene(tmp_path, "cf2", "realistic"))}
    for axis in "xyz":
        r = steps[axis]
        assert r.settling_time <= 3.5, (axis, r.settling_time)
        assert r.overshoot <= 5.0, (axis, r.overshoot)
        assert r.steady_state_error <= 5e-3, (axis, r.steady_state_error)
    assert steps["yaw"].settling_time <= 1.5
    assert steps["yaw"].steady_state_error <= 0.1  # [deg]


@pytest.mark.parametrize(("airframe", "physics"), [("paper", "ideal"), ("cf2", "realistic")])
def test_a_constant_push_leaves_no_steady_offset(
    tmp_path: Path, airframe: str, physics: str
) -> None:
    """The incremental model is offset-free: a steady push of 1 m/s^2 is rejected fully.

    The applied input is the previous one plus a move that vanishes only where the
    position error, the velocity and the measured increments all do, so the command
    integrates the error until the push is balanced (here within a few seconds).
    """
    from mjswarm.sim.simulation import Simulation

    scene = load_scene(_step_scene(tmp_path, airframe, physics, hover=True))
    mass = _airframe(airframe).mass
    push = ConstantForce(force=(mass * 1.0, 0.0, 0.0))
    sim = Simulation(scene, forces=[push])
    rec = Recorder(7.0)
    sim.run(7.0, [rec])
    t, err = rec.arrays["time"], rec.arrays["pos"][:, 0] - np.asarray(scene.mission.drones.start[0])
    assert np.abs(err[t <= 1.0, 0]).max() > 0.02  # the push was felt
    assert np.abs(err[t >= 6.0]).max() < 1e-3
