"""Tests of the GPC cascade (mjswarm.control.mpc).

The closed-loop tests fly the shipped airframe in a one-drone MuJoCo model compiled
from ``mjswarm/vehicle/airframes/quadrotor.xml``, the way the simulator does: the controller
runs every
5 ms, the mixer turns its wrench into rotor speeds, and the rotor wrench
(:meth:`Airframe.body_wrench`) is rotated to the world frame and applied through
``xfrc_applied`` at every 1 ms physics step.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest
from scipy.optimize import minimize

from mjswarm.control.gpc import (
    GPC,
    augmented_model,
    double_integrator,
    lagged_double_integrator,
    polynomial_basis,
    prediction_matrices,
)
from mjswarm.control.mpc import MPCController, MPCSettings
from mjswarm.errors import ConfigError
from mjswarm.rotations import euler_to_quat, quat_to_euler, quat_to_mat
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import AIRFRAME_XML, Airframe
from mjswarm.vehicle.mixer import Mixer

CONTROL_DT = 0.005
PHYSICS_DT = 0.001
SUBSTEPS = 5


# ------------------------------------------------------------------ linear models
def random_model(rng: np.random.Generator, n: int, m: int, q: int):
    A = rng.normal(size=(n, n))
    A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    return A, rng.normal(size=(n, m)), rng.normal(size=(q, n))


@pytest.mark.parametrize("seed", range(5))
def test_prediction_matrices_match_step_by_step_simulation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, m, q, Np, Nc = 4, 2, 3, 9, 4
    A, B, C = random_model(rng, n, m, q)
    F, Phi = prediction_matrices(A, B, C, Np=Np, Nc=Nc)
    assert F.shape == (Np * q, n + q) and Phi.shape == (Np * q, Nc * m)

    x_prev, u_prev = rng.normal(size=n), rng.normal(size=m)
    x = A @ x_prev + B @ u_prev + rng.normal(size=n)  # any x(k): a disturbance is fine
    dU = rng.normal(size=(Nc, m))
    x_a = np.concatenate([x - x_prev, C @ x])
    predicted = F @ x_a + Phi @ dU.reshape(-1)

    # the original model, inputs u(k + j) = u(k - 1) + sum of the moves so far
    # (its implied disturbance x(k) - A x(k-1) - B u(k-1) held constant)
    d = x - A @ x_prev - B @ u_prev
    u, xs, ys = u_prev.copy(), x.copy(), []
    for j in range(Np):
        if j < Nc:
            u = u + dU[j]
        xs = A @ xs + B @ u + d
        ys.append(C @ xs)
    np.testing.assert_allclose(predicted, np.concatenate(ys), rtol=1e-10, atol=1e-10)

    # the augmented model itself, step by step
    A_a, B_a, C_a = augmented_model(A, B, C)
    xa, ys_a = x_a.copy(), []
    for j in range(Np):
        xa = A_a @ xa + B_a @ (dU[j] if j < Nc else np.zeros(m))
        ys_a.append(C_a @ xa)
    np.testing.assert_allclose(predicted, np.concatenate(ys_a), rtol=1e-10, atol=1e-10)


def test_prediction_matrices_are_lower_block_triangular() -> None:
    A, B, C = double_integrator(0.1, np.ones(1))
    _, Phi = prediction_matrices(A, B, C, Np=5, Nc=3)
    assert np.all(np.triu(Phi, k=1) == 0.0)
    assert np.all(np.diag(Phi) != 0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"Np": 3, "Nc": 4}, "Nc"),
        ({"Np": 0, "Nc": 0}, "Np"),
        ({"Np": 4.0, "Nc": 2}, "Np"),
    ],
)
def test_prediction_matrices_reject_bad_horizons(kwargs: dict, match: str) -> None:
    A, B, C = double_integrator(0.1, np.ones(1))
    with pytest.raises(ConfigError, match=match):
        prediction_matrices(A, B, C, **kwargs)


def test_prediction_matrices_reject_inconsistent_shapes() -> None:
    with pytest.raises(ConfigError, match="shapes"):
        prediction_matrices(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), Np=3, Nc=1)


def rollout_cost(A, B, C, wy, wu, w, x, x_prev, u_prev, dU_flat, Np, Nc) -> float:
    """The GPC cost by simulating the original model (no prediction matrices)."""
    m, q = B.shape[1], C.shape[0]
    dU = dU_flat.reshape(Nc, m)
    d = x - A @ x_prev - B @ u_prev
    u, xs, cost = u_prev.copy(), x.copy(), 0.0
    for j in range(Np):
        if j < Nc:
            u = u + dU[j]
            cost += dU[j] @ (wu * dU[j])
        xs = A @ xs + B @ u + d
        e = C @ xs - w[j * q : (j + 1) * q]
        cost += e @ (wy * e)
    return float(cost)


@pytest.mark.parametrize("seed", range(4))
def test_gpc_solution_matches_numerical_minimisation(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n, m, q, Np, Nc = 3, 2, 2, 8, 3
    A, B, C = random_model(rng, n, m, q)
    wy, wu = rng.uniform(0.5, 2.0, size=q), rng.uniform(0.5, 2.0, size=m)
    gpc = GPC(A, B, C, Np=Np, Nc=Nc, wy=wy, wu=wu)
    x_prev, x, u_prev = rng.normal(size=n), rng.normal(size=n), rng.normal(size=m)
    w = rng.normal(size=Np * q)
    x_a = np.concatenate([x - x_prev, C @ x])

    def cost(dU: np.ndarray) -> float:
        return rollout_cost(A, B, C, wy, wu, w, x, x_prev, u_prev, dU, Np, Nc)

    def grad(dU: np.ndarray) -> np.ndarray:  # central differences are exact on a quadratic
        h = 1e-3
        eye = np.eye(dU.size) * h
        return np.array([(cost(dU + e) - cost(dU - e)) / (2 * h) for e in eye])

    best = minimize(cost, np.zeros(Nc * m), jac=grad, method="BFGS", options={"gtol": 1e-11})
    dU = gpc.sequence(w, x_a)
    assert dU.shape == (Nc, m)
    np.testing.assert_allclose(dU.reshape(-1), best.x, rtol=1e-6, atol=1e-7)
    assert gpc.cost(w, x_a, dU) == pytest.approx(cost(dU.reshape(-1)), rel=1e-10)
    assert gpc.cost(w, x_a, dU) <= best.fun + 1e-9

    # the first move, alone and in a batch of independent problems
    np.testing.assert_allclose(gpc.move(w[None], x_a[None])[0], dU[0], rtol=1e-12, atol=1e-12)
    ws, xs = rng.normal(size=(6, Np * q)), rng.normal(size=(6, n + q))
    batch = gpc.move(ws, xs)
    singles = np.array([gpc.sequence(ws[i], xs[i])[0] for i in range(6)])
    np.testing.assert_allclose(batch, singles, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gpc.move(ws.reshape(6, Np, q), xs), batch, rtol=0, atol=0)


def test_gpc_rejects_bad_weights_and_singular_cost() -> None:
    A, B, C = double_integrator(0.1, np.ones(2))
    with pytest.raises(ConfigError, match="wy"):
        GPC(A, B, C, Np=4, Nc=2, wy=-1.0)
    with pytest.raises(ConfigError, match="wu"):
        GPC(A, B, C, Np=4, Nc=2, wu=[1.0, float("nan")])
    with pytest.raises(ConfigError, match="wu"):
        GPC(A, B, C, Np=4, Nc=2, wu=[1.0, 1.0, 1.0])
    with pytest.raises(ConfigError, match="positive definite"):
        GPC(A, B, np.zeros_like(C), Np=4, Nc=2, wu=0.0)


def test_polynomial_reference_gain_equals_the_stacked_reference() -> None:
    """``K_w @ basis`` applied to (offset, rate, curvature) is ``K_w`` on the samples."""
    dt, Np, q = 0.01, 30, 3
    A, B, C = lagged_double_integrator(dt, np.array([0.1, 0.1, 0.0]))
    gpc = GPC(A, B, C, Np=Np, Nc=5, wy=1.0, wu=2.0)
    c = np.array([0.3, -1.0, 2.0, 0.5, 0.1, -0.2, 1.0, 0.0, -3.0])
    t = dt * np.arange(1, Np + 1)[:, None]
    w = (c[:3] + c[3:6] * t + c[6:] * t**2 / 2).reshape(-1)
    basis = polynomial_basis(Np, dt, q, 3)
    np.testing.assert_allclose(basis @ c, w, rtol=1e-12)
    np.testing.assert_allclose(gpc.K_w @ basis @ c, gpc.K_w @ w, rtol=1e-10)


def test_lagged_model_without_lag_is_the_double_integrator() -> None:
    A, B, _ = lagged_double_integrator(0.01, np.zeros(1))
    A2, B2, _ = double_integrator(0.01, np.ones(1))
    np.testing.assert_allclose(A[:2, :2], A2)
    np.testing.assert_allclose(B[:2], B2)
    A, B, _ = lagged_double_integrator(0.01, np.array([1e-6]))
    np.testing.assert_allclose(B[:2], B2, rtol=1e-3)


# ------------------------------------------------------------------------- settings
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pos_wu": -1.0}, "pos_wu"),
        ({"att_wy": (1.0, float("nan"), 1.0)}, "att_wy"),
        ({"att_wu": (1.0, 1.0)}, "att_wu"),
        ({"pos_wy": "heavy"}, "pos_wy"),
        ({"pos_horizon": 1.0, "pos_control_horizon": 1.1}, "pos_control_horizon"),
        ({"att_horizon": 0.0}, "att_horizon"),
        ({"yaw_horizon": float("nan")}, "yaw_horizon"),
        ({"pos_control_horizon": True}, "pos_control_horizon"),
        ({"pos_period": 0}, "pos_period"),
        ({"pos_lag": -0.1}, "pos_lag"),
        ({"max_tilt_deg": 95.0}, "max_tilt_deg"),
        ({"max_pos_error": 0.0}, "max_pos_error"),
        ({"min_thrust_ratio": 1.0}, "min_thrust_ratio"),
    ],
)
def test_settings_reject_bad_values(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        MPCSettings(**kwargs)
    assert "\n" not in str(info.value)


def test_settings_from_dict() -> None:
    s = MPCSettings.from_dict({"pos_wu": [10, 10, 5], "att_horizon": 0.3, "max_pos_error": 3})
    assert s.pos_wu == (10.0, 10.0, 5.0)
    assert s.att_horizon == 0.3 and s.max_pos_error == 3
    assert s.yaw_horizon == MPCSettings().yaw_horizon
    hash(s)  # list values were made tuples
    assert MPCSettings.from_dict({}) == MPCSettings()


def test_settings_from_dict_rejects_unknown_keys() -> None:
    with pytest.raises(ConfigError, match="pos_horizon") as info:
        MPCSettings.from_dict({"pos_horizon": 10, "pos_np": 20})
    assert "valid keys" in str(info.value) and "pos_horizon" in str(info.value)
    with pytest.raises(ConfigError, match="mapping"):
        MPCSettings.from_dict([("pos_horizon", 3)])  # type: ignore[arg-type]


def test_module_does_not_import_mujoco() -> None:
    code = "import sys, mjswarm.control.mpc; assert 'mujoco' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_controller_rejects_bad_period() -> None:
    with pytest.raises(ConfigError, match="dt"):
        MPCController(Airframe.default(), dt=0.0)


# ---------------------------------------------------------------- batched controller
def random_states(rng: np.random.Generator, n: int) -> DroneState:
    return DroneState(
        pos=rng.normal(size=(n, 3)),
        quat=euler_to_quat(rng.normal(scale=0.3, size=(n, 3))),
        vel=rng.normal(size=(n, 3)),
        omega=rng.normal(size=(n, 3)),
    )


def random_refs(rng: np.random.Generator, n: int) -> Reference:
    return Reference(
        pos=rng.normal(scale=3.0, size=(n, 3)),
        vel=rng.normal(size=(n, 3)),
        acc=rng.normal(size=(n, 3)),
        yaw=rng.uniform(-np.pi, np.pi, size=n),
        yaw_rate=rng.normal(size=n),
    )


def pick(value, i: int):
    return type(value)(**{k: None if v is None else v[i : i + 1] for k, v in vars(value).items()})


def test_batched_compute_equals_single_drone_computes() -> None:
    rng = np.random.default_rng(7)
    airframe = Airframe.default()
    mixer = Mixer(airframe)
    n = 5
    batch = MPCController(airframe, dt=CONTROL_DT)
    singles = [MPCController(airframe, dt=CONTROL_DT) for _ in range(n)]
    state = random_states(rng, n)
    batch.reset(state)
    for i, c in enumerate(singles):
        c.reset(pick(state, i))
    for _ in range(7):  # odd and even ticks: the position loop runs every other one
        state, ref = random_states(rng, n), random_refs(rng, n)
        wrench = batch.compute(state, ref)
        one_by_one = np.concatenate(
            [c.compute(pick(state, i), pick(ref, i)) for i, c in enumerate(singles)]
        )
        np.testing.assert_allclose(wrench, one_by_one, rtol=1e-12, atol=1e-12)
        _, applied = mixer(wrench)
        batch.applied(applied)
        for i, c in enumerate(singles):
            c.applied(applied[i : i + 1])
    assert np.all(np.isfinite(wrench))


def test_controller_needs_the_same_drone_count() -> None:
    rng = np.random.default_rng(1)
    c = MPCController(Airframe.default(), dt=CONTROL_DT)
    c.compute(random_states(rng, 3), random_refs(rng, 3))
    with pytest.raises(ValueError, match="3 drones"):
        c.compute(random_states(rng, 2), random_refs(rng, 2))


def test_yaw_error_is_wrapped() -> None:
    """Heading -179 deg, reference +179 deg: a 2 deg turn to the right, not 358 to the left."""
    airframe = Airframe.default()

    def yaw_torque(yaw_deg: float, ref_deg: float) -> float:
        quat = euler_to_quat(np.array([[0.0, 0.0, np.deg2rad(yaw_deg)]]))
        zero = np.zeros((1, 3))
        state = DroneState(pos=zero, quat=quat, vel=zero, omega=zero)
        ref = Reference.hold(zero, np.array([np.deg2rad(ref_deg)]))
        return float(MPCController(airframe, dt=CONTROL_DT).compute(state, ref)[0, 3])

    wrapped = yaw_torque(-179.0, 179.0)
    assert wrapped < 0.0
    assert wrapped == pytest.approx(yaw_torque(1.0, -1.0), rel=1e-9)


# ---------------------------------------------------------------- MuJoCo closed loop
@dataclass
class Flight:
    t: np.ndarray  # (T,) [s]
    pos: np.ndarray  # (T, 3) [m]
    euler: np.ndarray  # (T, 3) [rad]
    rotor_speed: np.ndarray  # (T, 4) [rad/s]


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    m = mujoco.MjModel.from_xml_path(str(AIRFRAME_XML))
    m.opt.timestep = PHYSICS_DT
    return m


@pytest.fixture(scope="module")
def airframe(model: mujoco.MjModel) -> Airframe:
    return Airframe.from_model(model, prefix="")


def read_state(data: mujoco.MjData) -> DroneState:
    return DroneState(
        pos=data.qpos[None, 0:3].copy(),
        quat=data.qpos[None, 3:7].copy(),
        vel=data.qvel[None, 0:3].copy(),
        omega=data.qvel[None, 3:6].copy(),  # free joint: angular velocity in the body frame
    )


def fly(
    model: mujoco.MjModel,
    airframe: Airframe,
    controller: MPCController,
    duration: float,
    *,
    ref: Callable[[float], Reference] | None = None,
    attitude: np.ndarray | None = None,
    euler0: tuple[float, float, float] = (0.0, 0.0, 0.0),
    feed_back: str = "applied",
) -> Flight:
    """Fly one drone; ``attitude`` ``(3,)`` drives the attitude loop alone at hover thrust."""
    data = mujoco.MjData(model)
    data.qpos[3:7] = euler_to_quat(np.array(euler0))
    mixer = Mixer(airframe)
    controller.reset(read_state(data))
    steps = int(round(duration / CONTROL_DT))
    out = Flight(np.zeros(steps), np.zeros((steps, 3)), np.zeros((steps, 3)), np.zeros((steps, 4)))
    for k in range(steps):
        state = read_state(data)
        if attitude is not None:
            thrust = np.array([airframe.weight])
            wrench = controller.attitude_wrench(state, thrust, np.asarray(attitude)[None])
        else:
            assert ref is not None
            wrench = controller.compute(state, ref(data.time))
        speed, applied = mixer(wrench)
        controller.applied(applied if feed_back == "applied" else wrench)
        out.t[k], out.pos[k] = data.time, state.pos[0]
        out.euler[k], out.rotor_speed[k] = quat_to_euler(state.quat)[0], speed[0]
        for _ in range(SUBSTEPS):
            body = airframe.body_wrench(speed, data.qvel[None, 3:6])[0]
            rot = quat_to_mat(data.qpos[3:7])
            data.xfrc_applied[1, :3] = rot @ body[:3]
            data.xfrc_applied[1, 3:] = rot @ body[3:]
            mujoco.mj_step(model, data)
    return out


def step_metrics(t: np.ndarray, y: np.ndarray, target: float) -> tuple[float, float, float]:
    """(settling time [s] to the 2 % band, overshoot [%], final error) of a step from 0."""
    err = (y - target) / target
    outside = np.nonzero(np.abs(err) > 0.02)[0]
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] + 1 < t.size:
        settle = float(t[outside[-1] + 1])
    else:
        settle = float("inf")
    return settle, max(0.0, float(err.max())) * 100.0, abs(float(y[-1] - target))


def hold(pos, yaw: float = 0.0) -> Callable[[float], Reference]:
    ref = Reference.hold(np.array([pos], dtype=np.float64), np.array([yaw]))
    return lambda t: ref


@pytest.mark.parametrize(
    ("axis", "deg", "max_settle"),
    [(0, 10.0, 1.0), (1, 10.0, 0.9), (2, 30.0, 2.0)],
    ids=["roll", "pitch", "yaw"],
)
def test_attitude_step(model, airframe, axis: int, deg: float, max_settle: float) -> None:
    target = np.zeros(3)
    target[axis] = np.deg2rad(deg)
    flight = fly(model, airframe, MPCController(airframe, dt=CONTROL_DT), 2.5, attitude=target)
    settle, overshoot, final = step_metrics(flight.t, flight.euler[:, axis], target[axis])
    assert settle <= max_settle
    assert overshoot <= 10.0
    assert final < 0.002 * target[axis]


@pytest.mark.parametrize("axis", [0, 1, 2], ids=["x", "y", "z"])
def test_position_step(model, airframe, axis: int) -> None:
    target = np.zeros(3)
    target[axis] = 1.0
    controller = MPCController(airframe, dt=CONTROL_DT)
    flight = fly(model, airframe, controller, 4.0, ref=hold(target))
    settle, overshoot, final = step_metrics(flight.t, flight.pos[:, axis], 1.0)
    assert settle <= 3.0
    assert overshoot <= 10.0
    assert final < 0.01
    others = [a for a in range(3) if a != axis]
    assert np.abs(flight.pos[:, others]).max() < 0.05


def test_moving_reference_is_tracked_without_lag(model, airframe) -> None:
    """A constant-velocity reference: the error vanishes (feed-forward over the horizon)."""
    v = np.array([1.0, 0.5, 0.2])

    def ramp(t: float) -> Reference:
        return Reference(
            pos=(v * t)[None],
            vel=v[None],
            acc=np.zeros((1, 3)),
            yaw=np.zeros(1),
            yaw_rate=np.zeros(1),
        )

    flight = fly(model, airframe, MPCController(airframe, dt=CONTROL_DT), 4.0, ref=ramp)
    err = np.linalg.norm(flight.pos - v * flight.t[:, None], axis=1)
    assert err[flight.t > 3.0].max() < 0.005


def test_large_step_saturates_rotors_and_still_settles(model, airframe) -> None:
    flight = fly(
        model, airframe, MPCController(airframe, dt=CONTROL_DT), 6.0, ref=hold((10, 0, 10))
    )
    assert np.all(np.isfinite(flight.pos))
    assert flight.rotor_speed.min() >= 0.0
    assert flight.rotor_speed.max() <= airframe.max_rotor_speed * (1 + 1e-12)
    assert np.isclose(flight.rotor_speed.max(), airframe.max_rotor_speed)  # it did saturate
    for axis in (0, 2):
        settle, overshoot, final = step_metrics(flight.t, flight.pos[:, axis], 10.0)
        assert overshoot <= 5.0 and settle <= 5.0 and final < 0.01


def test_applied_feedback_prevents_windup_of_the_attitude_loop(model, airframe) -> None:
    """A 60 deg roll step saturates the rotors; told what was applied, the loop recovers."""
    target = np.array([np.deg2rad(60.0), 0.0, 0.0])
    results = {}
    for feed_back in ("applied", "desired"):
        controller = MPCController(airframe, dt=CONTROL_DT)
        flight = fly(model, airframe, controller, 2.0, attitude=target, feed_back=feed_back)
        assert flight.rotor_speed.min() >= 0.0
        assert flight.rotor_speed.max() <= airframe.max_rotor_speed * (1 + 1e-12)
        results[feed_back] = step_metrics(flight.t, flight.euler[:, 0], target[0])
    assert np.isclose(flight.rotor_speed.min(), 0.0)  # saturated
    settle, overshoot, final = results["applied"]
    assert settle < 1.0 and overshoot < 10.0 and final < 1e-3
    assert results["desired"][1] > 3 * max(overshoot, 10.0)  # wound up


def test_applied_feedback_prevents_windup_of_the_position_loop(model, airframe) -> None:
    """A 10 m climb with no carrot asks for more thrust than the rotors give."""
    settings = MPCSettings(max_pos_error=float("inf"))
    results = {}
    for feed_back in ("applied", "desired"):
        controller = MPCController(airframe, settings, dt=CONTROL_DT)
        flight = fly(model, airframe, controller, 6.0, ref=hold((0, 0, 10)), feed_back=feed_back)
        assert flight.rotor_speed.max() <= airframe.max_rotor_speed * (1 + 1e-12)
        results[feed_back] = step_metrics(flight.t, flight.pos[:, 2], 10.0)
    settle, overshoot, _ = results["applied"]
    assert overshoot < 5.0 and settle < 3.0
    assert results["desired"][1] > 4 * overshoot + 20.0
    assert results["desired"][0] > settle + 1.0


@pytest.mark.parametrize(
    "euler0",
    [(np.pi / 4, 0.0, 0.0), (0.0, np.pi / 4, 0.0), (np.pi / 4, -np.pi / 4, 1.0)],
    ids=["roll45", "pitch45", "both45_yawed"],
)
def test_recovers_from_45_degree_tilt(model, airframe, euler0) -> None:
    controller = MPCController(airframe, dt=CONTROL_DT)
    flight = fly(model, airframe, controller, 5.0, ref=hold((0, 0, 0)), euler0=euler0)
    assert np.all(np.isfinite(flight.pos)) and np.all(np.isfinite(flight.euler))
    assert flight.rotor_speed.min() >= 0.0
    assert flight.rotor_speed.max() <= airframe.max_rotor_speed * (1 + 1e-12)
    assert np.abs(flight.euler[-1]).max() < np.deg2rad(1.0)
    assert np.linalg.norm(flight.pos[-1]) < 0.02


def _heading_run(tilt_heading: str | None, safety: bool) -> tuple[np.ndarray, np.ndarray]:
    """One drone turned 90 deg from its reference heading (yaw 0) is asked to fly +x.

    Returns the displacement after 0.4 s and the yaw then [rad]."""
    from mjswarm.scene.builder import build_scene
    from mjswarm.scene.mission import mission_from_dict
    from mjswarm.sim.simulation import Simulation

    mpc: dict = {} if tilt_heading is None else {"tilt_heading": tilt_heading}
    mission = {
        "name": "heading",
        "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
        "drones": {"start": [[0.0, 0.0, 5.0]]},
        "planner": {"type": "none"},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": [10.0, 0.0, 5.0]},
        "controller": {"type": "mpc", "mpc": mpc},
        "safety": {"enabled": safety},
    }
    sim = Simulation(build_scene(mission_from_dict(mission)))
    sim.reset(start_yaw=np.array([np.pi / 2]))
    sim.run(0.4)
    from mjswarm.rotations import quat_to_euler

    state = sim.drone_state()
    yaw = quat_to_euler(state.quat)[0, 2]
    return state.pos[0] - np.array([0.0, 0.0, 5.0]), np.array(yaw)


def test_the_tilt_at_the_measured_heading_flies_where_the_command_asks() -> None:
    """With the yaw 90 deg off its reference, the paper's cascade (the tilt computed at the
    reference's heading) accelerates the drone sideways; at the measured heading it goes
    where it is asked (+x). The paper airframe's yaw torque is small: after 0.4 s the yaw
    is still far from 0, so the two differ."""
    moved_ref, yaw = _heading_run("reference", safety=False)
    moved_meas, _ = _heading_run("measured", safety=False)
    assert abs(float(yaw)) > np.deg2rad(45)  # still turned
    assert abs(moved_ref[1]) > 2.0 * abs(moved_ref[0]) and abs(moved_ref[1]) > 0.05  # sideways
    assert moved_meas[0] > 0.05 and abs(moved_meas[1]) < 0.2 * moved_meas[0]  # straight on
    # the default follows the safety filter: on -> measured, off -> reference
    np.testing.assert_array_equal(_heading_run(None, safety=False)[0], moved_ref)
    on, _ = _heading_run(None, safety=True)
    assert on[0] > 0.05 and abs(on[1]) < 0.2 * on[0]
