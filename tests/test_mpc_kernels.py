"""The compiled MPC tick (mjswarm.kernels.mpc) against a NumPy reference written here.

The reference is the cascade's per-tick arithmetic as NumPy evaluates it (matrix
products, ``einsum``, NumPy's ``atan2``/``asin``), on the controller's own gains (solved
at construction; their values are tested in test_mpc.py). On x86-64 with OpenBLAS the
compiled tick equals it bit for bit for two or more drones; every drone's row is the same
whatever the number of rows (a batch stacks its worlds' drones as rows).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from mjswarm.control.base import TiltLimit, acceleration_to_attitude, govern_speed
from mjswarm.control.mpc import MPCController, euler_rates
from mjswarm.control.settings import MPCSettings
from mjswarm.rotations import euler_to_quat, quat_to_euler, quat_to_mat, wrap_angle
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe


# ------------------------------------------------------------------ the reference
def _rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    sr, cr = np.sin(euler[:, 0]), np.cos(euler[:, 0])
    cp = np.maximum(np.cos(euler[:, 1]), 1e-3)
    tp = np.sin(euler[:, 1]) / cp
    p, q, r = omega.T
    s = q * sr + r * cr
    return np.stack([p + s * tp, q * cr - r * sr, s / cp], axis=1)


def _thrust_dir(euler: np.ndarray) -> np.ndarray:
    (sr, sp, sy), (cr, cp, cy) = np.sin(euler).T, np.cos(euler).T
    return np.stack([cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp], axis=1)


def _govern(acc: np.ndarray, vel: np.ndarray, vmax: float, rate: float) -> np.ndarray:
    speed = np.sqrt(np.einsum("ij,ij->i", vel, vel))
    along = np.einsum("ij,ij->i", acc, vel) / np.maximum(speed, 1e-9)
    excess = along - rate * (vmax - speed)
    cut = np.where((excess > 0) & (speed > 1e-9), excess / np.maximum(speed, 1e-9), 0.0)
    return acc - cut[:, None] * vel


def _tilt(acc: np.ndarray, yaw: np.ndarray, af: Airframe, lim: TiltLimit) -> tuple:
    g = af.gravity
    fz = np.maximum(acc[:, 2] + g, lim.min_thrust_ratio * g)
    norm_xy = np.hypot(acc[:, 0], acc[:, 1])
    cap = np.tan(lim.max_tilt) * fz
    scale = np.where(norm_xy > cap, cap / np.maximum(norm_xy, 1e-12), 1.0)
    fx, fy = acc[:, 0] * scale, acc[:, 1] * scale
    c, s = np.cos(yaw), np.sin(yaw)
    bx, by = c * fx + s * fy, -s * fx + c * fy
    norm = np.sqrt(bx**2 + by**2 + fz**2)
    return af.mass * norm, np.arctan2(-by, np.hypot(bx, fz)), np.arctan2(bx, fz)


class _Reference:
    """The cascade's tick in NumPy, on the gains of ``c`` (a controller never ticked)."""

    def __init__(self, c: MPCController, state: DroneState) -> None:
        n = state.n
        self.c, self.tick = c, 0
        self.acc_model, self.chain = np.zeros((n, 3)), np.zeros((n, c._n_pos - 6))
        self.x_prev = self._x(state)
        self.euler_prev = quat_to_euler(state.quat)
        self.rate_prev = _rates(self.euler_prev, state.omega)
        self.acc_cmd, self.acc_prev, self.torque_prev = (np.zeros((n, 3)) for _ in range(3))
        self.thrust_dir = quat_to_mat(state.quat)[:, :, 2]  # body +z, as at a reset
        self.alpha, self.alpha_prev = np.zeros((n, 3)), np.zeros((n, 3))

    def _x(self, state: DroneState) -> np.ndarray:
        own = self.chain if self.c.motor_lag > 0 else self.acc_model
        return np.concatenate([state.pos, state.vel, own], axis=1)

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        c, s = self.c, self.c.settings
        if self.tick % c.pos_every == 0:
            if self.tick > 0:
                if c.motor_lag > 0:
                    self.chain = self.chain @ c._chain_A + self.acc_prev @ c._chain_B
                    self.acc_model = self.chain @ c._chain_acc
                else:
                    self.acc_model = c._lag_keep * self.acc_model + c._lag_gain * self.acc_prev
            x = self._x(state)
            err = ref.pos - state.pos
            length = np.sqrt(np.einsum("ij,ij->i", err, err))[:, None]
            err = err * np.minimum(1.0, s.max_pos_error / np.maximum(length, 1e-12))
            z = np.concatenate([err, ref.vel, ref.acc], axis=1)
            du = z @ c._pos_ref_gain.T - (x - self.x_prev) @ c._pos_dx_gain.T
            acc = self.acc_prev + du
            if s.max_speed is not None:
                ahead = state.vel + s.speed_lead * self.acc_model
                acc = _govern(acc, ahead, s.max_speed, s.speed_rate)
            self.acc_cmd, self.x_prev = acc, x
        euler = quat_to_euler(state.quat)
        heading = euler[:, 2] if s.tilt_heading == "measured" else ref.yaw
        thrust, roll, pitch = _tilt(self.acc_cmd, heading, c.airframe, c.limit)
        rate = _rates(euler, state.omega)
        euler_ref = np.stack([roll, pitch, ref.yaw], axis=1)
        err = euler_ref - euler
        err[:, 2] = wrap_angle(err[:, 2])
        rate_ref = np.zeros_like(err)
        rate_ref[:, 2] = ref.yaw_rate
        dx = [wrap_angle(euler - self.euler_prev), rate - self.rate_prev]
        if c.motor_lag > 0:
            if self.tick > 0:
                self.alpha = c._alpha_keep * self.alpha + c._alpha_gain * self.torque_prev
            dx.append(self.alpha - self.alpha_prev)
            self.alpha_prev = self.alpha
        z = np.concatenate([err, rate_ref], axis=1)
        torque = self.torque_prev + z @ c._att_ref_gain.T - np.concatenate(dx, 1) @ c._att_dx_gain.T
        self.euler_prev, self.rate_prev = euler, rate
        self.thrust_dir = _thrust_dir(np.stack([roll, pitch, heading], axis=1))
        self.tick += 1
        return np.concatenate([thrust[:, None], torque], axis=1)

    def applied(self, wrench: np.ndarray) -> None:
        self.torque_prev = wrench[:, 1:4].copy()
        grav = np.array([0.0, 0.0, self.c.airframe.gravity])
        self.acc_prev = (wrench[:, 0:1] / self.c.airframe.mass) * self.thrust_dir - grav


