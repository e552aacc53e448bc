"""References tied to the drones: a bounded lead, never under the floor, never too fast."""

from __future__ import annotations

import numpy as np
import pytest

import mjswarm
from mjswarm.errors import ConfigError


def _wall_mission(**extra: object) -> dict:
    mission = {
        "name": "pinned",
        "timing": {"duration": 15.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-30, -30, 0], "upper": [30, 30, 30]},
        "drones": {"start": [[0.0, -4.0, 3.0]]},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": [0.0, 12.0, 3.0]},
        # a wall across the way, far wider and taller than anything can go round in 15 s
        "obstacles": [{"shape": "box", "half_size": [25.0, 0.25, 14.0], "pos": [0, 0, 14.0]}],
        "controller": {"type": "mpc"},
    }
    mission.update(extra)
    return mission


def _fly(mission: dict) -> tuple[mjswarm.Simulation, mjswarm.Recording]:
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(scene.mission.timing.duration, [rec])
    return sim, rec.recording()


def test_a_pinned_drone_keeps_its_reference_within_the_lead_bound() -> None:
    # no avoidance: the drone flies into the wall and is held there, its goal beyond it
    sim, rec = _fly(_wall_mission(planner={"type": "none"}))
    a = rec.arrays
    touching = np.flatnonzero(a["contact_obstacle"][:, 0])
    assert touching.size, "the drone never reached the wall: the test would mean nothing"
    first = int(touching[0])
    assert a["time"][-1] - a["time"][first] >= 10.0  # ten seconds pinned
    lead = np.linalg.norm(a["ref_pos"][:-1, 0] - a["pos"][:-1, 0], axis=-1)
    bound = sim.planner.settings.max_lead  # type: ignore[attr-defined]
    assert lead[first:].max() <= bound + 1e-9
    # the reference waits: it stays on the near side of the wall, not 7-55 m ahead
    assert np.nanmax(a["ref_pos"][first:-1, 0, 1]) < 0.25 + 0.35 + bound
    speed = np.linalg.norm(a["ref_vel"][:-1, 0], axis=-1)
    assert speed.max() <= sim.planner.settings.max_speed + 1e-9  # type: ignore[attr-defined]
    assert bool(a["crashed"][-1, 0]) and sim.crash.crash_reason[0] == "obstacle"


def test_with_the_field_the_same_drone_stops_short_of_the_wall() -> None:
    sim, rec = _fly(_wall_mission())
    a = rec.arrays
    assert not a["contact_obstacle"].any()
    assert not sim.crash.crashed.any()
    assert np.nanmin(a["clearance"]) > 0.0


@pytest.mark.parametrize("field", ["improved", "off"])
def test_no_reference_goes_below_the_floor_clearance(field: str) -> None:
    # a target under the floor clearance: the floor repels like any surface, and with no
    # field at all the references level off at apf.min_altitude
    mission = _wall_mission(obstacles=[], target={"pos": [0.0, 6.0, 0.36]}, apf={"field": field})
    mission["timing"]["duration"] = 8.0
    sim, rec = _fly(mission)
    ref_z = rec.arrays["ref_pos"][:-1, 0, 2]
    floor = sim.planner.settings.min_altitude  # type: ignore[attr-defined]
    assert ref_z.min() >= floor - 1e-12
    if field == "off":
        assert ref_z.min() == pytest.approx(floor, abs=1e-9)  # it did try to go lower
    else:
        assert ref_z.min() > floor + 0.5  # held off by the floor's own repulsion
    assert not rec.arrays["contact_floor"].any()


def test_a_leader_faster_than_the_speed_limit_is_refused_at_load() -> None:
    with pytest.raises(ConfigError, match=r"leader.speed: 4 m/s is faster than apf.max_speed"):
        mjswarm.mission_from_dict(_wall_mission(leader={"path": "target", "speed": 4.0}))
    mjswarm.mission_from_dict(
        _wall_mission(leader={"path": "target", "speed": 4.0}, apf={"max_speed": 4.5})
    )
