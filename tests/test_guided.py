"""The guided planner: through a gap narrower than the formation, and out of a deadlock."""

from __future__ import annotations

import numpy as np
import pytest

import mjswarm
from mjswarm.errors import ConfigError


def _fly(
    mission: dict, done: np.ndarray | None = None, any_slot: bool = False
) -> tuple[mjswarm.Simulation, mjswarm.Recording]:
    """Fly the mission; with ``done`` ((N, 3) positions), stop once every drone is within
    0.3 m of its own (``any_slot``: every one of ``done`` has a drone within 0.3 m); the
    mission's duration stays the bound the test states."""
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)

    def arrived(view: mjswarm.SimView) -> bool:
        assert done is not None
        if any_slot:
            gap = np.linalg.norm(view.pos[:, None] - done[None], axis=-1)
            return bool(gap.min(axis=0).max() < 0.3)
        return bool(np.linalg.norm(view.pos - done, axis=1).max() < 0.3)

    sim.run(scene.mission.timing.duration, [rec], stop=None if done is None else arrived)
    return sim, rec.recording()


OFFSETS = [[0, 0, 0], [3, 0, 0], [0, -3, 0], [3, -3, 0]]


def _gap_mission(planner: str, gap: float = 2.0) -> dict:
    """A 4-drone square 3 m wide (3.7 m with the drones) before a wall with a 2 m gap."""
    half = 20.0
    w = (half - gap / 2) / 2
    return {
        "name": "gap",
        "timing": {"duration": 45.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-30, -15, 0], "upper": [30, 50, 20]},
        "drones": {"start": [[x, y, 3.0] for x, y, _ in OFFSETS], "leader": 0},
        "formation": {"offsets": OFFSETS},
        "leader": {"path": "target", "speed": 1.5},
        "target": {"pos": [0.0, 35.0, 3.0]},
        "obstacles": [
            {"shape": "box", "half_size": [w, 0.25, 6.0], "pos": [-(gap / 2 + w), 15.0, 6.0]},
            {"shape": "box", "half_size": [w, 0.25, 6.0], "pos": [gap / 2 + w, 15.0, 6.0]},
        ],
        "planner": {"type": planner, "guided": {"resolution": 0.25, "clearance": 0.25}},
    }


def _offsets_flown(rec: mjswarm.Recording) -> np.ndarray:
    """``(T, N, 3)`` each drone's formation offset at each row: its own, or from when the
    followers took each other's slots (``meta["slot_assignments"]``) the one it took."""
    time = rec.arrays["time"]
    out = np.broadcast_to(np.array(OFFSETS, dtype=float), (time.size, 4, 3)).copy()
    for since, slot_of in rec.meta.get("slot_assignments", []):
        out[time >= since] = np.array(OFFSETS, dtype=float)[slot_of]
    return out


def test_a_formation_wider_than_a_gap_files_through_and_reforms() -> None:
    done = np.array([0.0, 35.0, 3.0]) + OFFSETS
    sim, rec = _fly(_gap_mission("guided"), done=done, any_slot=True)
    a = rec.arrays
    assert not a["crashed"].any() and not a["contact_obstacle"].any()
    assert np.nanmin(a["clearance"]) > 0.0
    # every drone ends up beyond the wall (y = 15 +- 0.25), the formation re-formed
    past = np.all(a["pos"][:, :, 1] > 15.25 + 0.35, axis=1)
    assert past.any(), "not every drone got through the gap"
    first = int(np.argmax(past))
    slot = a["pos"] - a["pos"][:, :1] - _offsets_flown(rec)
    formed = np.linalg.norm(slot, axis=-1).max(axis=1) < 0.5
    after = np.flatnonzero(formed[first:])
    assert after.size, "the formation never re-formed after the gap"
    # the stated bound: re-formed within 12 s of the last drone clearing the wall
    assert a["time"][first + after[0]] - a["time"][first] <= 12.0
    assert np.linalg.norm(a["pos"][-1, 0] - [0.0, 35.0, 3.0]) < 0.3


