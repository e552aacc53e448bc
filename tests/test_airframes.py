"""The shipped airframes (``drones.airframe: paper | cf2 | x2``) against hand-derived numbers.

Hand numbers (g = 9.81 m/s^2):

- cf2: Foerster's k_f = 3.16e-10 N/rpm^2 in rad/s is 3.16e-10 (60 / 2 pi)^2 = 2.8816e-8 N s^2;
  hover w_h = sqrt(0.027 g / (4 c_T)) = 1515.90 rad/s; thrust-to-weight 2.25.
- x2: c_T = 0.11 rho D^4 / (4 pi^2) = 1.5598e-5 N s^2 (D = 0.26 m); w_h = sqrt(1.325 g /
  (4 c_T)) = 456.43 rad/s; the most thrust per rotor c_T w_max^2 = 13 N (Menagerie's range).
- paper: w_h = sqrt(3.23 g / (4 3.13e-5)) = 503.08 rad/s.

Flight bounds, against the paper airframe's step responses (docs/results.md "Step
responses": x, y, z settle in 1.80, 1.81, 1.60 s with <= 0.7 % overshoot, yaw 30 deg in
0.85 s): every airframe settles each 1 m step within 2.0 s, overshoots <= 1 %, keeps a
steady-state error <= 1 mm, and the yaw step within 1.0 s.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from mjswarm.cli.main import main
from mjswarm.control.mpc import MPCController
from mjswarm.errors import ConfigError
from mjswarm.experiments.steps import position_steps
from mjswarm.io.record import Recorder
from mjswarm.rotations import quat_to_euler
from mjswarm.scene.builder import load_scene
from mjswarm.scene.mission import load_mission
from mjswarm.sim.simulation import Simulation
from mjswarm.vehicle.airframe import AIRFRAMES, PAPER_INERTIA, Airframe, apf_defaults

ROOT = Path(__file__).resolve().parent.parent
G = 9.81

#: name -> (mass [kg], inertia [kg m^2], hover rotor speed by hand [rad/s], T/W)
HAND = {
    "paper": (3.23, (0.11, 0.19, 0.30), 503.08, 2.0),
    "cf2": (0.027, (2.3951e-5, 2.3951e-5, 3.2347e-5), 1515.90, 2.25),
    "x2": (1.325, (0.036652, 0.025412, 0.060528), 456.43, 4.0),
}


def _bare(name: str) -> tuple[mujoco.MjModel, Airframe]:
    model = mujoco.MjModel.from_xml_path(str(AIRFRAMES.get(name)))
    return model, Airframe.from_model(model, prefix="")


@pytest.mark.parametrize("name", sorted(HAND))
def test_airframe_loads_with_its_sources_numbers(name: str) -> None:
    mass, inertia, w_hover, thrust_to_weight = HAND[name]
    model, af = _bare(name)
    assert af.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(af.inertia, inertia, rtol=1e-12)
    assert af.hover_rotor_speed == pytest.approx(w_hover, abs=0.01)
    assert af.hover_rotor_speed == pytest.approx(
        math.sqrt(mass * G / (4 * af.thrust_coeff)), rel=1e-12
    )
    # hover: every rotor at w_h gives m g up and no torque
    u = af.allocation @ np.full(4, af.hover_rotor_speed**2)
    assert u[0] == pytest.approx(mass * G, rel=1e-12)
    np.testing.assert_allclose(u[1:], 0.0, atol=1e-12 * mass * G)
    assert af.max_thrust / af.weight == pytest.approx(thrust_to_weight, rel=2e-3)
    # thrust, roll, pitch and yaw are independent (full-rank allocation)
    assert np.linalg.matrix_rank(af.allocation / np.abs(af.allocation).max(axis=1)[:, None]) == 4
    # the drone's one collision geom covers the rotor discs; visual geoms are mass-less
    # and never collide
    geoms = [model.geom(i) for i in range(model.ngeom)]
    colliding = [g for g in geoms if g.contype[0] or g.conaffinity[0]]
    assert [g.name for g in colliding] == ["collision"]
    assert af.collision_radius >= af.arm_length + af.prop_radius
    assert float(colliding[0].size[0]) == pytest.approx(af.collision_radius)
    assert model.body_mass[1] == pytest.approx(mass)  # the geoms add no mass
    rotor_dist = np.linalg.norm(af.rotor_pos[:, :2], axis=1)
    np.testing.assert_allclose(rotor_dist, af.arm_length, rtol=1e-3)


def test_cf2_coefficients_are_foersters_in_rad_per_s() -> None:
    _, af = _bare("cf2")
    rpm2 = (60.0 / (2.0 * math.pi)) ** 2  # (rad/s)^2 per rpm^2
    assert af.thrust_coeff == pytest.approx(3.16e-10 * rpm2, rel=1e-4)
    assert af.drag_coeff == pytest.approx(7.94e-12 * rpm2, rel=1e-4)
    assert af.motor_tau_up == af.motor_tau_down == pytest.approx(1 / 6.89, rel=1e-2)


def test_x2_thrust_range_and_yaw_ratio_are_menageries() -> None:
    _, af = _bare("x2")
    assert af.thrust_coeff * af.max_rotor_speed**2 == pytest.approx(13.0, rel=1e-3)
    assert af.drag_coeff / af.thrust_coeff == pytest.approx(0.0201, rel=1e-4)
    assert af.thrust_coeff == pytest.approx(0.11 * 1.225 * 0.26**4 / (4 * math.pi**2), rel=1e-4)


@pytest.mark.parametrize("name", sorted(HAND))
def test_torque_gives_angular_acceleration_tau_over_inertia(name: str) -> None:
    """A body torque about each axis, in MuJoCo, accelerates the body at tau / I."""
    model, af = _bare(name)
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    for axis in range(3):
        tau = 1e-3 * af.inertia[axis]  # 1e-3 rad/s^2 expected
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[3 + axis] = tau
        mujoco.mj_forward(model, data)
        expected = np.zeros(3)
        expected[axis] = tau / af.inertia[axis]
        np.testing.assert_allclose(data.qacc[3:6], expected, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(data.qacc[0:3], 0.0, atol=1e-15)


def test_cf2_rotor_differential_torques_by_hand() -> None:
    """Rotors 3 and 4 (left, y = +0.0325 m) faster by d(w^2): roll torque 2 c_T 0.0325 d."""
    _, af = _bare("cf2")
    w2 = np.full(4, af.hover_rotor_speed**2)
    d = 1e5
    w2[[2, 3]] += d
    u = af.allocation @ w2
    assert u[1] == pytest.approx(2 * af.thrust_coeff * 0.0325 * d, rel=1e-12)
    assert u[2] == pytest.approx(0.0, abs=1e-18)
    # rotor 3 (spin -1) and rotor 4 (+1): no yaw
    assert u[3] == pytest.approx(0.0, abs=1e-18)


def test_mpc_attitude_gains_scale_with_inertia() -> None:
    """The torque gains are the paper airframe's times I / I_paper, per axis; x1 on the paper's."""
    _, paper = _bare("paper")
    np.testing.assert_array_equal(paper.inertia, PAPER_INERTIA)  # the scale is exactly 1
    base = MPCController(paper, dt=0.01)
    for name in ("cf2", "x2"):
        _, af = _bare(name)
        ctrl = MPCController(af, dt=0.01)
        ratio = (af.inertia / PAPER_INERTIA)[:, None]
        np.testing.assert_allclose(ctrl._att_ref_gain, base._att_ref_gain * ratio, rtol=1e-8)
        np.testing.assert_allclose(ctrl._att_dx_gain, base._att_dx_gain * ratio, rtol=1e-8)


def _mission(tmp_path: Path, source: str, airframe: str, **changes: object) -> Path:
    data = yaml.safe_load((ROOT / "scenes" / source).read_text())
    data["drones"]["airframe"] = airframe
    data.update(changes)
    path = tmp_path / f"{airframe}_{source}"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("name", ["cf2", "x2"])
def test_step_scene_settles_within_the_paper_airframes_bounds(name: str, tmp_path: Path) -> None:
    steps = {s.name: s for s in position_steps(_mission(tmp_path, "step_response.yaml", name))}
    assert set(steps) == {"x", "y", "z", "yaw"}
    for axis in "xyz":
        s = steps[axis]
        assert s.settling_time <= 2.0, s
        assert s.overshoot <= 1.0, s
        assert s.steady_state_error <= 1e-3, s
    assert steps["yaw"].settling_time <= 1.0
    assert steps["yaw"].overshoot <= 1.0


def test_cf2_holds_its_heading_in_hover(tmp_path: Path) -> None:
    """A Crazyflie-sized drone once drifted to -99 deg yaw in 5 s of hover."""
    path = _mission(
        tmp_path,
        "step_response.yaml",
        "cf2",
        leader={"path": "hover"},
        timing={"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
    )
    sim = Simulation(load_scene(path))
    rec = Recorder(5.0)
    sim.run(5.0, [rec])
    yaw = np.rad2deg(quat_to_euler(rec.arrays["quat"][:, 0])[:, 2])
    assert np.abs(yaw).max() < 0.01
    drift = rec.arrays["pos"][:, 0] - np.array([0.0, 0.0, 5.0])
    assert np.abs(drift).max() < 1e-3


@pytest.mark.parametrize(("name", "scale"), [("cf2", 0.2), ("x2", 1.0)])
def test_four_drone_formation_flies(name: str, scale: float, tmp_path: Path) -> None:
    """Leader and three followers on the S path at 2 m/s; cf2 at a fifth of the spacing."""
    s = scale
    path = _mission(
        tmp_path,
        "formation_s_path.yaml",
        name,
        drones={
            "leader": 0,
            "airframe": name,
            "start": [[0, 0, 10], [-4.5 * s, 3 * s, 10], [-4 * s, -4.5 * s, 10], [-8 * s, s, 10]],
        },
        formation={"offsets": [[0, 0, 0], [-4 * s, 4 * s, 0], [-4 * s, -4 * s, 0], [-8 * s, 0, 0]]},
    )
    out = tmp_path / "m.json"
    assert main(["sim", str(path), "--duration", "20", "--metrics", str(out), "-q"]) == 0
    m = json.loads(out.read_text())
    assert m["collisions"]["total"] == 0
    assert m["crashes"] == [] and m["failure_reasons"] == []
    assert m["min_inter_agent_distance"] >= 2 * m["drone_radius"]
    for row in m["slot_error"]["per_follower"]:
        assert row["rms"] <= 0.05 * s, row
        assert row["max"] <= 0.1 * s, row


def test_cf2_apf_defaults_and_mission_overrides(tmp_path: Path) -> None:
    assert apf_defaults("paper") == {}
    # cf2.xml gives the floor's reach; the rest is the paper's scaled to its radius
    assert apf_defaults("cf2") == {"floor_influence": 0.3}
    plain = load_mission(_mission(tmp_path, "step_response.yaml", "cf2"))
    assert plain.apf_settings.margin == 0.06 and plain.apf_settings.agent_influence == 0.3
    given = load_mission(
        _mission(tmp_path, "step_response.yaml", "cf2", apf={"field": "off", "margin": 0.2})
    )
    assert given.apf_settings.margin == 0.2  # the mission's own key wins
    assert given.apf_settings.agent_influence == 0.3


def test_unknown_airframe_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="airframe"):
        load_mission(_mission(tmp_path, "step_response.yaml", "cf3"))


def test_step_script_refuses_an_unknown_airframe(capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("step_script", ROOT / "scripts/step_response.py")
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    with pytest.raises(SystemExit) as exc:
        script.main(["--airframe", "cf3"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "unknown airframe 'cf3'" in err and "Traceback" not in err
