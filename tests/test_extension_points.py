"""The library's rooms: registries, the per-substep force interface, hooks' read-only view.

Forces are tested against physics: with the rotors off, a constant force that cancels the
weight holds a drone still, one that adds a horizontal push accelerates it at F / m, and a
body torque spins it at tau / I.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mjswarm
from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.scene.mission import mission_from_dict
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.forces import ConstantForce, ForceContext, SubstepState

ROOT = Path(__file__).resolve().parent.parent


class _RotorsOff:
    """A controller that asks for no wrench at all (rotors stopped)."""

    def reset(self, state: DroneState) -> None:
        del state

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        return np.zeros((state.n, 4))

    def applied(self, wrench: np.ndarray) -> None:
        del wrench


def _one_drone(**extra: object) -> dict[str, object]:
    mission: dict[str, object] = {
        "name": "free_body",
        "timing": {"duration": 1.0, "dt_physics": 0.001, "control_hz": 100},
        "arena": {"lower": [-50, -50, 0], "upper": [50, 50, 50]},
        "drones": {"start": [[0.0, 0.0, 20.0]]},
        "leader": {"path": "hover"},
        "physics": {"contacts": False},
    }
    mission.update(extra)
    return mission


def _scene(**extra: object) -> mjswarm.Scene:
    return mjswarm.build_scene(mission_from_dict(_one_drone(**extra)))


# ------------------------------------------------------------------ registries
def test_registry_adds_finds_and_names_the_valid_ones() -> None:
    reg: Registry[int] = Registry("widget")
    reg.register("a", 1)

    @reg.register("b")
    def _b() -> int:
        return 2

    assert reg.get("a") == 1 and reg.get("b") is _b
    assert reg.names() == ("a", "b") and "a" in reg and len(reg) == 2
    with pytest.raises(ConfigError, match=r"unknown widget 'c'; valid: a, b"):
        reg.get("c")
    with pytest.raises(ConfigError, match="already registered"):
        reg.register("a", 3)
    reg.register("a", 3, replace=True)
    assert reg.get("a") == 3
    with pytest.raises(ConfigError, match="word"):
        reg.register("two words", 4)


def test_a_registered_controller_is_found_by_a_mission() -> None:
    from dataclasses import dataclass

    from mjswarm.control import CONTROLLERS, ControllerType

    @dataclass(frozen=True)
    class OffSettings:
        note: str = ""

    built: list[OffSettings] = []

    def build(airframe: object, settings: OffSettings, dt: float) -> _RotorsOff:
        built.append(settings)
        return _RotorsOff()

    CONTROLLERS.register("rotors_off", ControllerType(OffSettings, build))
    try:
        scene = _scene(controller={"type": "rotors_off", "rotors_off": {"note": "hi"}})
        sim = mjswarm.Simulation(scene)
        assert isinstance(sim.controller, _RotorsOff)
        assert built == [OffSettings(note="hi")]
        sim.run(0.2)
        # rotors off, no force: free fall, z = z0 - g t^2 / 2 (to the Euler step's order)
        assert sim.view.pos[0, 2] == pytest.approx(20.0 - 0.5 * 9.81 * 0.2**2, abs=2e-3)
    finally:
        CONTROLLERS.unregister("rotors_off")
    with pytest.raises(ConfigError, match="rotors_off"):
        mjswarm.Simulation(_scene(controller={"type": "rotors_off"}))


def test_the_none_planner_turns_every_repulsion_off() -> None:
    scene = _scene(planner={"type": "none"}, apf={"field": "improved"})
    sim = mjswarm.Simulation(scene)
    assert sim.planner.settings.field == "off"  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match=r"planner.type: unknown value 'nope'"):
        _scene(planner={"type": "nope"})


# ---------------------------------------------------------------------- forces
def test_a_force_that_cancels_the_weight_holds_a_free_body_still() -> None:
    scene = _scene()
    weight = mjswarm.Simulation(scene, controller=_RotorsOff()).airframe.weight
    sim = mjswarm.Simulation(
        scene, controller=_RotorsOff(), forces=[ConstantForce(force=(0.0, 0.0, weight))]
    )
    sim.run(1.0)
    assert np.abs(sim.view.pos[0] - [0.0, 0.0, 20.0]).max() < 1e-9
    assert np.abs(sim.view.vel[0]).max() < 1e-9


def test_a_horizontal_force_accelerates_at_force_over_mass() -> None:
    scene = _scene()
    probe = mjswarm.Simulation(scene, controller=_RotorsOff())
    mass, weight = probe.airframe.mass, probe.airframe.weight
    push = 2.0 * mass  # 2 m/s^2
    sim = mjswarm.Simulation(
        scene, controller=_RotorsOff(), forces=[ConstantForce(force=(push, 0.0, weight))]
    )
    sim.run(1.0)
    assert sim.view.vel[0, 0] == pytest.approx(2.0, rel=1e-6)  # v = a t
    assert sim.view.pos[0, 0] == pytest.approx(0.5 * 2.0 * 1.0**2, rel=2e-3)  # x = a t^2 / 2


def test_a_body_torque_spins_at_torque_over_inertia() -> None:
    scene = _scene()
    probe = mjswarm.Simulation(scene, controller=_RotorsOff())
    izz, weight = probe.airframe.inertia[2], probe.airframe.weight
    tau = 0.3  # N m about body z
    sim = mjswarm.Simulation(
        scene,
        controller=_RotorsOff(),
        forces=[ConstantForce(force=(0.0, 0.0, weight), torque=(0.0, 0.0, tau))],
    )
    sim.run(0.5)
    assert sim.view.omega[0, 2] == pytest.approx(tau / izz * 0.5, rel=1e-6)


def test_forces_from_the_mission_add_up_with_forces_passed_in() -> None:
    probe = mjswarm.Simulation(_scene(), controller=_RotorsOff())
    weight = probe.airframe.weight
    half = {"type": "constant", "force": [0.0, 0.0, weight / 2]}
    scene = _scene(physics={"contacts": False, "forces": [half]})
    assert scene.mission.forces == (ConstantForce(force=(0.0, 0.0, weight / 2)),)
    sim = mjswarm.Simulation(
        scene, controller=_RotorsOff(), forces=[ConstantForce(force=(0.0, 0.0, weight / 2))]
    )
    sim.run(0.5)
    assert np.abs(sim.view.pos[0] - [0.0, 0.0, 20.0]).max() < 1e-9


class _Spy:
    """Records the substep times and heights a force sees."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.z: list[float] = []
        self.context: ForceContext | None = None

    def reset(self, context: ForceContext) -> None:
        self.context = context
        self.times.clear()

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        self.times.append(state.time)
        self.z.append(float(state.pos[0, 2]))
        with pytest.raises(ValueError):
            state.pos[0, 2] = 0.0  # read-only
        n = state.pos.shape[0]
        return np.zeros((n, 3)), np.zeros((n, 3))


