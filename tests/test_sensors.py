"""Sensors (IMU, position fixes) and the error-state Kalman filter the controllers fly on.

Hand-derived references:

- an IMU bias that walks with density ``sigma_w`` has, from zero, the spread
  ``sigma_w sqrt(t)`` at time ``t``; white noise of density ``sigma_n`` sampled every ``dt``
  has the per-sample spread ``sigma_n / sqrt(dt)``;
- a drone at rest fused with position fixes of spread ``r`` every ``T``, its accelerometer
  of density ``sigma``: on the vertical axis the filter is the two-state ``[p, v]`` filter of
  ``Phi = [[1, T], [0, 1]]``, ``Q = sigma^2 [[T^3/3, T^2/2], [T^2/2, T]]``, ``H = [1, 0]``,
  ``R = r^2``; its steady-state covariance is the discrete algebraic Riccati equation's
  (solved here by SciPy, independently of the filter's code);
- a fix ``L`` seconds late, taken as though it measured at its arrival, puts a drone flying
  at ``v`` behind by ``v L`` once the filter has settled (the fixes say it is there).
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import yaml

from mjswarm.errors import ConfigError, RecordingError
from mjswarm.io.metrics import compute_metrics
from mjswarm.io.record import Recorder, load_recording
from mjswarm.scene.builder import build_scene, load_scene
from mjswarm.scene.mission import mission_from_dict
from mjswarm.sim.simulation import Simulation
from mjswarm.state import DroneState
from mjswarm.vehicle.estimator import Onboard
from mjswarm.vehicle.physics import physics_settings
from mjswarm.vehicle.sensors import Imu, ImuSettings, SensorSettings, sensor_settings

ROOT = Path(__file__).resolve().parent.parent
HEXAGON = ROOT / "scenes" / "hexagon_static.xml"
TINY = ROOT / "tests" / "data" / "tiny.yaml"
G = np.array([0.0, 0.0, -9.81])

#: noise-free sensors: the estimate must be the truth
ZERO = {
    "imu": {"accel_noise": 0, "accel_bias_walk": 0, "gyro_noise": 0, "gyro_bias_walk": 0},
    "fix": {"pos_std": 0, "vel_std": 0, "att_std": 0, "latency": 0},
}


def _rest(n: int, vel: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> DroneState:
    return DroneState(
        pos=np.zeros((n, 3)),
        quat=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
        vel=np.tile(np.asarray(vel, dtype=np.float64), (n, 1)),
        omega=np.zeros((n, 3)),
    )


def _with_sensors(scene_path: Path, sensors: dict, **kwargs) -> Simulation:
    scene = load_scene(scene_path)
    mission = dataclasses.replace(scene.mission, physics=physics_settings("ideal", sensors=sensors))
    return Simulation(dataclasses.replace(scene, mission=mission), **kwargs)


# ------------------------------------------------------------------ settings
@pytest.mark.parametrize(
    ("raw", "words"),
    [
        ({"imu": {"accel_noise": -1}}, "physics.sensors.imu.accel_noise: must be >= 0"),
        ({"imu": {"gyro_bias_walk": -0.1}}, "physics.sensors.imu.gyro_bias_walk: must be >= 0"),
        ({"fix": {"rate_hz": 0}}, "physics.sensors.fix.rate_hz: must be > 0"),
        ({"fix": {"rate_hz": -5}}, "physics.sensors.fix.rate_hz: must be > 0"),
        ({"fix": {"latency": -0.01}}, "physics.sensors.fix.latency: must be >= 0"),
        ({"fix": {"pos_std": -1}}, "physics.sensors.fix.pos_std: must be >= 0"),
        ({"fix": {"att_std": "big"}}, "physics.sensors.fix.att_std: expected a number"),
        ({"noise": 1}, "physics.sensors.noise: unknown key"),
        ({"imu": {"accel_density": 1}}, "physics.sensors.imu.accel_density: unknown key"),
        ({"fix": {"delay": 0.1}}, "physics.sensors.fix.delay: unknown key"),
        ({"enabled": "yes"}, "physics.sensors.enabled: expected true or false"),
        ({"imu": [1, 2]}, "physics.sensors.imu: expected a mapping"),
    ],
)
def test_bad_settings_are_one_line_config_errors(raw: dict, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        physics_settings("ideal", sensors=raw)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_settings_from_a_mission_file_and_off_by_default() -> None:
    src = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    assert not mission_from_dict(copy.deepcopy(src), origin="t").physics.sensors.enabled
    src["physics"] = {"sensors": {"fix": {"rate_hz": 50, "latency": 0.04}}}
    s = mission_from_dict(src, origin="t").physics.sensors
    assert s.enabled and s.fix.rate_hz == 50.0 and s.fix.latency == 0.04
    assert s.imu == ImuSettings()
    assert not sensor_settings({"enabled": False}).enabled
    assert sensor_settings(True) == SensorSettings(enabled=True)
    assert not sensor_settings(False).enabled
    # the paper's scenes: no sensors, no estimate, no estimate in the recording
    sim = Simulation(load_scene(HEXAGON))
    assert sim.onboard is None and sim.estimate() is None
    rec = Recorder(0.02)
    sim.run(0.02, [rec])
    assert not any(k.startswith("est_") for k in rec.arrays)


@pytest.mark.parametrize(
    ("fix", "words"),
    [
        ({"rate_hz": 30}, "1 / rate_hz = 0.0333333 s is not a whole number of physics steps"),
        ({"rate_hz": 1000}, "faster than the physics"),
        ({"latency": 0.003}, "latency = 0.003 s is not a whole number of physics steps"),
    ],
)
def test_rates_and_latency_must_fit_the_physics_step(fix: dict, words: str) -> None:
    with pytest.raises(ConfigError, match=words):
        Onboard(sensor_settings({"fix": fix}), 2, 0.002, 0, gravity=G)


# ------------------------------------------------------------------ the IMU
def test_bias_random_walk_grows_as_sigma_sqrt_t() -> None:
    """4,000 drones x 3 axes: the spread of the bias at t is sigma_w sqrt(t) (within 4 %,
    about 3 standard errors of a spread from 12,000 samples), the white noise's per sample
    sigma_n / sqrt(dt)."""
    dt, n, sigma_w, sigma_n = 1e-3, 4000, 2e-3, 0.01
    settings = ImuSettings(
        accel_noise=sigma_n, accel_bias_walk=0, gyro_noise=0, gyro_bias_walk=sigma_w
    )
    imu = Imu(settings, n, dt, seed=3)
    zero = np.zeros((n, 3))
    spreads = {}
    for k in range(1, 1001):
        accel, gyro = imu.sample(zero, zero)
        if k in (250, 1000):
            spreads[k * dt] = float(imu.gyro_bias.std())
    assert float(np.abs(imu.gyro_bias.mean())) < 4 * sigma_w / np.sqrt(3 * n)
    for t, spread in spreads.items():
        assert spread == pytest.approx(sigma_w * np.sqrt(t), rel=0.04)
    assert float(accel.std()) == pytest.approx(sigma_n / np.sqrt(dt), rel=0.04)
    assert np.all(imu.accel_bias == 0.0)  # no walk asked for


# ------------------------------------------------------------- the estimate
def test_noise_free_sensors_give_the_truth_over_a_flight() -> None:
    """Noise-free and on time, the filter's propagation is MuJoCo's Euler step: the estimate
    is the true state to rounding at every tick of a formation flight."""
    sim = _with_sensors(HEXAGON, ZERO)
    assert sim.onboard is not None
    worst = 0.0
    for _ in range(150):
        sim.step()
        est, truth = sim.estimate(), sim.drone_state()
        assert est is not None
        for a, b in zip(
            (est.pos, est.vel, est.quat, est.omega), (truth.pos, truth.vel, truth.quat, truth.omega)
        ):
            worst = max(worst, float(np.abs(a - b).max()))
    assert worst < 1e-9
    assert float(np.abs(sim.drone_state().vel).max()) > 0.5  # it did fly


def test_hover_error_matches_the_filters_covariance() -> None:
    """400 drones at rest, accelerometer density 0.02 m/s^2/sqrt(Hz), fixes of 1 cm at 50 Hz.

    The filter's vertical posterior variance is the Riccati equation's (1e-5); the spread of
    its actual errors over the drones is the filter's own prediction within 10 % on every
    axis (sampling error of the spread: about 2 %).
    """
    n, dt, sigma, r, rate = 400, 1e-3, 0.02, 0.01, 50.0
    settings = sensor_settings(
        {
            "imu": {
                "accel_noise": sigma,
                "accel_bias_walk": 0,
                "gyro_noise": 0,
                "gyro_bias_walk": 0,
            },
            "fix": {"rate_hz": rate, "pos_std": r, "att_std": 1e-3, "latency": 0},
        }
    )
    board = Onboard(settings, n, dt, seed=1, gravity=G)
    truth = _rest(n)
    board.reset(truth)
    rot = np.repeat(np.eye(3)[None], n, axis=0)
    period = board.fixes.period
    errors = []
    for _ in range(3000):
        board.after_step(rot, truth.vel, truth.pos, truth.quat, truth.vel, truth.omega)
        if board.steps % period == 0 and board.steps * dt > 1.0:
            errors.append(board.estimate().pos - truth.pos)
    cov = board.estimator.cov
    t = 1.0 / rate
    phi = np.array([[1.0, t], [0.0, 1.0]])
    q = sigma**2 * np.array([[t**3 / 3, t**2 / 2], [t**2 / 2, t]])
    h = np.array([[1.0, 0.0]])
    prior = scipy.linalg.solve_discrete_are(phi.T, h.T, q, np.array([[r * r]]))
    post = prior - prior @ h.T @ h @ prior / (prior[0, 0] + r * r)
    assert cov[:, 2, 2] == pytest.approx(post[0, 0], rel=1e-5)
    assert cov[:, 5, 5] == pytest.approx(post[1, 1], rel=1e-5)
    spread = np.sqrt(np.mean(np.square(errors), axis=(0, 1)))
    predicted = np.sqrt(cov[0, [0, 1, 2], [0, 1, 2]])
    np.testing.assert_allclose(spread, predicted, rtol=0.10)
    assert np.sqrt(post[0, 0]) < r  # fusing the IMU beats a single fix


@pytest.mark.parametrize("compensate", [False, True])
def test_late_fixes_lag_unless_compensated(compensate: bool) -> None:
    """Drones flying at 2 m/s with fixes 50 ms late: taken at their arrival they hold the
    estimate v L = 0.1 m behind; fused at their instant, the estimate is on the truth."""
    n, dt, speed, latency = 20, 1e-3, 2.0, 0.05
    settings = sensor_settings(
        {
            "imu": {
                "accel_noise": 0.01,
                "accel_bias_walk": 0,
                "gyro_noise": 0,
                "gyro_bias_walk": 0,
            },
            "fix": {"rate_hz": 100, "pos_std": 0.002, "att_std": 1e-3, "latency": latency},
            "compensate_latency": compensate,
        }
    )
    board = Onboard(settings, n, dt, seed=2, gravity=G)
    truth = _rest(n, vel=(speed, 0.0, 0.0))
    board.reset(truth)
    rot = np.repeat(np.eye(3)[None], n, axis=0)
    pos = truth.pos.copy()
    lag = []
    for k in range(3000):
        pos = pos + dt * truth.vel
        board.after_step(rot, truth.vel, pos, truth.quat, truth.vel, truth.omega)
        if k * dt > 2.0:
            lag.append(pos[:, 0] - board.estimate().pos[:, 0])
    mean_lag = float(np.mean(lag))
    if compensate:
        assert abs(mean_lag) < 0.003
    else:
        assert mean_lag == pytest.approx(speed * latency, rel=0.1)


def test_same_seed_same_run_other_seed_other_noise() -> None:
    sensors = {"imu": {"accel_bias": 0.05, "gyro_bias": 0.002}}

    def fly(seed: int) -> tuple[np.ndarray, np.ndarray]:
        sim = _with_sensors(HEXAGON, sensors, seed=seed)
        for _ in range(40):
            sim.step()
        est = sim.estimate()
        assert est is not None
        return est.pos, sim.drone_state().pos

    a, b, c = fly(4), fly(4), fly(5)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    assert float(np.abs(a[0] - a[1]).max()) > 0.0  # the estimate is not the truth


def test_a_mission_flown_on_the_estimate_succeeds(tmp_path: Path) -> None:
    """The test mission (three drones, a moving and a static obstacle, a target 11 m away)
    flown on fixes of 2 cm at 50 Hz, 20 ms late, and biased IMUs: it succeeds, the estimate
    stays within a few fix spreads of the truth, and the recording holds both. (20 s: at
    10 s a follower is still 1.6 m from its slot after the obstacle, on the truth too.)"""
    src = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    src["timing"]["duration"] = 20.0
    src["controller"] = {"type": "mpc"}
    src["physics"] = {
        "sensors": {
            "imu": {"accel_bias": 0.05, "gyro_bias": 0.005},
            "fix": {"rate_hz": 50, "pos_std": 0.02, "att_std": 0.01, "latency": 0.02},
        }
    }
    scene = build_scene(mission_from_dict(src, origin="tiny with sensors"))
    assert scene.mission.physics.sensors != SensorSettings()
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene)
    sim.run(scene.mission.timing.duration, [rec])
    recording = rec.recording()
    metrics = compute_metrics(recording)
    assert metrics["success"], metrics["failure_reasons"]
    err = np.linalg.norm(recording["est_pos"] - recording["pos"], axis=-1)
    assert float(np.sqrt(np.mean(err**2))) < 0.03
    assert float(err.max()) < 0.1
    assert recording["est_quat"].shape == recording["quat"].shape
    # saved and read back, the estimate's keys are checked like the others
    rec.save(tmp_path / "run.npz")
    loaded = load_recording(tmp_path / "run.npz")
    np.testing.assert_array_equal(loaded["est_pos"], recording["est_pos"])
    arrays = dict(loaded.arrays)
    del arrays["est_vel"]
    np.savez(tmp_path / "partial.npz", **arrays)
    with pytest.raises(RecordingError, match="has 'est_pos' but not 'est_vel'"):
        load_recording(tmp_path / "partial.npz")
