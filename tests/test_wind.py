"""Wind: Dryden turbulence's spectrum and variance, gusts, seeding, per-drone streams.

Dryden (MIL-F-8785C) one-sided spectra with T = L / V, integrating to sigma^2:
Phi_u = sigma^2 (2T/pi) / (1 + (T w)^2); Phi_v = Phi_w = sigma^2 (T/pi)(1 + 3 (T w)^2) /
(1 + (T w)^2)^2. Test case: sigma = 1 m/s, L = 10 m, V = 5 m/s (T = 2 s), a decade of
frequency from 0.5 to 5 rad/s, 10 ms steps (Nyquist 314 rad/s, aliasing below 0.1 %).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.signal import welch

from mjswarm.errors import ConfigError
from mjswarm.vehicle.wind import Wind, WindSettings, dryden_psd, mil_length_scales

DT = 0.01


def _series(wind: Wind, steps: int) -> np.ndarray:
    out = np.empty((steps, wind.n, 3))
    for k in range(steps):
        out[k] = wind.step(k * DT)
    return out


def test_dryden_power_spectrum_matches_the_analytic_over_a_decade() -> None:
    s = WindSettings(turbulence={"sigma": 1.0, "length_scales": [10, 10, 10], "airspeed": 5.0})
    wind = Wind(s, 64, DT, seed=3)
    out = _series(wind, 2**14)
    freq, psd = welch(out, fs=1 / DT, nperseg=2048, axis=0)
    psd = psd.mean(axis=1) / (2 * math.pi)  # per rad/s, averaged over 64 drones
    omega = 2 * math.pi * freq
    band = (omega >= 0.5) & (omega <= 5.0)
    assert band.sum() >= 10
    for j, axis in enumerate("uvw"):
        want = dryden_psd(omega[band], 1.0, 10.0, 5.0, axis)
        ratio = psd[band, j] / want
        assert np.all(np.abs(ratio - 1.0) < 0.2), (axis, ratio.min(), ratio.max())
    # and the variance is sigma^2
    assert out.var(axis=(0, 1)) == pytest.approx([1.0, 1.0, 1.0], rel=0.05)


def test_the_analytic_spectra_integrate_to_sigma_squared() -> None:
    omega = np.linspace(0, 2000, 2_000_001)
    for axis in "uvw":
        area = trapezoid(dryden_psd(omega, 2.0, 10.0, 5.0, axis), omega)
        assert area == pytest.approx(4.0, rel=2e-3)


def test_turbulence_is_seeded_and_independent_per_drone() -> None:
    s = WindSettings(mean=(2.0, 0, 0), turbulence={"sigma": [1.0, 0.5, 0.25]})
    a = _series(Wind(s, 4, DT, seed=7), 3000)
    b = _series(Wind(s, 4, DT, seed=7), 3000)
    c = _series(Wind(s, 4, DT, seed=8), 3000)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # drones decorrelated from each other
    corr = np.corrcoef(a[:, 0, 2], a[:, 1, 2])[0, 1]
    assert abs(corr) < 0.2
    # reset replays the same stream
    w = Wind(s, 4, DT, seed=7)
    first = _series(w, 10)
    w.reset()
    np.testing.assert_array_equal(_series(w, 10), first)


def test_mean_and_one_minus_cosine_gust() -> None:
    s = WindSettings(
        mean=(1.0, 0.0, 0.0), gusts=({"start": 2.0, "duration": 4.0, "amplitude": [0, 6, 0]},)
    )
    w = Wind(s, 2, DT, seed=0)
    assert w.step(1.0) == pytest.approx(np.array([[1.0, 0, 0]] * 2))
    assert w.step(4.0) == pytest.approx(np.array([[1.0, 6.0, 0]] * 2))  # peak mid-gust
    assert w.step(3.0)[0, 1] == pytest.approx(3.0)  # 6/2 (1 - cos(pi/2))
    assert w.step(6.5)[0, 1] == 0.0


def test_mil_length_scales() -> None:
    """At 20 m (65.6 ft): L_w = 20 m, L_u = 65.6 / (0.177 + 0.000823 * 65.6)^1.2 ft = 116.1 m."""
    lu, lv, lw = mil_length_scales(20.0)
    assert lw == pytest.approx(20.0)
    assert lu == lv == pytest.approx(116.1, rel=2e-3)


def test_wind_keys_are_checked() -> None:
    with pytest.raises(ConfigError, match="sigma"):
        WindSettings(turbulence={"sigma": -1.0})
    with pytest.raises(ConfigError, match="turbulence.scale: unknown key"):
        WindSettings(turbulence={"scale": 3})
    with pytest.raises(ConfigError, match=r"gusts\[0\]"):
        WindSettings(gusts=({"start": 1.0},))
    with pytest.raises(ConfigError, match="duration"):
        WindSettings(gusts=({"start": 1.0, "duration": 0, "amplitude": [1, 0, 0]},))
    with pytest.raises(ConfigError, match="finite"):
        WindSettings(mean=(float("nan"), 0, 0))


def test_a_turbulent_flight_replays_from_its_seed() -> None:
    from mjswarm.scene.builder import build_scene
    from mjswarm.scene.mission import mission_from_dict
    from mjswarm.sim.simulation import Simulation

    mission = mission_from_dict(
        {
            "name": "gusty",
            "seed": 4,
            "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 40]},
            "drones": {"start": [[0, 0, 20], [3, 0, 20]]},
            "formation": {"offsets": [[0, 0, 0], [3, 0, 0]]},
            "target": {"pos": [0, 0, 20]},
            "physics": {"preset": "realistic", "wind": {"turbulence": {"sigma": 2.0}}},
        }
    )
    scene = build_scene(mission)
    runs = []
    for seed in (None, None, 5):
        sim = Simulation(scene, seed=seed)
        sim.run(0.3)
        runs.append(sim.drone_state().pos)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    # and the turbulence moved the drones off their hover
    assert np.abs(runs[0] - [[0, 0, 20], [3, 0, 20]]).max() > 1e-4


def test_the_turbulence_option_sets_sigma_and_keeps_the_rest_of_the_wind(tmp_path, cli_rc) -> None:
    import json

    from mjswarm.experiments.runs import prepare

    mission = tmp_path / "windy.yaml"
    mission.write_text(
        "name: windy\ntiming: {duration: 1.0, dt_physics: 0.002, control_hz: 100}\n"
        "arena: {lower: [-20, -20, 0], upper: [20, 20, 40]}\n"
        "drones: {start: [[0, 0, 20]]}\nformation: {offsets: [[0, 0, 0]]}\n"
        "target: {pos: [0, 0, 20]}\n"
        "physics: {preset: realistic, wind: {mean: [1.0, 0.0, 0.0]}}\n",
        encoding="utf-8",
    )
    wind = prepare(mission, physics="realistic", turbulence=1.5).mission.physics.aero.wind
    assert wind.turbulence.sigma == (1.5, 1.5, 1.5)
    assert wind.mean == (1.0, 0.0, 0.0)
    # from the command line, flown: the turbulence moves the drone off the calm run's path
    # (no --turbulence: the preset's 1 m/s); the recording's meta holds the wind flown
    from mjswarm.io.record import load_recording

    paths = {}
    for sigma in ("0", "1.5", None):
        out, met = tmp_path / f"run{sigma}.npz", tmp_path / f"m{sigma}.json"
        argv = ["sim", mission, "--physics", "realistic"]
        argv += [] if sigma is None else ["--turbulence", sigma]
        assert cli_rc(*argv, "--out", out, "--metrics", met, "-q") == 0
        rec = load_recording(out)
        paths[sigma] = rec["pos"][:, 0]
        flown = rec.meta["physics"]["wind"]
        assert flown["turbulence"]["sigma"] == [float(sigma or 1.0)] * 3
        assert flown["mean"] == [1.0, 0.0, 0.0]
        assert json.loads(met.read_text())["duration"] == pytest.approx(1.0)
    assert np.abs(paths["1.5"] - paths["0"]).max() > 5e-3
    assert np.abs(paths[None] - paths["0"]).max() > 1e-3
    # the wind acts through the aerodynamics: refused in the ideal physics, exit code 2
    assert cli_rc("sim", mission, "--physics", "ideal", "--turbulence", "1", "-q") == 2


# ------------------------------------------------------------- the presets' wind
def test_the_realistic_preset_flies_in_dryden_turbulence_of_1_m_s() -> None:
    """``realistic``: sigma 1 m/s on every axis, MIL-F-8785C scales at 20 m (h = 65.6 ft:
    L_u = L_v = h / (0.177 + 0.000823 h)^1.2 = 380.6 ft = 116.0 m, L_w = 20 m), carried at
    1 m/s in still air; ``ideal``: no aerodynamics, no wind."""
    from mjswarm.vehicle.physics import PRESET_TURBULENCE, physics_settings

    assert PRESET_TURBULENCE == {"ideal": 0.0, "realistic": 1.0}
    assert physics_settings("ideal").aero is None
    aero = physics_settings("realistic").aero
    assert aero is not None
    assert aero.wind.turbulence.sigma == (1.0, 1.0, 1.0)
    assert aero.wind.mean == (0.0, 0.0, 0.0) and aero.wind.gusts == ()
    wind = Wind(aero.wind, n=200, dt=0.002, seed=3)
    np.testing.assert_allclose(wind.length_scales, [116.0, 116.0, 20.0], rtol=1e-3)
    assert wind.airspeed == 1.0
    # started from the stationary distribution: 200 drones x 3 axes of N(0, 1) (the
    # sample std of 600 draws is within 0.2 of 1 with probability 1 - 1e-12)
    v = wind.step(0.0)
    assert np.std(v) == pytest.approx(1.0, abs=0.2)


def test_the_missions_wind_and_the_command_line_win_over_the_preset() -> None:
    """Key by key: the mission's turbulence.sigma (0: calm) wins over the preset's, its
    mean, gusts and other turbulence keys are kept; ``--turbulence`` wins over both."""
    from mjswarm.scene.mission import mission_from_dict, with_physics
    from mjswarm.vehicle.physics import physics_settings

    def wind(**raw: object) -> WindSettings:
        aero = physics_settings("realistic", wind=raw).aero
        assert aero is not None
        return aero.wind

    assert wind(turbulence={"sigma": 0.5}).turbulence.sigma == (0.5, 0.5, 0.5)
    assert wind(turbulence={"sigma": 0}).calm
    gust = {"start": 1.0, "duration": 2.0, "amplitude": [0, 3, 0]}
    kept = wind(mean=[2, 0, 0], gusts=[gust], turbulence={"altitude": 50.0})
    assert kept.mean == (2.0, 0.0, 0.0) and len(kept.gusts) == 1
    assert kept.turbulence.sigma == (1.0, 1.0, 1.0) and kept.turbulence.altitude == 50.0
    # no term feels the air: the preset's turbulence is dropped, the mission's refused
    off = dict.fromkeys(("body_drag", "rotor_drag", "translational_lift", "downwash"), False)
    assert physics_settings("realistic", aero={**off, "ground_effect": False}).aero is None
    assert physics_settings("realistic", aero=off).aero.wind.calm  # type: ignore[union-attr]
    with pytest.raises(ConfigError, match="physics.wind: only ground_effect"):
        physics_settings("realistic", aero=off, wind={"turbulence": {"sigma": 1.0}})
    # the command line's --turbulence over the mission's and the preset's; ideal is calm
    mission = mission_from_dict(
        {
            "name": "windy",
            "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 40]},
            "drones": {"start": [[0, 0, 20]]},
            "formation": {"offsets": [[0, 0, 0]]},
            "target": {"pos": [0, 0, 20]},
            "physics": {"preset": "realistic", "wind": {"turbulence": {"sigma": 0.5}}},
        }
    )
    for sigma, expected in ((None, 0.5), (2.0, 2.0), (0.0, 0.0)):
        aero = with_physics(mission, turbulence=sigma).physics.aero
        assert aero is not None and aero.wind.turbulence.sigma == (expected,) * 3
    plain = dataclasses.replace(mission, source={**mission.source, "physics": {}})
    preset = with_physics(plain, "realistic").physics.aero
    assert preset is not None and preset.wind.turbulence.sigma == (1.0,) * 3
    assert with_physics(plain, "ideal").physics.aero is None
