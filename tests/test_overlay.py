"""Overlay: trails fade and fit the scene, markers scale, ellipsoids follow the APF, captions."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjswarm.planning.apf import APFSettings, inflated_radius
from mjswarm.viz.overlay import Overlay, apf_settings_from, drone_colors

TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"
LINE, SPHERE = mujoco.mjtGeom.mjGEOM_LINE, mujoco.mjtGeom.mjGEOM_SPHERE
ELLIPSOID = mujoco.mjtGeom.mjGEOM_ELLIPSOID


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom size='1'/></worldbody></mujoco>"
    )


def _scene(model: mujoco.MjModel, maxgeom: int = 10000) -> mujoco.MjvScene:
    return mujoco.MjvScene(model, maxgeom=maxgeom)


def _geoms(scene: mujoco.MjvScene, kind: int) -> list:
    return [scene.geoms[i] for i in range(scene.ngeom) if scene.geoms[i].type == kind]


def _fly(ov: Overlay, seconds: float, hz: float = 50.0) -> None:
    """Drones on circles of different radii for ``seconds``."""
    for t in np.arange(0.0, seconds, 1.0 / hz):
        r = 5.0 + np.arange(ov.n)[:, None]
        pos = np.hstack([r * np.cos([[0.2 * t]]), r * np.sin([[0.2 * t]]), np.full((ov.n, 1), 5.0)])
        ov.update(t, pos)


def test_colours_leader_magenta_far_from_orange_and_all_distinct() -> None:
    import colorsys

    c = drone_colors(7, leader=2)
    assert c.shape == (7, 4) and c.dtype == np.float32
    assert c[2, 0] > 0.9 and c[2, 1] < 0.3 and c[2, 2] > 0.8  # magenta
    orange = colorsys.rgb_to_hsv(0.85, 0.45, 0.2)[0]  # the scene's moving obstacles

    def hue_gap(rgb: np.ndarray) -> float:
        h = colorsys.rgb_to_hsv(*map(float, rgb[:3]))[0]
        d = abs(h - orange) % 1.0
        return min(d, 1.0 - d)

    assert all(hue_gap(row) > 0.09 for row in c)  # no drone reads as an obstacle
    assert hue_gap(c[2]) > 0.15
    assert len({tuple(np.round(row, 3)) for row in c}) == 7
    assert drone_colors(1).shape == (1, 4)


def test_trails_fade_with_age_and_span_the_trail_time(model) -> None:
    ov = Overlay(
        2, trail_seconds=15.0, trail_hz=10.0, trail_segments=200, markers=False, target=False
    )
    _fly(ov, 30.0)
    scene = _scene(model)
    added = ov.draw(scene, camera_pos=np.zeros(3))
    lines = _geoms(scene, LINE)
    assert added == len(lines) == 2 * 150  # 15 s at 10 Hz per drone
    alpha = np.array([g.rgba[3] for g in lines[:150]])
    assert np.all(np.diff(alpha) >= 0) and alpha[-1] > 0.8 and alpha[0] < 0.1
    np.testing.assert_allclose(lines[0].rgba[:3], ov.colors[0, :3])
    np.testing.assert_allclose(lines[150].rgba[:3], ov.colors[1, :3])


def test_trail_segments_bounded_whatever_the_run_length(model) -> None:
    for seconds in (20.0, 120.0):
        ov = Overlay(3, trail_seconds=15.0, trail_hz=10.0, markers=False, target=False)
        _fly(ov, seconds, hz=10.0)
        scene = _scene(model)
        ov.draw(scene, camera_pos=np.zeros(3))
        lines = _geoms(scene, LINE)
        assert len(lines) == 3 * 30  # the default cap, not 150 samples per drone
        alpha = np.array([g.rgba[3] for g in lines[:30]])
        assert np.all(np.diff(alpha) >= 0) and alpha[-1] > 0.8  # still oldest first, fading
    big = Overlay(200, trail_total=1000, markers=False, target=False)
    _fly(big, 20.0, hz=10.0)
    scene = _scene(model, 5000)
    big.draw(scene, camera_pos=np.zeros(3))
    assert len(_geoms(scene, LINE)) == 200 * (1000 // 200)  # the total shared evenly
    with pytest.raises(ValueError, match="trail_segments"):
        Overlay(1, trail_segments=0)


def test_leader_ringed_only_with_markers(model) -> None:
    ov = Overlay(3, leader=1, trails=False, target=False)
    ov.update(0.0, np.array([[0.0, 0.0, 5.0], [4.0, 0.0, 5.0], [8.0, 0.0, 5.0]]))
    scene = _scene(model)
    ov.draw(scene, camera_pos=np.array([4.0, -20.0, 5.0]))
    lines = _geoms(scene, LINE)
    assert len(lines) == 16 and len(_geoms(scene, SPHERE)) == 3
    ends = np.array([g.pos for g in lines])  # connector centres lie on the ring about the leader
    r = np.linalg.norm(ends[:, :2] - [4.0, 0.0], axis=1)
    assert np.ptp(r) < 1e-6 * max(r.max(), 1.0) + 1e-9 and r.min() > 0.3
    np.testing.assert_allclose(ends[:, 2], 5.0, atol=1e-9)
    ov.markers = False
    scene = _scene(model)
    ov.draw(scene, camera_pos=np.zeros(3))
    assert scene.ngeom == 0


def test_hidden_markers_leave_out_the_followed_drone_only(model) -> None:
    ov = Overlay(3, leader=1, trails=False, target=False)
    pos = np.array([[0.0, 0.0, 5.0], [4.0, 0.0, 5.0], [8.0, 0.0, 5.0]])
    ov.update(0.0, pos)
    scene = _scene(model)
    ov.draw(scene, camera_pos=np.array([4.0, -2.0, 6.0]), hide_markers=(1,))
    spheres = _geoms(scene, SPHERE)
    assert len(spheres) == 2 and not _geoms(scene, LINE)  # no leader marker, no ring
    np.testing.assert_allclose([g.pos for g in spheres], pos[[0, 2]])
    scene = _scene(model)
    ov.draw(scene, camera_pos=np.array([4.0, -2.0, 6.0]), hide_markers=(2,))
    assert len(_geoms(scene, SPHERE)) == 2 and len(_geoms(scene, LINE)) == 16  # ring kept


def test_never_more_geoms_than_the_scene_holds(model) -> None:
    ov = Overlay(50, trail_seconds=15.0, ellipsoids=True)
    _fly(ov, 20.0)
    ov.update(
        20.0,
        ov.pos,
        target_pos=np.array([0.0, 0.0, 5.0]),
        obstacle_pos=np.array([[0.0, 0.0, 5.0]]),
        obstacle_radius=np.array([1.0]),
    )
    for maxgeom in (0, 1, 30, 75, 200, 1000):
        scene = _scene(model, maxgeom)
        ov.draw(scene, camera_pos=np.zeros(3))
        assert scene.ngeom <= maxgeom
        if maxgeom >= 50:  # markers come first
            assert len(_geoms(scene, SPHERE)) >= 50
    scene = _scene(model, 1000)
    ov.draw(scene, camera_pos=np.zeros(3))
    assert scene.ngeom > 900  # the trails are thinned to fill what is left, not dropped


def test_going_back_in_time_clears_the_trail(model) -> None:
    ov = Overlay(1, markers=False, target=False)
    _fly(ov, 10.0)
    ov.update(2.0, np.array([[1.0, 2.0, 3.0]]))
    scene = _scene(model)
    ov.draw(scene)
    assert scene.ngeom == 0  # a single point makes no segment


def test_markers_grow_with_camera_distance(model) -> None:
    ov = Overlay(2, trails=False, target=False, drone_radius=0.3)
    ov.update(0.0, np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]))
    near, far = _scene(model), _scene(model)
    ov.draw(near, camera_pos=np.array([0.0, 0.0, 2.0]))
    ov.draw(far, camera_pos=np.array([0.0, 0.0, 500.0]))
    r_near = [g.size[0] for g in _geoms(near, SPHERE)]
    r_far = [g.size[0] for g in _geoms(far, SPHERE)]
    assert r_near[1] == pytest.approx(0.39)  # the floor: 1.3 drone radii
    assert r_far[1] == pytest.approx(ov.marker_scale * np.hypot(10.0, 500.0))
    assert r_far[0] > r_far[1]  # the leader's marker is larger


def test_target_ring_drawn_only_with_a_target(model) -> None:
    ov = Overlay(1, trails=False, markers=False)
    ov.update(0.0, np.zeros((1, 3)), target_pos=np.array([4.0, 0.0, 1.0]))
    scene = _scene(model)
    ov.draw(scene, camera_pos=np.array([4.0, 0.0, 50.0]))
    ring = _geoms(scene, LINE)
    assert len(ring) == 24 and len(_geoms(scene, mujoco.mjtGeom.mjGEOM_ARROW)) == 1
    ov.update(0.0, np.zeros((1, 3)), target_pos=np.full(3, np.nan))
    scene = _scene(model)
    ov.draw(scene)
    assert scene.ngeom == 0


def test_ellipsoid_axes_follow_the_relative_velocity(model) -> None:
    settings = APFSettings(k_v=0.5, c_max=3.0, margin=0.3)
    ov = Overlay(
        2,
        trails=False,
        markers=False,
        target=False,
        ellipsoids=True,
        apf=settings,
        drone_radius=0.35,
    )
    pos = np.array([[0.0, 0.0, 5.0], [20.0, 0.0, 5.0]])
    vel = np.array([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    obs = np.array([[5.0, 0.0, 5.0], [30.0, 0.0, 5.0]])
    obs_vel = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    radius = np.array([1.0, 2.0])
    ov.update(0.0, pos, vel=vel, obstacle_pos=obs, obstacle_vel=obs_vel, obstacle_radius=radius)
    scene = _scene(model)
    ov.draw(scene)
    e0, e1 = _geoms(scene, ELLIPSOID)
    b = inflated_radius(radius, drone_radius=0.35, settings=settings)
    # drone 0: nearest obstacle 0, static; c = k_v |v| = 1
    np.testing.assert_allclose(e0.size, [np.hypot(b[0], 1.0), b[0], b[0]])
    np.testing.assert_allclose(e0.pos, pos[0])
    np.testing.assert_allclose(np.asarray(e0.mat).reshape(3, 3)[:, 0], [1.0, 0.0, 0.0], atol=1e-12)
    # drone 1: nearest is obstacle 1 (gap |30-20|-2 = 8 against |20-5|-1 = 14), which moves:
    # relative velocity (0, -1, 0), c = 0.5
    np.testing.assert_allclose(e1.size, [np.hypot(b[1], 0.5), b[1], b[1]])
    mat = np.asarray(e1.mat).reshape(3, 3)
    np.testing.assert_allclose(mat[:, 0], [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(mat.T @ mat, np.eye(3), atol=1e-12)

    for field, count in (("classic", 2), ("off", 0)):
        ov.apf = APFSettings(field=field)
        scene = _scene(model)
        ov.draw(scene)
        ells = _geoms(scene, ELLIPSOID)
        assert len(ells) == count
        for g in ells:
            assert g.size[0] == g.size[1] == g.size[2]  # the classic sphere


def test_apf_settings_from_mission_mapping() -> None:
    s = apf_settings_from({"k_v": 0.9, "not_a_setting": 1}, "classic")
    assert s.k_v == 0.9 and s.field == "classic"
    assert apf_settings_from(None) == APFSettings()
    assert apf_settings_from({"k_v": -1.0}).k_v == APFSettings().k_v  # invalid: defaults


def test_caption_drawn_top_left_only_when_asked() -> None:
    ov = Overlay(3, text=True, title="tiny")
    ov.update(
        1.5,
        np.array([[0.0, 0.0, 5.0], [3.0, 0.0, 5.0], [0.0, 3.0, 5.0]]),
        obstacle_pos=np.array([[10.0, 0.0, 5.0]]),
        obstacle_radius=np.array([1.0]),
        slot_error=np.array([0.0, 0.25, 0.5]),
        clearance=np.array([np.inf, 5.7, 6.2]),  # exact distances, as the query gives them
    )
    lines = ov.caption()
    assert lines == ["tiny", "t =    1.50 s", "slot error max   0.50 m", "clearance min    5.70 m"]
    ov.update(1.6, np.zeros((3, 3)), obstacle_pos=np.array([[10.0, 0.0, 5.0]]))
    assert not any("clearance" in line for line in ov.caption())  # unknown: not shown
    frame = np.full((240, 320, 3), 200, dtype=np.uint8)
    out = ov.annotate(frame)
    assert out.shape == frame.shape and out.dtype == np.uint8
    assert not np.array_equal(out[:40, :80], frame[:40, :80])
    np.testing.assert_array_equal(out[200:, 200:], frame[200:, 200:])
    ov.text = False
    assert ov.annotate(frame) is frame


def test_decorate_draws_into_live_video(tmp_path: Path) -> None:
    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation
    from mjswarm.viz.video import VideoHook

    _scene = load_scene(TINY)

    model, mission, _ = _scene.model, _scene.mission, _scene.xml
    sim = Simulation(model, mission)
    ov = Overlay.for_simulation(sim, ellipsoids=True)
    counts: list[int] = []

    def decorate(scene, s) -> None:
        before = scene.ngeom
        ov.decorate(scene, s)
        counts.append(scene.ngeom - before)

    hook = VideoHook(
        tmp_path / "live.mp4", width=64, height=48, fps=10, camera="chase", decorate=decorate
    )
    sim.run(0.5, [hook])
    assert hook.frames == 6 and len(counts) == 6
    assert counts[0] == 3 + 16 + 25 + 3  # markers, leader ring, target ring + arrow, ellipsoids
    assert counts[-1] > counts[0]  # trails appeared
    assert ov.time == pytest.approx(sim.time)
    assert ov.slot_error is not None and ov.slot_error.shape == (3,)


def _with_camera(scene: mujoco.MjvScene) -> mujoco.MjvScene:
    """Give the scene a 45 deg perspective frustum (near plane 1 m), as update_scene does."""
    t = float(np.tan(np.radians(22.5)))
    cam = scene.camera[0]
    cam.frustum_near, cam.frustum_far, cam.frustum_top, cam.frustum_bottom = 1.0, 500.0, t, -t
    return scene


def test_trail_spans_and_straightness_by_hand() -> None:
    from mjswarm.viz.overlay import trail_spans, trail_straight

    times = np.arange(7) * 0.5  # 0, 0.5, ... 3 s in 1 s bins: bounds where the bin changes
    np.testing.assert_array_equal(trail_spans(times, 1.0), [0, 2, 4, 6])
    # two drones on y = 10 m; the second's sample 1 (inside span 0) lifted by d
    hist = np.zeros((7, 2, 3))
    hist[:, :, 0] = np.arange(7)[:, None]
    hist[:, :, 1] = 10.0
    bounds = trail_spans(times, 1.0)
    # tolerance 0.01 rad at sample 1, sqrt(1 + 100) = 10.05 m away: 0.1005 m
    for d, ok in ((0.09, True), (0.11, False)):
        hist[1, 1, 2] = d
        got = trail_straight(hist, bounds, np.zeros(3), 0.01)
        assert got.shape == (3, 2)
        assert got[:, 0].all() and got[1:, 1].all() and got[0, 1] == ok


def test_straight_trails_drawn_as_chords_curved_ones_in_full(model) -> None:
    n = 120
    ov = Overlay(n, trail_total=30 * n, markers=False, target=False, frame_height=480)
    for t in np.arange(0.0, 20.0, 0.1):  # straight lines at 2 m/s, 40 to 60 m from the eye
        pos = np.stack([np.full(n, 2.0 * t), 40.0 + np.arange(n) / 6.0, np.full(n, 5.0)], 1)
        ov.update(t, pos)
    full = _scene(model)
    ov.draw(full, camera_pos=np.zeros(3), frame_height=0)  # nothing merged
    assert len(_geoms(full, LINE)) == 30 * n
    scene = _with_camera(_scene(model))
    ov.draw(scene, camera_pos=np.zeros(3))
    lines = _geoms(scene, LINE)
    per = len(lines) // n
    assert len(lines) == per * n and per in (10, 11)  # one chord per 1.5 s bin of 15 s
    first = lines[:per]  # drone 0: its chords join end to end along its path, oldest first
    ends = [np.array(g.pos) for g in first]
    assert np.all(np.abs(np.array([e[1] for e in ends]) - 40.0) < 1e-4)
    alpha = np.array([g.rgba[3] for g in first])
    assert np.all(np.diff(alpha) > 0) and alpha[-1] > 0.8  # the fade keeps its steps
    # curved (circles of 5 to 7 m radius seen from 20 m): nothing merges at 1 px
    c = Overlay(3, markers=False, target=False, frame_height=480)
    _fly(c, 20.0, hz=10.0)
    a, b = _scene(model), _with_camera(_scene(model))
    c.draw(a, camera_pos=np.array([0.0, -20.0, 5.0]), frame_height=0)
    c.draw(b, camera_pos=np.array([0.0, -20.0, 5.0]))
    assert len(_geoms(b, LINE)) == len(_geoms(a, LINE)) == 3 * 30


def test_trail_total_caps_large_swarms(model) -> None:
    from mjswarm.viz.overlay import TRAIL_TOTAL

    for n in (100, 150, 256):
        ov = Overlay(n, markers=False, target=False)
        _fly(ov, 20.0, hz=10.0)
        scene = _scene(model)
        ov.draw(scene, camera_pos=np.zeros(3))
        assert len(_geoms(scene, LINE)) == n * min(30, TRAIL_TOTAL // n) <= TRAIL_TOTAL