def test_followers_still_behind_the_gap_when_the_leader_arrives_reach_their_slots() -> None:
    # the target just beyond the wall: the leader is there while the file behind it is
    # still on the near side, and the file stops where the leader stops; the followers
    # that cannot fly straight to their slots must find their own ways through the gap
    mission = _gap_mission("guided")
    mission["target"]["pos"] = [0.0, 19.0, 3.0]
    mission["timing"]["duration"] = 40.0
    slots = np.array([0.0, 19.0, 3.0]) + np.array(OFFSETS, dtype=float)
    sim, rec = _fly(mission, done=slots, any_slot=True)
    a = rec.arrays
    assert not a["crashed"].any() and not a["contact_obstacle"].any()
    assert np.all(slots[:, 1] > 15.25 + 0.6)  # every slot beyond the wall
    # the followers came out of the gap in another order than the file's and took each
    # other's slots: the last one out the slot at the gap's exit, so that none parks on
    # the way of those still to come (the run says whose slot each took)
    assigned = rec.meta["slot_assignments"]
    slot_of = np.asarray(assigned[-1][1])
    assert slot_of[0] == 0 and sorted(slot_of) == [0, 1, 2, 3]
    assert not np.array_equal(slot_of, np.arange(4))
    np.testing.assert_array_equal(slot_of, sim.planner.slot_of)
    err = np.linalg.norm(a["pos"][-1] - slots[slot_of], axis=1)
    assert err.max() < 0.3, err
    # and none of them waits on the near side (slower than 0.1 m/s for 3 s, 2 m away)
    metrics = mjswarm.compute_metrics(rec)
    assert not metrics["stuck"], metrics["stuck_drones"]
    assert metrics["success"]


def test_followers_keep_their_own_slots_where_the_mission_says_who_ends_where() -> None:
    # the mission above with each drone's end stated (a swap's kind of mission): its
    # followers may not trade slots; without the stated ends they may
    mission = _gap_mission("guided")
    mission["target"]["pos"] = [0.0, 19.0, 3.0]
    free = mjswarm.Simulation(mjswarm.build_scene(mjswarm.mission_from_dict(mission)))
    assert free.planner.reassign is True
    free.run(20.0, [])  # the file is over within it, and they trade
    assert len(free.planner.slot_log) == 1
    assert not np.array_equal(free.planner.slot_of, np.arange(4))
    slots = np.array([0.0, 19.0, 3.0]) + np.array(OFFSETS, dtype=float)
    mission["formation"] = {"expected_final": slots.tolist()}
    kept = mjswarm.Simulation(mjswarm.build_scene(mjswarm.mission_from_dict(mission)))
    assert kept.planner.reassign is False
    kept.run(20.0, [])
    assert kept.planner.slot_log == []
    np.testing.assert_array_equal(kept.planner.slot_of, np.arange(4))


def test_the_paper_field_does_not_get_the_same_formation_through() -> None:
    # the counterfactual of the test above: the gap is narrower than the field's balance
    _, rec = _fly(_gap_mission("paper"))
    a = rec.arrays
    assert not np.all(a["pos"][-1, :, 1] > 15.6)


CENTRE = np.array([0.0, 0.0, 3.0])
LEADER = np.array([0.0, -12.0, 3.0])
CORNERS = np.array([[3.0, 0, 0], [0, 3.0, 0], [-3.0, 0, 0], [0, -3.0, 0]])


def _crossing(guided: dict) -> dict:
    """Four drones each flying to the point opposite it through a common centre."""
    finals = CENTRE - CORNERS
    return {
        "name": "crossing",
        "timing": {"duration": 25.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 15]},
        "drones": {"start": [LEADER.tolist(), *(CENTRE + CORNERS).tolist()], "leader": 0},
        "formation": {"offsets": [[0.0, 0.0, 0.0], *(finals - LEADER).tolist()]},
        "leader": {"path": "target", "speed": 1.5},
        "target": {"pos": LEADER.tolist()},
        "planner": {"type": "guided", "guided": guided},
    }


