"""Missions the baseline planners' tests fly (and their counterfactuals with ``none``)."""

from __future__ import annotations

import numpy as np

import mjswarm


def swap(planner: str) -> dict:
    """Two drones trading places head-on along y (the follower's slot 16 m behind)."""
    return {
        "name": "swap",
        "timing": {"duration": 12.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 30, 20]},
        "planner": {"type": planner},
        "apf": {"max_speed": 3.0},
        "drones": {"start": [[0.0, 0.0, 3.0], [0.0, 16.0, 3.0]]},
        "formation": {"offsets": [[0, 0, 0], [0.0, -16.0, 0]]},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": [0.0, 16.0, 3.0]},
    }


def pillar(planner: str) -> dict:
    """One drone flying at a 1 m cylinder 0.3 m off its straight line."""
    return {
        "name": "pillar",
        "timing": {"duration": 14.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 30, 20]},
        "planner": {"type": planner},
        "drones": {"start": [[0.0, 0.0, 3.0]]},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": [0.0, 20.0, 3.0]},
        "obstacles": [
            {"shape": "cylinder", "radius": 1.0, "half_height": 5.0, "pos": [0.3, 10.0, 5.0]}
        ],
    }


def fly(mission: dict) -> tuple[mjswarm.Simulation, dict]:
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(scene.mission.timing.duration, [rec])
    return sim, rec.recording().arrays


def circle(planner: str, n: int = 8, radius: float = 6.0) -> tuple[dict, np.ndarray]:
    """``n`` drones on a circle, each flying to the point opposite (the leader to its target,
    each follower to its slot: the antipodes about the leader's); the antipodes ``(n, 3)``."""
    ang = 2.0 * np.pi * np.arange(n) / n
    start = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.full(n, 3.0)], axis=1)
    final = start * [-1.0, -1.0, 1.0]
    mission = {
        "name": "circle",
        "timing": {"duration": 22.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 15]},
        "planner": {"type": planner},
        "drones": {"start": start.tolist(), "leader": 0},
        "formation": {"offsets": (final - final[0]).tolist()},
        "leader": {"path": "target", "speed": 1.5},
        "target": {"pos": final[0].tolist()},
    }
    return mission, final
