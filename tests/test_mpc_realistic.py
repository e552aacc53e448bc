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
from mjswarm.control.mpc import (
    MPCController,
    closed_tilt_loop,
    lagged_rotation,
    lagged_vertical,
    mean_delay,
)
from mjswarm.control.settings import MPCSettings, linear_drag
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


def test_lagged_vertical_is_the_hand_derived_response() -> None:
    """From rest under a held u: a = u (1 - e^(-t/T)), and v' = a - D v gives
    v = u / D (1 - e^(-D t)) - u (e^(-t/T) - e^(-D t)) / (D - 1/T)."""
    dt, T, D, u = 0.01, 0.145, 0.4664, 0.7
    A, B, C = lagged_vertical(dt, T, D)
    x = np.zeros(3)
    for k in range(1, 301):
        x = A @ x + B[:, 0] * u
        t = k * dt
        acc = u * (1.0 - math.exp(-t / T))
        vel = u / D * (1.0 - math.exp(-D * t)) - u * (math.exp(-t / T) - math.exp(-D * t)) / (
            D - 1.0 / T
        )
        np.testing.assert_allclose(x[1:], [vel, acc], rtol=1e-9)
    assert C @ x == pytest.approx(x[0])
    # without drag: the one-lag model of the paper's position loop
    A0, B0, _ = lagged_vertical(dt, T)
    A3, B3, _ = lagged_double_integrator(dt, np.array([T]))
    np.testing.assert_allclose(A0, A3, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(B0, B3, rtol=1e-12, atol=1e-15)
    with pytest.raises(ConfigError, match="lag > 0"):
        lagged_vertical(dt, 0.0)


def test_mean_delay_of_a_sampled_lag_is_its_time_constant() -> None:
    """A first-order lag held at dt: sum_k e^(-k dt / T) dt - dt / 2 = dt / (1 - e^(-dt/T))
    - dt / 2 = T + dt^2 / (12 T) + ..."""
    dt, T = 0.01, 0.145
    e = math.exp(-dt / T)
    delay = mean_delay(np.array([[e]]), np.array([[1.0 - e]]), np.array([[1.0]]), dt)
    assert delay == pytest.approx(dt / (1.0 - e) - dt / 2, rel=1e-12)
    assert delay == pytest.approx(T + dt * dt / (12 * T), rel=1e-5)


@pytest.mark.parametrize("steps", [1, 2])
def test_closed_tilt_loop_is_the_attitude_loop_it_models(steps: int) -> None:
    """The model's tilt and position are the MPC's own roll loop flown against the exact
    zero-order-hold plant ``y'' = g roll - D y'``, ``roll'' = torque / I``, ``torque' =
    (command - torque) / T``, the roll reference ``u / g`` (the axis' sign aside: a roll
    moves the drone along -y): the loop is linear in a pure roll, so they agree to
    rounding at every position-loop period of 2 s."""
    cf2 = _airframe("cf2")
    dt, drag, g, u = 0.01, 0.2, cf2.gravity, 0.3  # u: the commanded acceleration [m/s^2]
    ctrl = MPCController(cf2, MPCSettings(motor_lag=CF2_LAG), dt=dt)
    inertia = cf2.inertia[0]
    A, B, _ = closed_tilt_loop(
        dt,
        steps,
        inertia=inertia,
        lag=CF2_LAG,
        ref_gain=float(ctrl._att_ref_gain[0, 0]),
        dx_gain=ctrl._att_dx_gain[0, [0, 3, 6]],
        drag=drag,
        gravity=g,
    )
    cont = np.zeros((6, 6))  # (y, y', roll, roll', alpha; torque)
    cont[0, 1], cont[1, 1], cont[1, 2] = 1.0, -drag, g
    cont[2, 3], cont[3, 4] = 1.0, 1.0
    cont[4, 4], cont[4, 5] = -1.0 / CF2_LAG, 1.0 / (CF2_LAG * inertia)
    disc = scipy.linalg.expm(cont * dt)
    plant = np.zeros(5)
    model = np.zeros(9)
    thrust = np.array([cf2.weight])
    ref = u / g
    for k in range(200):
        if k % steps == 0:
            model = A @ model + B[:, 0] * u
        half = 0.5 * plant[2]
        state = DroneState(
            pos=np.zeros((1, 3)),
            quat=np.array([[math.cos(half), math.sin(half), 0.0, 0.0]]),
            vel=np.zeros((1, 3)),
            omega=np.array([[plant[3], 0.0, 0.0]]),
        )
        wrench = ctrl.attitude_wrench(state, thrust, np.array([[ref, 0.0, 0.0]]))
        ctrl.applied(wrench)
        plant = disc[:5, :5] @ plant + disc[:5, 5] * wrench[0, 1]
        if (k + 1) % steps == 0:
            np.testing.assert_allclose(plant[:3], model[:3], rtol=1e-8, atol=1e-14)
    # the tilt carried the drone along: about u / D (1 - e^(-D (t - 0.3 s))) = 0.43 m/s
    assert plant[1] == pytest.approx(u / drag * (1 - math.exp(-drag * 1.7)), rel=0.03)


def test_linear_drag_is_the_slope_of_the_aerodynamics_at_hover() -> None:
    """Horizontally 4 w_h k_d / m (cf2: 4 x 1515.9 x 9.1785e-7 / 0.027 = 0.2061 1/s); vertically
    the slope of the axial inflow's thrust loss, measured on the aerodynamics itself."""
    from mjswarm.vehicle.aero import axial_thrust_change

    cf2 = _airframe("cf2")
    rate = linear_drag(cf2)
    assert rate[0] == rate[1] == pytest.approx(4 * cf2.hover_rotor_speed * 9.1785e-7 / 0.027)
    assert rate[0] == pytest.approx(0.2061, abs=1e-4)
    for name in ("cf2", "paper", "x2"):
        af = _airframe(name)
        w = np.full((1, 4), af.hover_rotor_speed)
        two_rho_a = 2 * 1.225 * math.pi * af.prop_radius**2
        climb = 1e-4
        loss = axial_thrust_change(
            w, np.full((1, 4), climb), af.thrust_coeff, af.rotor_drag[1], two_rho_a
        )
        assert linear_drag(af)[2] == pytest.approx(-loss.sum() / climb / af.mass, rel=1e-3)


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
    # the drag: the rotors' where the physics has them, else none; an explicit value kept
    assert auto.for_physics(physics_settings("ideal"), cf2).drag == (0.0, 0.0, 0.0)
    assert auto.for_physics(physics_settings("realistic"), cf2).drag == linear_drag(cf2)
    no_rotor_drag = physics_settings("realistic", aero={"rotor_drag": False})
    assert auto.for_physics(no_rotor_drag, cf2).drag == (0.0, 0.0, 0.0)
    thin = physics_settings("realistic", aero={"air_density": 0.6})
    assert auto.for_physics(thin, cf2).drag == linear_drag(cf2, 0.6)
    assert MPCSettings(drag=0.5).for_physics(physics_settings("realistic"), cf2).drag == (0.5,) * 3


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf"), "0.1", True])
def test_motor_lag_rejects_bad_values(value: object) -> None:
    with pytest.raises(ConfigError, match="motor_lag"):
        MPCSettings(motor_lag=value)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "value", [-0.1, float("nan"), [0.1, 0.2], [0.1, -0.1, 0.1], "x", True, [0.1, True, 0.1]]
)
def test_drag_rejects_bad_values(value: object) -> None:
    with pytest.raises(ConfigError, match="drag"):
        MPCSettings(drag=value)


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
    """The step scene with ``airframe`` in ``physics``, calm air (``hover``: no step in the
    first 100 s)."""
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
    if physics == "realistic":  # the claims are about still air: the preset's turbulence off
        data["physics"]["wind"] = {"turbulence": {"sigma": 0.0}}
    data["controller"]["mpc"].update(mpc)
    out = tmp_path / f"step_{airframe}_{physics}.yaml"
    out.write_text(yaml.safe_dump(data), encoding="utf-8")
    return out