def _crossed_at(rec: mjswarm.Recording) -> float | None:
    a = rec.arrays
    err = np.linalg.norm(a["pos"][:, 1:] - (CENTRE - CORNERS)[None], axis=-1).max(axis=1)
    done = np.flatnonzero(err < 0.3)
    return float(a["time"][done[0]]) if done.size else None


def test_a_symmetric_four_drone_crossing_resolves() -> None:
    sim, rec = _fly(_crossing({}), done=np.vstack([LEADER, CENTRE - CORNERS]))
    assert not rec.arrays["crashed"].any() and not rec.arrays["contact_drone"].any()
    crossed = _crossed_at(rec)
    assert crossed is not None and crossed <= 15.0  # the stated bound
    assert sim.planner.deadlocks > 0  # type: ignore[attr-defined]


def test_without_the_side_step_the_same_crossing_stays_deadlocked() -> None:
    sim, rec = _fly(_crossing({"side_step": 0.0}))
    assert _crossed_at(rec) is None
    assert sim.planner.deadlocks > 0  # type: ignore[attr-defined]  # detected, not resolved


@pytest.mark.parametrize(
    ("guided", "match"),
    [({"resolution": 0.0}, "resolution"), ({"lookahead": -1.0}, "lookahead"),
     ({"min_scale": 1.5}, "min_scale"), ({"obstacle_field": "yes"}, "obstacle_field"),
     ({"passage_resolution": -0.1}, "passage_resolution"),
     ({"bogus": 1}, "bogus")],
)  # fmt: skip
def test_bad_guided_settings_are_refused_at_load(guided: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        mjswarm.mission_from_dict(_crossing(guided))


def _wall15(seed: int) -> tuple[mjswarm.Simulation, float]:
    """The benchmark's ``wall15`` world (closed: no way round), its planner reset; and the
    gap's centre [m] (x)."""
    from mjswarm.experiments.bench import bench_mission

    mapping = bench_mission("wall15", seed)
    mapping["planner"] = {"type": "guided"}
    mission = mjswarm.mission_from_dict(mapping)
    left, right = sorted(mapping["obstacles"][:2], key=lambda o: o["pos"][0])
    inner = (left["pos"][0] + left["half_size"][0], right["pos"][0] - right["half_size"][0])
    assert inner[1] - inner[0] == pytest.approx(1.5)
    gap = 0.5 * (inner[0] + inner[1])
    sim = mjswarm.Simulation(mjswarm.build_scene(mission))
    sim.reset()
    return sim, gap


@pytest.mark.parametrize("seed", range(3))
def test_the_guide_finds_the_15_gap_on_its_defaults(seed: int) -> None:
    # a 1.5 m gap: 0.2 m wider than the drone (0.7 m) with the filter's 0.3 m each side;
    # the guide's own grid (0.5 m cells, 0.5 m clearance) has no way through it, and the
    # world is closed: without the passage grid the leader is held at the wall
    from mjswarm.planning.guided import GuidedPlanner

    sim, gap = _wall15(seed)
    planner = sim.planner
    assert isinstance(planner, GuidedPlanner) and planner.grid is not None
    own = planner.grid.path(planner.ref_pos[planner.leader], np.array([0.0, 80.0]))
    assert not own.found
    path = planner.path_
    assert path is not None and path.found
    # the way crosses the wall (y = 40) within the gap, between the side walls
    pts = path.points
    k = int(np.flatnonzero((pts[:-1, 1] < 40.0) & (pts[1:, 1] >= 40.0))[0])
    t = (40.0 - pts[k, 1]) / (pts[k + 1, 1] - pts[k, 1])
    x = pts[k, 0] + t * (pts[k + 1, 0] - pts[k, 0])
    # free cell centres lie within 0.75 - 0.65 m of the gap's centre, and the shortened
    # path's line of sight looks up the cell each sample falls in: half a cell (0.15 m) more
    assert abs(x - gap) <= 0.75 - 0.65 + 0.075 + 1e-9
    assert np.abs(pts[:, 0]).max() < 15.0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 4])
