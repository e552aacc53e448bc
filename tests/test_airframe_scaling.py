"""Defaults scaled to the airframe: the field's and the safety filter's, by collision radius.

Hand-derived numbers: the paper's airframe has a collision radius of 0.35 m, ``cf2`` 0.07 m
(factor 0.2) and ``x2`` 0.36 m (factor 36/35). Lengths scale with the factor, the gains
``k_rep`` and ``k_agent`` [m^3/s] with its cube, each kept to 6 significant digits.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.io.record import Recorder
from mjswarm.planning.apf import APFSettings
from mjswarm.planning.formation import Formation
from mjswarm.scene.builder import build_scene
from mjswarm.scene.mission import load_mission, mission_from_dict
from mjswarm.sim.simulation import Simulation
from mjswarm.vehicle.airframe import scaled_defaults

#: the paper airframe's defaults before they were scaled (docs/missions.md's tables)
TODAY_APF = {
    "field": "improved", "k_att": 0.5, "k_rep": 4.0, "influence": 3.5, "margin": 0.3,
    "k_v": 0.5, "c_max": 3.0, "epsilon": 0.05, "k_agent": 1.0, "agent_influence": 1.5,
    "tangential": 0.0, "max_speed": 3.0, "max_acc": 4.0, "max_lead": 1.5, "min_altitude": 0.5,
}  # fmt: skip
TODAY_SAFETY = {"margin": 0.3, "drone_margin": 0.3, "max_acc": 3.0, "gain": 2.0,
                "sensing_range": 5.0, "lead": 0.3}  # fmt: skip


def _hover(airframe: Any, **sections: Any) -> dict[str, Any]:
    start = [[0.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [0.0, -1.0, 1.0]]
    return {
        "name": "scaled_defaults",
        "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-5, -5, 0], "upper": [5, 5, 5]},
        "drones": {"start": start, "airframe": airframe},
        "formation": {"offsets": [[0, 0, 0], [-1, 0, 0], [0, -1, 0]]},
        "leader": {"path": "hover"},
        **sections,
    }


def _values(settings: object, keys: Any) -> dict[str, Any]:
    return {k: getattr(settings, k) for k in keys}


def test_paper_airframe_resolves_todays_defaults() -> None:
    m = mission_from_dict(_hover("paper"))
    assert _values(m.apf_settings, TODAY_APF) == TODAY_APF
    assert m.apf_settings.floor_influence is None  # the floor repels like any surface
    assert m.apf_settings.floor_reach == 3.5
    assert _values(m.safety, TODAY_SAFETY) == TODAY_SAFETY
    assert m.apf_settings == APFSettings() and m.safety.margin == 0.3


@pytest.mark.parametrize(
    "name", ["square_static", "square_dynamic", "hexagon_static", "hexagon_dynamic"]
)
def test_paper_missions_resolve_todays_defaults(name: str) -> None:
    m = load_mission(name)
    own = dict(m.source.get("apf") or {})
    assert m.apf_settings == APFSettings(**own)
    assert _values(m.apf_settings, TODAY_APF) == {**TODAY_APF, **own}
    assert _values(m.safety, TODAY_SAFETY) == TODAY_SAFETY


def test_cf2_defaults_are_the_papers_at_a_fifth() -> None:
    m = mission_from_dict(_hover("cf2"))
    a = m.apf_settings
    # lengths x 0.2, gains x 0.008; the floor's reach from cf2.xml (its agent_influence)
    assert (a.influence, a.margin, a.epsilon, a.c_max) == (0.7, 0.06, 0.01, 0.6)
    assert (a.agent_influence, a.min_altitude, a.floor_influence) == (0.3, 0.1, 0.3)
    assert (a.k_rep, a.k_agent) == (0.032, 0.008)
    # neither lengths nor gains: as the paper's
    assert (a.k_att, a.k_v, a.max_speed, a.max_acc, a.max_lead) == (0.5, 0.5, 3.0, 4.0, 1.5)
    assert (m.safety.margin, m.safety.drone_margin, m.safety.sensing_range) == (0.06, 0.06, 5.0)


def test_x2_defaults_scale_by_its_radius() -> None:
    a = mission_from_dict(_hover("x2")).apf_settings
    # 3.5 * 36/35 = 3.6; 0.3 * 36/35 = 0.308571 (6 digits); 4 * (36/35)^3 = 4.35275
    assert (a.influence, a.margin, a.k_rep) == (3.6, 0.308571, 4.35275)
    assert a.floor_influence is None


def test_mission_keys_win_over_scaled_defaults() -> None:
    m = mission_from_dict(
        _hover("cf2", apf={"influence": 1.2, "floor_influence": 0.5}, safety={"margin": 0.1})
    )
    assert (m.apf_settings.influence, m.apf_settings.floor_influence) == (1.2, 0.5)
    assert m.apf_settings.margin == 0.06  # not given: scaled
    assert (m.safety.margin, m.safety.drone_margin) == (0.1, 0.06)


def test_mixed_swarm_takes_the_largest_airframe() -> None:
    mixed = mission_from_dict(_hover(["cf2", "x2", "cf2"]))
    x2 = mission_from_dict(_hover("x2"))
    # cf2's floor reach 0.3 m counts less than x2's (its influence, 3.6 m): left out
    assert mixed.apf_settings == x2.apf_settings
    assert mixed.safety.margin == x2.safety.margin == 0.308571


def test_scaled_defaults_by_hand() -> None:
    got = scaled_defaults(0.14, {"a": 1.5, "k": 4.0}, (("a",), ("k",)))
    assert got == {"a": 0.6, "k": 0.256}  # 1.5 * 0.4; 4 * 0.4^3
    assert scaled_defaults(0.35, {"a": 0.1 + 0.2}, (("a",),)) == {"a": 0.1 + 0.2}  # exact


@pytest.mark.parametrize("value", [0.0, 0.01, -1.0, float("nan")])  # 0.01: cf2's epsilon
def test_bad_floor_influence_is_a_config_error(value: float) -> None:
    with pytest.raises(ConfigError, match="apf.floor_influence"):
        mission_from_dict(_hover("cf2", apf={"floor_influence": value}))


# ------------------------------------------------------------------ flown
#: [s] steady window of the S flight: from 3 s (the leader sets off at 1 m/s from rest at
#: t = 0: the drones dip up to 2 cm in the first second, less than 1 mm from 3 s on) to
#: 11 s, before the path's end at 13.7 s (the S is 13.7 m long; its sudden stop dips them
#: again, as the start does)
WINDOW = (3.0, 11.0)


def _cf2_hexagon(altitude: float, **sections: Any) -> dict[str, Any]:
    """cf2 hexagon at 1 m spacing, the leader on an S at 1 m/s, calm air, ideal physics."""
    slots = Formation.shape("hexagon", 6, spacing=1.0, drone_radius=0.07).offsets
    return {
        "name": "cf2_hexagon_low",
        "timing": {"duration": WINDOW[1], "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-6, -6, 0], "upper": [20, 6, 4]},
        "drones": {"airframe": "cf2", "leader": 0, "start": (slots + [0, 0, altitude]).tolist()},
        "formation": {"shape": {"name": "hexagon", "spacing": 1.0}},
        "leader": dict(
            path="s_path", speed=1.0, yaw="heading", length=12.0, amplitude=1.5, wavelength=12.0
        ),
        "physics": {"preset": "ideal"},
        **sections,
    }


def _altitude_error(mission: dict[str, Any], altitude: float) -> np.ndarray:
    """``(T, N)`` each drone's height above its commanded one in the window [m]."""
    sim = Simulation(build_scene(mission_from_dict(mission)))
    rec = Recorder(WINDOW[1])
    sim.run(WINDOW[1], [rec])
    t = rec.arrays["time"]
    z = rec.arrays["pos"][(t >= WINDOW[0]) & (t <= WINDOW[1]), :, 2]
    return np.asarray(z - altitude)


@pytest.mark.slow
@pytest.mark.parametrize("altitude", [0.5, 2.0])
def test_cf2_formation_holds_its_altitude(altitude: float) -> None:
    """Every drone within 2 cm of its commanded altitude (all slots at dz = 0) in cruise."""
    err = _altitude_error(_cf2_hexagon(altitude), altitude)
    assert err.shape[1] == 6
    assert np.abs(err).max() <= 0.02, np.abs(err).max(axis=0)


@pytest.mark.slow
def test_cf2_formation_is_lifted_by_the_obstacles_reach() -> None:
    """The floor with the obstacles' scaled reach (0.7 m) lifts a formation at 0.5 m.

    At 0.5 m the floor's clearance is 0.5 - 0.07 - 0.06 = 0.37 m: inside 0.7 m, outside
    cf2's 0.3 m floor reach. The repulsion ``0.032 (1/0.37 - 1/0.7) / 0.37^2 = 0.30 m/s``
    against the attraction ``0.5 dz`` holds the references more than 5 cm up.
    """
    err = _altitude_error(_cf2_hexagon(0.5, apf={"floor_influence": 0.7}), 0.5)
    assert err.mean(axis=0).min() >= 0.05