# measured on this scene (still air): cf2 x 2.15 s (its first step, while the drone still
# recovers from the rotors' spin-up at the start), y 2.05 s, z 1.74 s, overshoot at most
# 0.98 %, steady-state error at most 0.8 mm, yaw 1.16 s; paper 1.71, 1.72, 1.57 s, 0.88 %,
# 0.8 mm, yaw 0.95 s (before the closed attitude loop and the drag went into the position
# model: cf2 2.9 s and 2.9 % (x, y), 2.8 s and 4.2 % (z); paper 1.8 s and 1.8 %)
@pytest.mark.parametrize(
    ("airframe", "settle", "overshoot", "yaw"), [("cf2", 2.4, 1.5, 1.3), ("paper", 1.9, 1.2, 1.1)]
)
def test_the_step_scene_in_realistic_physics(
    tmp_path: Path, airframe: str, settle: float, overshoot: float, yaw: float
) -> None:
    """The Crazyflie diverged in every step before the lag was modelled; now each step
    settles, and the paper's airframe keeps the ideal physics' bounds (2 s, 1 %)."""
    from mjswarm.experiments.steps import position_steps

    steps = {r.name: r for r in position_steps(_step_scene(tmp_path, airframe, "realistic"))}
    for axis in "xyz":
        r = steps[axis]
        assert r.settling_time <= settle, (axis, r.settling_time)
        assert r.overshoot <= overshoot, (axis, r.overshoot)
        assert r.steady_state_error <= 2e-3, (axis, r.steady_state_error)
    assert steps["yaw"].settling_time <= yaw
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