def test_a_square_flies_through_the_15_gap_on_its_defaults(seed: int) -> None:
    # every seed: without the passage grid the leader is held at the wall. Seed 4 (the gap
    # 6.7 m right of the start): with a follower's deadlock judged by the carrot of its way
    # back to the track (always within 1 m of it), two followers wait 8 s at the wall,
    # never found stuck, never side-stepping (the run is stuck: slower than 0.1 m/s for
    # 3 s, over 2 m from the goal)
    _through_the_15_gap("wall15", seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_a_hexagon_files_through_the_15_gap_in_the_order_it_stands(seed: int) -> None:
    # the benchmark's wall15_hex. Seeds 0 and 1: with the file in the formation's own
    # order both runs are stuck: the front pair, squeezed to the wall beside the gap as
    # the formation starts to file, is ranked behind the rear pair, flies back past it,
    # and a follower then waits at the gap's mouth over 4 s (slower than 0.1 m/s for 3 s,
    # over 2 m from its slot) while the others file in. Seed 7: with the planner's
    # stall found after the verdict's own 3 s, a follower waits 3.1 s at the gap's mouth
    # before it side-steps, and the run is stuck
    _through_the_15_gap("wall15_hex", seed)


def test_a_stall_is_broken_before_the_verdict_calls_it_stuck() -> None:
    from mjswarm.io.metrics import STUCK_SPEED, STUCK_TIME
    from mjswarm.planning.settings import GuidedSettings

    # the planner's stall: no closer by stuck_progress in stuck_time; the verdict's: slower
    # than STUCK_SPEED for STUCK_TIME. A drone on its way to the verdict's stall covers
    # under STUCK_SPEED stuck_time < stuck_progress in its first stuck_time, so the planner
    # has found it stuck, and side-stepped it, before the verdict's STUCK_TIME is up
    g = GuidedSettings()
    assert g.stuck_time < STUCK_TIME
    assert g.stuck_progress / g.stuck_time > STUCK_SPEED


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 8])
def test_a_swap_among_obstacles_ends_with_every_drone_where_it_was_to(seed: int) -> None:
    # the benchmark's swap32_cluttered: 32 drones across a 10 m circle among 25 static
    # and 25 moving spheres, the leader's target 20 m away. Most slots, across the circle,
    # are out of the leader's sight behind spheres, so the formation files, on a track
    # 20 m long. Seed 0: with the followers held on that track while it files after the
    # leader is at its target, a follower ends 17.7 m from where it was to; seed 8: with
    # the slots fitting only in the leader's sight then, the formation stays shrunk, a
    # follower ends 3.0 m off and one is stuck
    metrics, rec = _fly_bench("swap32_cluttered", seed)
    assert metrics["success"], metrics["failure_reasons"]
    assert metrics["final_position_error_max"] < 1.0
    assert "slot_assignments" not in rec.meta  # a swap's drones keep their own
    assert not rec.arrays["contact_obstacle"].any() and not rec.arrays["contact_drone"].any()


@pytest.mark.slow
def test_a_leader_pushed_off_its_way_among_trunks_goes_back_to_it() -> None:
    # the benchmark's forest015 seed 5: 10 drones, 0.15 trunks/m^2 in a closed tunnel.
    # At 7-9 s the followers ahead of the leader hold it, it side-steps and their
    # repulsion keeps it 2 m east of its way; drawn straight at the carrot on the way it
    # flew into a 1.25 m pinch between two trunks (the drone and the filter's margins
    # need 1.3 m) and hovered there to the end, 57 m short. Flying only to a carrot in
    # its sight, else back to its way, it goes round, and every drone arrives
    _arrives_without_contact("forest015", 5)


