"""The speed governor: hand-derived commands, and closed-loop flight that keeps the limit."""

from __future__ import annotations

import numpy as np
import pytest

import mjswarm
from mjswarm.control.base import govern_speed
from mjswarm.errors import ConfigError


def test_governor_caps_only_the_speed_raising_part() -> None:
    vel = np.array([[2.0, 0.0, 0.0]])
    # allowed along the velocity: rate * (limit - speed) = 2 * (3 - 2) = 2 m/s^2
    out = govern_speed(np.array([[5.0, 1.0, -0.5]]), vel, 3.0, 2.0)
    np.testing.assert_allclose(out, [[2.0, 1.0, -0.5]])
    # within the bound, turning or braking: unchanged
    for acc in ([1.5, 4.0, 0.0], [-3.0, 0.0, 0.0], [0.0, -2.0, 1.0]):
        np.testing.assert_array_equal(govern_speed(np.array([acc]), vel, 3.0, 2.0), [acc])


def test_governor_brakes_above_the_limit_and_is_batched() -> None:
    vel = np.array([[0.0, 4.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    acc = np.array([[1.0, 0.0, 0.0], [7.0, 0.0, 0.0], [0.0, 0.0, -6.0]])
    out = govern_speed(acc, vel, 3.0, 2.0)
    # 1 m/s over the limit: made to slow down at 2 * 1 = 2 m/s^2, the sideways part kept
    np.testing.assert_allclose(out[0], [1.0, -2.0, 0.0])
    np.testing.assert_array_equal(out[1], acc[1])  # at rest: no direction to cap
    np.testing.assert_allclose(out[2], [0.0, 0.0, -4.0])  # falling: 2 * (3 - 1) = 4 m/s^2
    np.testing.assert_array_equal(govern_speed(acc, vel, np.inf, 2.0), acc)


def _step_mission(**controller: object) -> dict:
    return {
        "name": "far_step",
        "timing": {"duration": 8.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-10, -10, 0], "upper": [40, 10, 10]},
        "drones": {"start": [[0.0, 0.0, 3.0]]},
        "formation": {"offsets": [[0, 0, 0]]},
        # the reference jumps 20 m ahead: the controller alone decides how fast to go
        "leader": {"path": "steps", "steps": [[0.5, 20.0, 0.0, 0.0, 0.0]]},
        "apf": {"field": "off", "max_speed": 3.0},
        "controller": {"type": "mpc", "mpc": dict(controller)},
    }


def _max_speed(mission: dict) -> tuple[float, mjswarm.Simulation]:
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(scene.mission.timing.duration, [rec])
    return float(np.linalg.norm(rec.recording().arrays["vel"], axis=-1).max()), sim


def test_a_far_step_is_flown_at_the_speed_limit_not_faster() -> None:
    governed, sim = _max_speed(_step_mission())
    assert sim.controller.settings.max_speed == 3.0  # type: ignore[attr-defined]
    free, _ = _max_speed(_step_mission(max_speed=float("inf")))
    # the counterfactual: without the governor the same step is flown too fast
    assert free > 1.1 * 3.0
    assert 0.9 * 3.0 < governed <= 1.1 * 3.0


def test_the_limit_is_the_missions_unless_the_controller_sets_its_own() -> None:
    mission = _step_mission()
    mission["apf"] = {"field": "off", "max_speed": 2.5}
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
    assert mjswarm.Simulation(scene).controller.settings.max_speed == 2.5  # type: ignore[attr-defined]
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(_step_mission(max_speed=1.5)))
    assert mjswarm.Simulation(scene).controller.settings.max_speed == 1.5  # type: ignore[attr-defined]
    base = {**_step_mission(), "controller": {"type": "baseline"}}
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(base))
    assert mjswarm.Simulation(scene).controller.gains.max_speed == 3.0  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"max_speed": -1.0}, "max_speed"),
        ({"speed_rate": 0.0}, "speed_rate"),
        ({"speed_lead": float("nan")}, "speed_lead"),
    ],
)
def test_bad_governor_settings_are_refused(settings: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        mjswarm.Simulation(
            mjswarm.build_scene(mjswarm.mission_from_dict(_step_mission(**settings)))
        )