def test_a_force_runs_at_every_physics_substep_and_sees_that_substep() -> None:
    scene = _scene()
    spy = _Spy()
    sim = mjswarm.Simulation(scene, controller=_RotorsOff(), forces=[spy], seed=7)
    assert spy.context is not None and spy.context.n == 1 and spy.context.seed == 7
    sim.run(0.05)  # 5 ticks of 10 substeps
    assert len(spy.times) == 50
    assert np.allclose(np.diff(spy.times), 0.001)
    assert spy.z[-1] < spy.z[0]  # falling, seen substep by substep
    assert np.all(np.diff(spy.z) < 0)


@pytest.mark.parametrize(
    ("forces", "message"),
    [
        ({"type": "gale"}, "unknown force 'gale'"),
        ([1, 2], r"physics.forces\[0\]: expected a mapping"),
        ({"type": "constant", "force": [1, 2]}, "force must be 3 finite numbers"),
        ({"type": "constant", "forse": [0, 0, 1]}, r"forces\[0\].forse: unknown key"),
    ],
)
def test_bad_forces_are_named_when_the_mission_loads(forces: object, message: str) -> None:
    entries = forces if isinstance(forces, list) else [forces]
    with pytest.raises(ConfigError, match=message):
        mission_from_dict(_one_drone(physics={"forces": entries}))