def _arrives_without_contact(family: str, seed: int) -> None:
    """The benchmark's ``family`` at ``seed`` flown by the guided planner on its defaults:
    a success (every drone where it belongs, nobody stuck), and no drone touches an
    obstacle or another drone."""
    metrics, rec = _fly_bench(family, seed)
    assert not metrics["stuck"], metrics["stuck_drones"]
    assert metrics["success"], metrics["failure_reasons"]
    assert not rec.arrays["contact_obstacle"].any() and not rec.arrays["contact_drone"].any()


def _fly_bench(family: str, seed: int) -> tuple[dict, mjswarm.Recording]:
    """The benchmark's ``family`` at ``seed`` flown by the guided planner on its defaults
    for the mission's duration: its metrics and recording."""
    from mjswarm.experiments.bench import bench_mission

    mapping = bench_mission(family, seed)
    mapping["planner"] = {"type": "guided"}
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mapping))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(scene.mission.timing.duration, [rec])
    return mjswarm.compute_metrics(rec.recording()), rec.recording()


def _through_the_15_gap(family: str, seed: int) -> None:
    """The benchmark's ``family`` (a wall at y = 40 with a 1.5 m gap) flown by the guided
    planner on its defaults: a success, nobody stuck, no contact, everyone beyond."""
    metrics, rec = _fly_bench(family, seed)
    assert not metrics["stuck"], metrics["stuck_drones"]
    assert metrics["success"], metrics["failure_reasons"]
    a = rec.arrays
    assert not a["contact_obstacle"].any() and not a["crashed"].any()
    assert np.all(a["pos"][-1, :, 1] > 40.25 + 0.35)  # every drone beyond the wall


def _narrow_wall(gap: float) -> dict:
    """The benchmark's wall family, closed, with a gap of ``gap`` [m], flown by ``guided``."""
    from mjswarm.experiments.worlds import world_mission

    mapping = world_mission("wall", 0, gap=gap, closed=True, duration=30.0)
    mapping["planner"] = {"type": "guided"}
    return mapping


@pytest.mark.parametrize("gap", [1.0, 1.25])
def test_a_closed_wall_with_no_gap_the_drone_fits_ends_the_run_at_once(gap: float) -> None:
    # narrower than the drone (0.7 m) with the filter's 0.3 m each side (1.3 m): no way
    # exists; without the arena's passage grid the leader flies to the wall and hovers there
    # for the whole run
    from mjswarm.errors import NoPassageError

    scene = mjswarm.build_scene(mjswarm.mission_from_dict(_narrow_wall(gap)))
    with pytest.raises(NoPassageError, match=r"no way from .* to the goal .* within the arena"):
        mjswarm.Simulation(scene)  # found at the first plan, before any tick


def test_a_way_that_may_open_does_not_end_the_run() -> None:
    # the same closed wall with an obstacle that moves (far from the flight): a way may open
    # later, so nothing is proved and the run flies on
    mapping = _narrow_wall(1.0)
    lower = mapping["arena"]["lower"]
    mover = {"radius": 0.5, "pos": [lower[0] + 2.0, lower[1] + 2.0, lower[2] + 2.0]}
    mover["motion"] = {"type": "linear", "velocity": [1.0, 0.0, 0.0], "speed": 0.5}
    mapping["obstacles"].append(mover)
    sim = mjswarm.Simulation(mjswarm.build_scene(mjswarm.mission_from_dict(mapping)))
    sim.run(0.5)
    assert sim.time == pytest.approx(0.5)


def test_the_command_line_says_so_in_one_line(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import subprocess
    import sys

    out = tmp_path / "run.npz"
    argv = [sys.executable, "-m", "mjswarm.cli", "sim", "square_static", "--planner", "guided"]
    argv += ["--world", "wall:gap=1.0,closed=true", "--duration", "30", "-q", "--out", str(out)]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no way from" in lines[0] and "Traceback" not in proc.stderr
    assert not out.exists()