# ------------------------------------------------------------------------ flights
def _states(n: int, ticks: int, seed: int) -> list[tuple[DroneState, Reference]]:
    """Random states near hover and references a few metres away, ``ticks`` of them."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(ticks):
        euler = rng.normal(scale=[0.2, 0.2, 2.0], size=(n, 3))
        state = DroneState(
            pos=rng.normal(scale=2.0, size=(n, 3)),
            vel=rng.normal(scale=1.5, size=(n, 3)),
            quat=euler_to_quat(euler),
            omega=rng.normal(scale=0.5, size=(n, 3)),
        )
        ref = Reference(
            pos=rng.normal(scale=3.0, size=(n, 3)),
            vel=rng.normal(size=(n, 3)),
            acc=rng.normal(scale=0.5, size=(n, 3)),
            yaw=rng.uniform(-4.0, 4.0, size=n),
            yaw_rate=rng.normal(scale=0.3, size=n),
        )
        out.append((state, ref))
    return out


def _rows(states: list, rows: slice) -> list[tuple[DroneState, Reference]]:
    def cut(obj: Any) -> Any:
        arrays = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
        return dataclasses.replace(obj, **{k: v[rows] for k, v in arrays.items() if v is not None})

    return [(cut(s), cut(r)) for s, r in states]


def _fly(c: MPCController, states: list, reference: _Reference | None = None) -> np.ndarray:
    out = []
    for state, ref in states:
        wrench = c.compute(state, ref)
        out.append(wrench)
        c.applied(wrench * 0.97)  # a little below the demand, as a saturating mixer gives
        if reference is not None:
            np.testing.assert_array_equal(wrench, reference.compute(state, ref))
            reference.applied(wrench * 0.97)
    return np.stack(out)


SETTINGS: dict[str, dict[str, Any]] = {
    "paper": {},
    "governor": {"max_speed": 2.0},
    "lag": {"motor_lag": 0.05, "max_speed": 2.0},
    "measured": {"tilt_heading": "measured", "max_speed": 1.5},
    "measured_lag": {"tilt_heading": "measured", "motor_lag": 0.02},
}


@pytest.mark.parametrize("name", SETTINGS)
def test_the_compiled_tick_equals_the_numpy_reference(name: str) -> None:
    airframe = Airframe.default()
    # a 5 ms tick under the 10 ms position loop: ticks with and without its period
    c = MPCController(airframe, MPCSettings(**SETTINGS[name]), dt=0.005)
    states = _states(6, 40, seed=3)
    c.reset(states[0][0])
    _fly(c, states, _Reference(c, states[0][0]))


@pytest.mark.parametrize("name", ["governor", "lag"])
def test_each_drone_flies_the_same_whatever_the_rows_beside_it(name: str) -> None:
    airframe = Airframe.default()
    states = _states(6, 30, seed=5)
    together = _fly(MPCController(airframe, MPCSettings(**SETTINGS[name]), dt=0.005), states)
    for rows in (slice(0, 1), slice(1, 4), slice(4, 6)):
        alone = MPCController(airframe, MPCSettings(**SETTINGS[name]), dt=0.005)
        np.testing.assert_array_equal(_fly(alone, _rows(states, rows)), together[:, rows])


def test_the_wrappers_equal_the_reference() -> None:
    rng = np.random.default_rng(11)
    airframe, limit = Airframe.default(), TiltLimit()
    acc = rng.normal(scale=6.0, size=(50, 3))
    vel = rng.normal(scale=3.0, size=(50, 3))
    vel[:3] = 0.0  # standing still: nothing to govern
    yaw = rng.uniform(-7.0, 7.0, size=50)
    np.testing.assert_array_equal(govern_speed(acc, vel, 2.5, 1.5), _govern(acc, vel, 2.5, 1.5))
    for got, want in zip(
        acceleration_to_attitude(acc, yaw, airframe, limit),
        _tilt(acc, yaw, airframe, limit),
        strict=True,
    ):
        np.testing.assert_array_equal(got, want)
    euler = rng.normal(scale=[0.3, 0.3, 2.0], size=(50, 3))
    euler[0, 1] = np.pi / 2  # cos(pitch) kept at 1e-3
    omega = rng.normal(size=(50, 3))
    np.testing.assert_array_equal(euler_rates(euler, omega), _rates(euler, omega))


def test_a_nan_state_gives_a_nan_wrench_not_an_error() -> None:
    c = MPCController(Airframe.default(), MPCSettings(max_speed=2.0), dt=0.01)
    ((state, ref),) = _states(2, 1, seed=1)
    c.reset(state)
    pos = state.pos.copy()
    pos[0, 0] = np.nan
    wrench = c.compute(dataclasses.replace(state, pos=pos), ref)
    assert np.isnan(wrench[0]).any() and np.isfinite(wrench[1]).all()
