"""Rotor dynamics: the first-order lag against its closed form, in isolation and in flight.

Hand numbers: a step from rest to ``w_c`` reaches ``w_c (1 - e^-1) = 0.63212 w_c`` after one
time constant; with ``tau_up = 0.0125 s`` (the paper airframe's default) and the 2 ms
physics step of the paper's missions that is 6.25 steps, so the test uses tau = 0.02 s
(10 steps) where one time constant is a whole number of steps, and checks the
spin-down constant (0.025 s) the same way.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.scene.mission import mission_from_dict
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.motors import Motors
from mjswarm.vehicle.physics import physics_settings

E63 = 1.0 - math.exp(-1.0)  # 0.632120...


def test_step_reaches_63_percent_at_one_time_constant() -> None:
    af = Airframe.default()
    dt = 0.002
    m = Motors(af, 3, dt, tau_up=0.02, tau_down=0.04)
    command = np.full((3, 4), 600.0)
    for _ in range(10):  # 10 x 2 ms = one tau_up
        m.step(command)
    assert m.speed == pytest.approx(np.full((3, 4), 600.0 * E63), rel=0.02)
    assert m.speed[0, 0] == pytest.approx(600.0 * E63, rel=1e-12)  # exact discretisation
    # spin-down from 600 to 100 rad/s: 63 % of the way after tau_down = 20 steps
    m.reset(600.0)
    low = np.full((3, 4), 100.0)
    for _ in range(20):
        m.step(low)
    assert m.speed[0, 0] == pytest.approx(600.0 - 500.0 * E63, rel=0.02)


def test_actual_speed_saturates_at_w_max_and_zero() -> None:
    af = Airframe.default()
    m = Motors(af, 1, 0.002)
    for _ in range(500):
        m.step(np.full((1, 4), 5000.0))
    assert np.all(m.speed <= af.max_rotor_speed)
    assert m.speed[0, 0] == pytest.approx(af.max_rotor_speed)
    for _ in range(5):
        m.step(np.full((1, 4), -1000.0))
    assert np.all(m.speed >= 0.0)


def test_default_time_constants_are_the_airframes() -> None:
    af = Airframe.default()
    m = Motors(af, 1, 0.001)
    assert (m.tau_up, m.tau_down) == (0.0125, 0.025)
    with pytest.raises(ConfigError, match="time_constant_up"):
        Motors(af, 1, 0.001, tau_up=0.0)


def _one_drone(physics: dict) -> dict:
    return {
        "name": "motor_step",
        "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 40]},
        "drones": {"start": [[0, 0, 20]]},
        "formation": {"offsets": [[0, 0, 0]]},
        "target": {"pos": [0, 0, 20]},
        "physics": {"contacts": False, **physics},
    }


def test_in_flight_actual_speeds_lag_and_are_recorded() -> None:
    """A run starts in flight, its rotors at hover speed ``w_h = sqrt(m g / (4 c_T))``; over
    each tick (5 substeps of 2 ms = 10 ms) a rotor goes from ``w`` to
    ``w_c + (w - w_c) exp(-0.01 / tau)`` under the tick's command ``w_c`` (``tau`` 0.0125 s
    up, 0.025 s down: the approach is monotonic, so one ``tau`` holds for the tick)."""
    from mjswarm.io.record import Recorder
    from mjswarm.scene.builder import build_scene
    from mjswarm.sim.simulation import Simulation

    mission = _one_drone({"motors": {"enabled": True}})
    mission["target"] = {"pos": [2.0, 0.0, 21.0]}  # a move, so that the commands change
    scene = build_scene(mission_from_dict(mission))
    sim = Simulation(scene)
    rec = Recorder(1.0)
    sim.run(0.3, [rec])
    a = rec.arrays
    af = sim.airframe
    hover = math.sqrt(af.mass * af.gravity / (4.0 * af.thrust_coeff))
    actual, cmd = a["rotor_speed_actual"], a["rotor_speed"]
    assert actual[0] == pytest.approx(np.full((1, 4), hover), rel=1e-12)
    w, c = actual[:-1], cmd[:-1]
    tau = np.where(c > w, 0.0125, 0.025)
    want = c + (w - c) * np.exp(-0.01 / tau)
    assert actual[1:] == pytest.approx(want, rel=1e-9)
    assert np.abs(c - w).max() > 5.0  # the rotors really lagged their commands [rad/s]
    # the ideal physics records no actual speeds (they are the commanded ones)
    ideal = Simulation(build_scene(mission_from_dict(_one_drone({}))))
    rec2 = Recorder(1.0)
    ideal.run(0.02, [rec2])
    assert "rotor_speed_actual" not in rec2.arrays


def test_mission_keys_are_checked() -> None:
    assert physics_settings("realistic").motors.enabled
    assert not physics_settings("ideal").motors.enabled
    assert not physics_settings("realistic", {"enabled": False}).motors.enabled
    with pytest.raises(ConfigError, match="physics.motors.time_constant_up"):
        physics_settings("ideal", {"time_constant_up": -1})
    with pytest.raises(ConfigError, match="physics.motors.tau: unknown key"):
        physics_settings("ideal", {"tau": 0.1})
    with pytest.raises(ConfigError, match="finite"):
        physics_settings("ideal", {"time_constant_down": float("nan")})
    with pytest.raises(ConfigError, match="physics.preset"):
        mission_from_dict(_one_drone({"preset": "wild"}))


def test_cli_physics_flag_records_actual_speeds(tmp_path, monkeypatch) -> None:
    from pathlib import Path

    from mjswarm.cli import main
    from mjswarm.io.record import load_recording

    monkeypatch.chdir(tmp_path)
    scene = Path(__file__).resolve().parent.parent / "scenes" / "square_static.xml"
    assert (
        main(
            [
                "sim",
                str(scene),
                "--physics",
                "realistic",
                "--duration",
                "0.1",
                "--out",
                "r.npz",
                "-q",
            ]
        )
        == 0
    )
    rec = load_recording("r.npz")
    actual, command = rec["rotor_speed_actual"], rec["rotor_speed"]
    assert actual.shape == command.shape == (11, 4, 4)
    hover = 503.0760014737196  # sqrt(3.23 * 9.81 / (4 * 3.13e-5)): the paper airframe [rad/s]
    assert actual[0] == pytest.approx(np.full((4, 4), hover), rel=1e-12)  # starts in flight
    assert np.all(actual <= 711.3)
    assert rec.meta["physics"]["preset"] == "realistic"
    assert main(["sim", str(scene), "--duration", "0.1", "--out", "i.npz", "-q"]) == 0
    ideal = load_recording("i.npz")
    assert "rotor_speed_actual" not in ideal.arrays
    assert ideal.meta["physics"]["preset"] == "ideal"
