"""Crashes as events, end to end: scripted impacts, floor touches, spin-outs and tip-overs are
recorded, counted in the verdict and printed; aggressive but clean flight raises none.

Each scripted mission is one drone (mass 3.23 kg, thrust-to-weight 2, so at most 63 N of
thrust) hovering at (0, 0, 3) with no potential field, pushed by a ``physics.forces``
constant load it cannot hold against: 60 N sideways into a wall, 60 N down onto the floor,
3 N m about its yaw axis (its rotors give at most 0.76 N m of yaw) or 8 N m about its roll
axis (at most 3.6 N m).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import mjswarm
from mjswarm.io.metrics import compute_metrics
from mjswarm.io.record import Recorder, Recording

ROOT = Path(__file__).resolve().parent.parent
WALL = {"shape": "box", "half_size": [0.5, 3, 3], "pos": [3, 0, 3]}


def _mission(load: dict[str, Any], *, obstacles: tuple = (), crash: dict | None = None) -> dict:
    mission: dict[str, Any] = {
        "name": "scripted",
        "timing": {"duration": 3.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
        "drones": {"start": [[0, 0, 3]]},
        "formation": {"offsets": [[0, 0, 0]]},
        "leader": {"path": "hover"},
        "obstacles": list(obstacles),
        "physics": {"forces": [{"type": "constant", **load}]},
        "apf": {"field": "off"},
    }
    if crash is not None:
        mission["crash"] = crash
    return mission


def _fly(mission: dict, *, every: int = 1, hooks: tuple = ()) -> Recording:
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
    rec = Recorder.for_scene(scene, every=every)
    mjswarm.Simulation(scene).run(scene.mission.timing.duration, [rec, *hooks])
    return rec.recording()


def _first(mask: np.ndarray) -> int:
    rows = np.flatnonzero(mask)
    assert rows.size, "never"
    return int(rows[0])


def _check_latched(rec: Recording, reason: str) -> int:
    """The crash is in meta, latched in ``crashed`` from its row on; returns that row."""
    (t,), (why,) = rec.meta["crash_time"], rec.meta["crash_reason"]
    assert why == reason
    k = _first(rec["crashed"][:, 0])
    assert rec["time"][k] == pytest.approx(t, abs=1e-9)
    assert rec["crashed"][k:, 0].all() and not rec["crashed"][:k, 0].any()
    m = compute_metrics(rec)
    assert m["crashes"] == [{"drone": "drone0", "time": t, "reason": reason}]
    assert m["success"] is False and "crash" in m["failure_reasons"]
    return k


class _EndOfTickContacts:
    """Whether drone 0 touches anything at the end of each tick (the old, snapshot reading)."""

    def start(self, sim: Any) -> None:
        self.rows = [False]

    def after_tick(self, sim: Any) -> None:
        d, m = sim.data, sim.model
        bodies = m.geom_bodyid[d.contact.geom[: d.ncon]]  # (K, 2); drone0's body is 1
        self.rows.append(bool(((bodies == 1).any(axis=1) & (bodies != 1).any(axis=1)).any()))

    def close(self, sim: Any, ok: bool) -> None:
        del sim, ok


# ------------------------------------------------------------ true positives
@pytest.fixture(scope="module")
def impact() -> tuple[Recording, np.ndarray]:
    snapshot = _EndOfTickContacts()
    rec = _fly(_mission({"force": [60, 0, 0]}, obstacles=(WALL,)), hooks=(snapshot,))
    return rec, np.array(snapshot.rows)


def test_an_impact_is_a_crash_at_its_first_touch(impact) -> None:
    rec, _ = impact
    k = _check_latched(rec, "obstacle")
    # the first touch of the wall (its face at x = 2.5 m) is the crash's row
    assert k == _first(rec["contact_obstacle"][:, 0])
    assert 0.1 < rec["time"][k] < 2.0
    assert rec["clearance"][k, 0] < 0.01 and (rec["clearance"][: k - 1, 0] > 0.0).all()
    m = compute_metrics(rec)
    assert m["collisions"]["drone_obstacle_by_contact"] >= 1
    assert m["failure_reasons"][:2] == ["collision", "crash"]


def test_touches_between_two_ticks_are_recorded(impact) -> None:
    # the drone bounces on the wall: touches that began and ended within a tick are in
    # the recording (the monitor sees every substep); none seen at a tick's end is lost
    rec, at_tick_end = impact
    touched = rec["contact_obstacle"][:, 0] | rec["contact_floor"][:, 0]
    assert not (at_tick_end & ~touched).any()
    assert (touched & ~at_tick_end).sum() > 0


def test_decimated_rows_keep_every_touch_since_the_previous_row(impact) -> None:
    full, _ = impact
    every = 5
    rec = _fly(_mission({"force": [60, 0, 0]}, obstacles=(WALL,)), every=every)
    t = rec["time"].shape[0]
    assert t == (full["time"].shape[0] - 1) // every + 1
    for key in ("contact_obstacle", "contact_drone", "contact_floor"):
        assert not rec[key][0].any()
        for k in range(1, t):  # row k: the ticks ending at rows 5k - 4 ... 5k of the full one
            window = full[key][every * (k - 1) + 1 : every * k + 1]
            assert (rec[key][k] == window.any(axis=0)).all(), (key, k)
    np.testing.assert_array_equal(rec["crashed"], full["crashed"][::every])
    np.testing.assert_array_equal(rec["clearance"], full["clearance"][::every])
    assert rec.meta["crash_time"] == full.meta["crash_time"]


def test_a_drone_pushed_onto_the_floor_crashes_when_it_touches_it() -> None:
    rec = _fly(_mission({"force": [0, 0, -60]}))
    k = _check_latched(rec, "floor")
    assert k == _first(rec["contact_floor"][:, 0])
    assert not rec["contact_obstacle"].any()
    # its disc's lower face (0.04 m under the centre) is at the floor
    assert rec["floor_clearance"][k, 0] < 0.01
    assert (rec["floor_clearance"][: k - 1, 0] > 0.0).all()
    m = compute_metrics(rec)
    assert m["collisions"]["drone_floor_by_contact"] == 1
    assert m["min_floor_clearance"] < 0.01


def test_a_drone_spun_up_crashes_when_it_passes_the_rate_limit() -> None:
    rec = _fly(_mission({"torque": [0, 0, 3]}))
    k = _check_latched(rec, "spin")
    rate = np.linalg.norm(rec["omega"][:, 0], axis=-1)
    # crashed at the first row above max_rate (10 rad/s), with nothing touched
    assert k == _first(rate > 10.0)
    assert not (rec["contact_obstacle"] | rec["contact_floor"] | rec["contact_drone"]).any()
    assert compute_metrics(rec)["failure_reasons"] == ["crash"]


def test_a_drone_rolled_over_crashes_when_it_passes_the_tilt_limit() -> None:
    # the rate limit out of the way (1000 rad/s): the tilt past 90 degrees is what counts
    rec = _fly(_mission({"torque": [8, 0, 0]}, crash={"max_rate": 1000.0}))
    k = _check_latched(rec, "tilt")
    q = rec["quat"][:, 0]
    up = 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2)  # world z of the body z axis
    # at the first row past 90 degrees, or the next: the monitor reads the attitude of the
    # last substep's kinematics, one physics step (2 ms, here 0.02 rad) behind the state
    assert k - _first(up < 0.0) in (0, 1)
    assert up[k - 1] > -0.05
    assert not rec["contact_floor"][: k + 1].any()


# ------------------------------------------------------------ the monitor alone
def _monitor(n: int = 3) -> Any:
    from mjswarm.vehicle.crash import CrashMonitor, CrashSettings

    # geoms: 0 floor, 1 an obstacle, 2.. the drones
    return CrashMonitor(
        2 + n,
        drone_geoms=list(range(2, 2 + n)),
        obstacle_geoms=[[1]],
        floor_geom=0,
        settings=CrashSettings(max_tilt_deg=90.0, max_rate=10.0),
    )


def test_the_rate_limit_is_strict_at_its_edge() -> None:
    """|omega| = 10 rad/s exactly is not past the 10 rad/s limit; 1e-9 rad/s more is."""
    mon = _monitor()
    up = np.ones(3)
    edge = np.array([[6.0, 8.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # 36 + 64 = 100
    assert mon.end_tick(0.01, up, edge).size == 0
    past = edge.copy()
    past[2] = [0.0, 0.0, 10.0 + 1e-9]
    assert mon.end_tick(0.02, up, past).tolist() == [2]
    assert mon.crash_reason.tolist() == ["", "", "spin"]
    assert mon.crash_time[2] == 0.02


def test_a_reset_clears_the_marks_that_views_and_holders_see() -> None:
    mon = _monitor()
    held, view = mon.crashed, mon.readonly.crashed
    mon.start_tick()
    mon.contacts(np.array([[3, 1]]))  # drone 1 touches the obstacle
    tilted = np.array([1.0, 1.0, -0.5])  # drone 2 upside down
    assert mon.end_tick(0.5, tilted, np.zeros((3, 3))).tolist() == [1, 2]
    assert view.tolist() == [False, True, True]
    assert mon.readonly.crash_reason.tolist() == ["", "obstacle", "tilt"]
    with pytest.raises(ValueError, match="read-only"):
        view[0] = True
    mon.reset()
    assert mon.crashed is held and mon.readonly.crashed is view
    assert not view.any() and not mon.readonly.touch_obstacle.any()
    assert (
        np.isnan(mon.readonly.crash_time).all() and mon.readonly.crash_reason.tolist() == [""] * 3
    )
    # a calm tick after the reset: nothing new
    assert mon.end_tick(0.01, np.ones(3), np.zeros((3, 3))).size == 0


# ------------------------------------------------------------------ the CLI
def _yaml(tmp_path: Path, mission: dict) -> Path:
    path = tmp_path / "mission.yaml"
    path.write_text(json.dumps(mission))  # JSON is YAML
    return path


def test_the_cli_prints_each_crash_and_fails_assert_success(tmp_path: Path, cli) -> None:
    mission = _mission({"force": [0, 0, -60]})
    mission["drones"] = {"start": [[0, 0, 3], [-3, 0, 6]]}  # drone1 falls from higher up
    mission["formation"] = {"offsets": [[0, 0, 0], [-3, 0, 3]]}
    path = _yaml(tmp_path, mission)
    metrics = tmp_path / "m.json"
    rc, out, err = cli("sim", path, "--metrics", metrics, "--assert-success")
    assert rc == 1

    def refuse(name: str) -> None:
        raise AssertionError(f"{name} is not JSON")

    # strict JSON: 3 s is shorter than the 10 s settle time, so the follower's slot error
    # statistics have no samples (nan), written as null
    data = json.loads(metrics.read_text(), parse_constant=refuse)
    assert data["slot_error"]["per_follower"][0]["rms"] is None
    (first, second) = data["crashes"]
    assert [first["drone"], second["drone"]] == ["drone0", "drone1"]
    assert first["reason"] == second["reason"] == "floor" and first["time"] < second["time"]
    lines = [ln for ln in err.splitlines() if "crashed" in ln]
    assert lines == [
        f"mjswarm: drone0 crashed at t = {first['time']:.3f} s (touched the floor)",
        f"mjswarm: drone1 crashed at t = {second['time']:.3f} s (touched the floor)",
    ]
    assert err.rstrip().endswith("mjswarm: mission verdict: failure")
    assert "crash" in data["failure_reasons"] and data["success"] is False
    # quiet: no summary, no crash lines; the exit code still says failure
    rc, out, err = cli("sim", path, "-q", "--assert-success")
    assert rc == 1 and "crashed" not in err
    # without --assert-success the run itself succeeds (exit 0), and says what crashed
    rc, out, err = cli("sim", path)
    assert rc == 0 and err.count("crashed at t =") == 2


# ----------------------------------------------------------- no false alarms
def _clean(rec: Recording) -> None:
    assert rec.meta["crash_time"] == [None] * rec.n
    assert rec.meta["crash_reason"] == [""] * rec.n
    for key in ("crashed", "contact_obstacle", "contact_drone", "contact_floor"):
        assert not rec[key].any(), key
    m = compute_metrics(rec)
    assert m["crashes"] == [] and m["collisions"]["total"] == 0
    assert "crash" not in m["failure_reasons"] and "collision" not in m["failure_reasons"]


def test_the_step_responses_raise_no_crash() -> None:
    scene = mjswarm.load_scene(ROOT / "scenes" / "step_response.yaml")
    rec = Recorder.for_scene(scene)
    mjswarm.Simulation(scene).run(scene.mission.timing.duration, [rec])
    r = rec.recording()
    _clean(r)
    # 1 m steps and a 30 degree yaw step: the drone does move briskly
    assert np.linalg.norm(r["vel"], axis=-1).max() > 0.5
    assert compute_metrics(r)["success"] is True


def test_a_fast_tight_s_path_raises_no_crash() -> None:
    # three drones on one S of 15 m amplitude over 40 m at 3 m/s (the speed limit), the
    # followers 3 m off the leader: banked turns, the outer follower faster than the leader
    rec = _fly(
        {
            "name": "fast_s",
            "timing": {"duration": 15.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20, -40, 0], "upper": [120, 40, 30]},
            "drones": {"start": [[0, 0, 5], [-3, 3, 5], [-3, -3, 5]]},
            "formation": {"offsets": [[0, 0, 0], [-3, 3, 0], [-3, -3, 0]]},
            "leader": {
                "path": "s_path",
                "speed": 3.0,
                "yaw": "heading",
                "length": 40.0,
                "amplitude": 15.0,
                "wavelength": 40.0,
            },
            "controller": {"type": "mpc"},
            # a limit above the leader's speed, so the outer follower may fly faster
            "apf": {"field": "improved", "max_speed": 4.5},
        }
    )
    _clean(rec)
    speed = np.linalg.norm(rec["vel"], axis=-1)
    assert speed.max() > 3.0  # aggressive: the followers outside a bend exceed the leader's
    rate = np.linalg.norm(rec["omega"], axis=-1)
    assert 0.3 < rate.max() < 10.0  # under the spin limit, but turning
    q = rec["quat"]
    up = 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)
    assert up.min() < np.cos(np.radians(20.0))  # banked past 20 degrees, far from 90