# ------------------------------------------------------------------------ hooks
class _Probe:
    def __init__(self) -> None:
        self.views: list[object] = []
        self.ok: bool | None = None

    def start(self, sim: mjswarm.SimView) -> None:
        self.views.append(sim)
        with pytest.raises(ValueError):
            sim.pos[0, 0] = 1.0
        with pytest.raises(AttributeError):
            sim.controller  # type: ignore[attr-defined]  # noqa: B018

    def after_tick(self, sim: mjswarm.SimView) -> None:
        assert sim.last is not None and sim.last.reference.pos.shape == (sim.n, 3)

    def close(self, sim: mjswarm.SimView, ok: bool) -> None:
        self.ok = ok


def test_hooks_get_a_read_only_view() -> None:
    sim = mjswarm.Simulation(_scene(), controller=_RotorsOff())
    probe = _Probe()
    sim.run(0.03, [probe])
    assert probe.ok is True
    assert all(isinstance(v, mjswarm.SimView) for v in probe.views)
    assert probe.views[0].tick_count == 3  # type: ignore[attr-defined]


def test_simulation_takes_a_scene_or_a_model_and_its_mission() -> None:
    scene = _scene()
    a = mjswarm.Simulation(scene)
    b = mjswarm.Simulation(scene.model, scene.mission)
    a.run(0.1)
    b.run(0.1)
    np.testing.assert_array_equal(a.view.pos, b.view.pos)
    with pytest.raises(ConfigError):
        mjswarm.Simulation(scene.model)
    with pytest.raises(ConfigError):
        mjswarm.Simulation(scene, scene.mission)


def test_import_mjswarm_does_not_import_mujoco() -> None:
    code = (
        "import sys, mjswarm; print('mujoco' in sys.modules); "
        "mjswarm.Simulation; print('mujoco' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    ).stdout.split()
    assert out == ["False", "True"]
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        mjswarm.nothing  # type: ignore[attr-defined]  # noqa: B018


class _Meddler:
    """A hook that tries to change the run through everything the view hands out."""

    def start(self, sim: mjswarm.SimView) -> None:
        pass

    def after_tick(self, sim: mjswarm.SimView) -> None:
        sim.data.qpos[2] += 1.0  # a copy: the run must not see it
        sim.model.opt.gravity[2] = 0.0
        with pytest.raises(ValueError):
            sim.crashed[0] = True

    def close(self, sim: mjswarm.SimView, ok: bool) -> None:
        pass


def test_nothing_a_hook_does_through_the_view_changes_the_run() -> None:
    scene = _scene()
    clean = mjswarm.Simulation(scene, controller=_RotorsOff())
    clean.run(0.2)
    meddled = mjswarm.Simulation(scene, controller=_RotorsOff())
    meddled.run(0.2, [_Meddler()])
    np.testing.assert_array_equal(meddled.data.qpos, clean.data.qpos)
    assert meddled.model.opt.gravity[2] == clean.model.opt.gravity[2] < 0
    # the copy is renewed at the next instant: it shows the state then
    view = meddled.view
    meddled.step()
    np.testing.assert_array_equal(view.data.qpos, meddled.data.qpos)


class _WrongShape:
    def reset(self, context: ForceContext) -> None:
        self.n = context.n

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((self.n + 1, 3)), np.zeros((self.n, 3))


def test_a_force_of_the_wrong_shape_is_named() -> None:
    sim = mjswarm.Simulation(_scene(), forces=[_WrongShape()])
    with pytest.raises(ConfigError, match=r"force _WrongShape must return .* shape \(1, 3\)"):
        sim.step()


def test_stop_gets_the_view_and_a_hook_base_does_nothing() -> None:
    from mjswarm.sim.hooks import HookBase

    seen: list[object] = []
    sim = mjswarm.Simulation(_scene(), controller=_RotorsOff())
    sim.run(1.0, [HookBase()], stop=lambda v: seen.append(v) or v.tick_count >= 5)
    assert sim.tick_count == 5
    assert all(isinstance(v, mjswarm.SimView) for v in seen)
