"""Line of sight in flight: the obstacles between two drones block their messages.

Two drones fly side by side along y at 2 m/s: the leader at x = -2 m, z = 2 m, the
follower 4 m to its side and 4 m above it (x = 2 m, z = 6 m). A panel hangs between them,
clear of both drones' flight: a box of x in [-0.2, 0.2] m, y in [-2, 2] m, z in [3.25,
4.75] m, which the segment between them crosses at z = 4 m while |y| < 2 m. With
``network.line_of_sight`` on, no message of the leader reaches the follower while the
panel cuts the segment, and every one does when it does not (no delay, no loss): the
record's delivering graph is worked out here from the recorded positions with a plain
segment-box test, and the flight departs from the one with line of sight off once the
link is cut (the paper planner's follower dead-reckons the leader, the guided planner's
holds the leader's newest message, predicted for 0.5 s at most). A panel that slides
between two hovering drones (a mocap body on a straight line) blocks their link only
while it is between them: the rays follow the obstacles' poses at every tick.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_array_equal

import mjswarm
from mjswarm.errors import ConfigError
from mjswarm.io.record import Recorder
from mjswarm.network.sight import LineOfSight
from mjswarm.planning.planner import MissionPlanner
from mjswarm.sim.batch import Batch
from mjswarm.sim.simulation import Simulation

DT = 0.01  # control period [s]
MARGIN = 0.05  # [m] a segment this close to the box's faces counts as neither
PANEL = {"shape": "box", "half_size": [0.2, 2.0, 0.75], "pos": [0.0, 0.0, 4.0]}


def _mission(planner: str, sight: bool, *, obstacle: dict[str, Any] | None = None,
             hover: bool = False, seed: int = 0) -> dict[str, Any]:  # fmt: skip
    if hover:  # two drones hovering 4 m apart at the same height
        starts, offsets = [[-2.0, 0.0, 2.0], [2.0, 0.0, 2.0]], [[0, 0, 0], [4, 0, 0]]
        leader: dict[str, Any] = {"path": "hover"}
    else:
        starts, offsets = [[-2.0, -6.0, 2.0], [2.0, -6.0, 6.0]], [[0, 0, 0], [4, 0, 4]]
        leader = {"path": "target", "speed": 2.0}
    mission: dict[str, Any] = {
        "name": "sight",
        "seed": seed,
        "timing": {"duration": 6.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-10, -12, 0], "upper": [10, 12, 10]},
        "drones": {"start": starts},
        "formation": {"offsets": offsets},
        "leader": leader,
        "controller": {"type": "baseline"},
        "obstacles": [obstacle or PANEL],
        "planner": {"type": planner},
        "network": {"line_of_sight": sight},
    }
    if not hover:
        mission["target"] = {"pos": [-2.0, 6.0, 2.0]}
    return mission


def _scene(mission: dict[str, Any]) -> mjswarm.Scene:
    return mjswarm.build_scene(mjswarm.mission_from_dict(mission))


def _fly(mission: dict[str, Any], seconds: float) -> dict[str, np.ndarray]:
    scene = _scene(mission)
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene)
    sim.run(seconds, [rec])
    return rec.recording().arrays


def _cuts(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(T,)`` bool: the segments ``a`` -> ``b`` ``(T, 3)`` meet the box ``[lo, hi]``
    ``(T, 3)`` (the slab test: the parameter ranges where each coordinate is inside,
    intersected with [0, 1])."""
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - a) / d, (hi - a) / d
    inside = (a >= lo) & (a <= hi)  # a segment parallel to a face: inside it or never
    enter = np.where(d == 0, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    leave = np.where(d == 0, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    first = np.maximum(enter.max(axis=1), 0.0)
    last = np.minimum(leave.min(axis=1), 1.0)
    return first <= last


def _blocked(
    a: dict[str, np.ndarray], centre: np.ndarray, half: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per recorded row (one per control tick): whether the panel of half sizes ``half``
    ``(3,)`` about ``centre`` ``(T, 3)`` [m] surely cuts the segment leader -> follower (it
    does with its faces ``MARGIN`` inside) and whether it surely does not (nor with them
    ``MARGIN`` outside)."""
    lead, fol = a["pos"][:, 0], a["pos"][:, 1]
    surely = _cuts(lead, fol, centre - half + MARGIN, centre + half - MARGIN)
    never = ~_cuts(lead, fol, centre - half - MARGIN, centre + half + MARGIN)
    return surely, never


def _check_record(
    a: dict[str, np.ndarray], centre: np.ndarray, half: np.ndarray
) -> tuple[int, int]:
    """The record's delivering graph on the link follower <- leader against the rays
    worked out here: no delivery in a window where every tick's segment is cut, a
    delivery where one tick's segment inside the window is clear; the messages
    delivered over the run between the ticks surely clear and those not surely cut.
    Returns the number of windows checked cut and clear."""
    surely, never = _blocked(a, centre, half)
    time, samples = a["time"], a["net_time"]
    delivering = a["net_delivering"][:, 1, 0]
    cut = clear = 0
    for k, t in enumerate(samples):
        before = samples[k - 1] if k else 0.0
        inside = (time > before - 1e-9) & (time < t + 1e-9)  # the window, its edges too
        strictly = (time > before + 1e-9) & (time < t - 1e-9)
        if surely[inside].all():
            assert not delivering[k], t
            cut += 1
        elif never[strictly].any():
            assert delivering[k], t
            clear += 1
    ticks = time < samples[-1] + 1e-9  # every exchange of the run but the last rows'
    sent = a["net_attempts"][1, 0]
    assert ticks.sum() - 1 <= sent <= time.size  # one message a tick
    got = a["net_delivered"][1, 0]
    assert never.sum() - (time.size - sent) <= got <= (~surely).sum()
    assert a["net_delivered"][0, 1] == a["net_attempts"][0, 1] == 0  # the leader listens to none
    return cut, clear


@pytest.mark.parametrize("planner", ["paper", "guided"])
def test_a_panel_between_the_drones_cuts_their_link_and_changes_the_flight(planner: str) -> None:
    seconds = 5.0
    on = _fly(_mission(planner, True), seconds)
    off = _fly(_mission(planner, False), seconds)
    assert not any(key.startswith("net_") for key in off)  # the ideal network: no record
    centre = np.broadcast_to(np.array(PANEL["pos"]), on["pos"][:, 0].shape)
    half = np.array(PANEL["half_size"])
    cut, clear = _check_record(on, centre, half)
    assert cut >= 5 and clear >= 5  # the panel is between them for about 2 s of the 5
    # the same flight until the link is first cut, another after
    surely, never = _blocked(on, centre, half)
    first = int(np.flatnonzero(~never)[0])
    assert first * DT > 2.0  # the panel's near edge at y = -2 m, reached after 2 s
    np.testing.assert_allclose(on["pos"][: first + 1], off["pos"][: first + 1], rtol=0, atol=1e-9)
    gap = np.abs(on["pos"] - off["pos"]).max()
    assert gap > (0.03 if planner == "paper" else 1.0), gap
    assert not (on["contact_drone"].any() or on["contact_obstacle"].any())


def _sliding(start_y: float, speed: float) -> dict[str, Any]:
    """The panel standing upright, 3 m long in y, sliding along +y through x = 0."""
    return {
        "shape": "box",
        "half_size": [0.2, 1.5, 1.0],
        "pos": [0.0, start_y, 2.0],
        "motion": {"type": "linear", "velocity": [0.0, 1.0, 0.0], "speed": speed},
    }


def test_a_moving_panel_blocks_the_link_only_while_between_the_drones() -> None:
    start_y, speed, seconds = -5.0, 2.0, 5.0
    a = _fly(_mission("none", True, obstacle=_sliding(start_y, speed), hover=True), seconds)
    # between the drones (y = 0) while its centre is within 1.5 m of it: 1.75 < t < 3.25 s
    centre = np.zeros((a["time"].size, 3))
    centre[:, 1] = start_y + speed * a["time"]
    centre[:, 2] = 2.0
    np.testing.assert_allclose(a["obstacle_pos"][:, 0], centre, rtol=0, atol=1e-12)
    half = np.array(_sliding(start_y, speed)["half_size"])
    cut, clear = _check_record(a, centre, half)
    surely, _ = _blocked(a, centre, half)
    assert cut >= 4 and clear >= 10
    blocked_at = a["time"][surely]
    assert blocked_at.min() > 1.75 and blocked_at.max() < 3.25
    # the age of the follower's newest message of the leader at each sample: 0 in sight;
    # since the last one before the panel came between (t = 1.75 s) while it is
    t, age = a["net_time"], a["net_age"][:, 1, 0]
    assert_array_equal(age[(t < 1.7) | (t > 3.3)], 0.0)
    between = (t > 1.8) & (t < 3.2)
    np.testing.assert_allclose(age[between], t[between] - 1.75, rtol=0, atol=0.03)


def test_simulation_and_batch_fly_line_of_sight_alike() -> None:
    seconds = 4.0
    missions = [
        _mission("paper", True, obstacle=_sliding(y, 2.0), hover=True, seed=s)
        for s, y in ((0, -5.0), (1, -4.0))
    ]
    alone = [_fly(m, seconds) for m in missions]
    scenes = [_scene(m) for m in missions]
    sims = [Simulation(s) for s in scenes]
    recs = [Recorder.for_scene(s) for s in scenes]
    Batch(sims).run(seconds, [[r] for r in recs])
    for one, rec in zip(alone, recs, strict=True):
        arrays = rec.recording().arrays
        assert arrays.keys() == one.keys()
        for key, value in one.items():
            if key != "meta":
                assert_array_equal(arrays[key], value, err_msg=key)
    # the two worlds' links are cut at other times (else the comparison would prove little)
    assert not np.array_equal(alone[0]["net_delivering"], alone[1]["net_delivering"])
    assert (~alone[0]["net_delivering"][:, 1, 0]).any()


def test_a_planner_flies_the_line_of_sight_its_world_gives_it() -> None:
    """The planner's network takes the world's sight at each reset; a world that has none
    (a planner driven by hand) is refused in one line, as a plan before any reset."""
    scene = _scene(_mission("paper", True))
    sim = Simulation(scene)
    planner = sim.planner
    assert isinstance(planner, MissionPlanner)
    world = sim.world_state()
    assert world.sight is sim.sight is not None
    assert planner.network is not None and planner.network._sights == [sim.sight]
    off = Simulation(_scene(_mission("paper", False)))
    assert off.sight is None and off.world_state().sight is None
    state = sim.drone_state()
    fresh = MissionPlanner(planner.config, airframe=sim.airframe, dt=DT)
    with pytest.raises(ConfigError, match="reset it first") as err:
        fresh.plan(state, world)
    assert "\n" not in str(err.value)
    bare = dataclasses.replace(world, sight=None)
    with pytest.raises(ConfigError, match="line_of_sight is on") as err:
        fresh.reset(state, bare)
    assert "\n" not in str(err.value)
    fresh.reset(state, world)  # the world's: flies
    fresh.plan(state, world)
    assert fresh.network is not None and fresh.network._sights == [sim.sight]


_SHAPES = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1"/>
    <body name="obstacle0" pos="0 0 2" euler="0 0 30">
      <geom name="box" type="box" size="0.3 1.5 1.0"/>
    </body>
    <body name="obstacle1" pos="3 1 2" euler="20 0 0">
      <geom name="cylinder" type="cylinder" size="0.5 1.0"/>
      <geom name="capsule" type="capsule" size="0.2 0.8" pos="0.8 0 0" contype="0" conaffinity="0"/>
    </body>
    <body name="obstacle2" pos="-3 -1 2">
      <geom name="sphere" type="sphere" size="0.7"/>
      <geom name="ellipsoid" type="ellipsoid" size="0.3 0.9 0.4" pos="0 1.5 0"/>
    </body>
    <body name="decor" pos="0 4 2"><geom type="box" size="1 0.2 1"/></body>
  </worldbody>
</mujoco>
"""


def test_rays_are_cast_where_a_segment_meets_a_bounds_box_and_answer_alike() -> None:
    """``blocked`` casts only the segments that come within an obstacle geom's bounding
    sphere; its answers are those of a ray against each obstacle geom alone
    (``mju_rayGeom``), for 4,000 seeded segments, many grazing the shapes."""
    model = mujoco.MjModel.from_xml_string(_SHAPES)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    names = ["box", "cylinder", "capsule", "sphere", "ellipsoid"]
    geoms = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in names]
    sight = LineOfSight(model, obstacle_geoms=geoms)
    rng = np.random.default_rng(7)
    n = 80
    pos = rng.uniform([-6.0, -4.0, 0.3], [6.0, 5.0, 3.7], (n, 3))
    sender = rng.integers(0, n, 4000)
    receiver = rng.integers(0, n, 4000)
    got = sight.blocked(pos, sender, receiver)
    want = np.zeros(sender.size, dtype=bool)
    for m, (i, j) in enumerate(zip(sender, receiver)):
        vec = pos[j] - pos[i]
        if not vec.any():
            continue
        for g in geoms:
            x = mujoco.mju_rayGeom(
                data.geom_xpos[g], data.geom_xmat[g], model.geom_size[g], pos[i], vec,
                model.geom_type[g],
            )  # fmt: skip
            want[m] |= 0.0 <= x < 1.0
    assert 300 < want.sum() < 3700  # both answers many times
    assert_array_equal(got, want)
