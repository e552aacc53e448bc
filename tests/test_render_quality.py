"""Render presets, the render-only model copy, drone level of detail, blob shadows, the
threaded frame pipeline (orientation, both readback paths) and the follow camera.

Hand numbers: a drone of span 0.7 m seen from 10 m with a 45 deg vertical field of view
on a 480 px high frame covers 0.7 * (240 / tan 22.5 deg) / 10 = 40.56 px.
"""

from __future__ import annotations

import math
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.scene.mission import mission_from_dict
from mjswarm.viz.quality import (
    QUALITIES,
    SHADOW_FADE,
    SHADOW_RGBA,
    DroneLOD,
    add_blob_shadows,
    quality,
    render_model,
)

TINY = Path(__file__).parent / "data" / "tiny.yaml"


@pytest.fixture(scope="module")
def scene():
    from mjswarm.scene.builder import load_scene

    return load_scene(TINY)


def test_presets_cheapest_first_and_default_normal() -> None:
    assert list(QUALITIES) == ["draft", "normal", "high"]
    assert quality(None) is QUALITIES["normal"]
    assert quality("high").numslices == 28 and quality("high").offsamples == 4  # today's
    slices = [QUALITIES[k].numslices for k in QUALITIES]
    assert slices == sorted(slices)
    with pytest.raises(ConfigError, match="unknown render quality 'ultra'; valid: draft"):
        quality("ultra")


def test_mission_render_quality_key() -> None:
    import yaml

    raw = yaml.safe_load(TINY.read_text())
    assert mission_from_dict(raw, origin="t").render.quality == "normal"
    raw["render"] = {"quality": "draft"}
    assert mission_from_dict(raw, origin="t").render.quality == "draft"
    for bad in ("ultra", 3, None):
        raw["render"] = {"quality": bad}
        with pytest.raises(ConfigError, match="render.quality"):
            mission_from_dict(raw, origin="t")


def test_render_model_is_a_copy_with_the_preset(scene) -> None:
    from mjswarm.viz.overlay import drone_colors

    m = scene.model
    before = (m.vis.quality.numslices, m.geom_rgba.copy(), m.light_castshadow.copy())
    colors = drone_colors(scene.n, 0)
    r = render_model(m, QUALITIES["draft"], colors=colors)
    assert r is not m
    assert (r.vis.quality.numslices, r.vis.quality.numstacks) == (10, 5)
    assert r.vis.quality.offsamples == 0
    assert m.vis.quality.numslices == before[0]  # the simulated model is untouched
    np.testing.assert_array_equal(m.geom_rgba, before[1])
    np.testing.assert_array_equal(m.light_castshadow, before[2])
    for i, name in enumerate(scene.mission.drones.names):
        gid = r.geom(f"{name}/canopy").id
        np.testing.assert_array_equal(r.geom_rgba[gid], colors[i])  # canopy in the drone's colour
    # physics arrays are bit-identical in the copy
    for field in ("body_mass", "body_inertia", "geom_contype", "geom_conaffinity"):
        np.testing.assert_array_equal(getattr(r, field), getattr(m, field))
    # geom sizes too, but a plane's third one: its rendering grid spacing, which no physics
    # reads (MuJoCo's XML reference), raised to a quarter of its larger half-size
    plane = np.asarray(m.geom_type) == 0
    np.testing.assert_array_equal(r.geom_size[~plane], m.geom_size[~plane])
    np.testing.assert_array_equal(r.geom_size[plane, :2], m.geom_size[plane, :2])
    assert plane.sum() == 1 and m.geom_size[plane, 2] == 1.0
    assert r.geom_size[plane, 2] == pytest.approx(m.geom_size[plane, :2].max() / 4)
    assert (m.vis.quality.numquads, r.vis.quality.numquads) == (4, 1)


def test_lod_hides_small_parts_of_far_drones_only(scene) -> None:
    import mujoco

    r = render_model(scene.model, QUALITIES["normal"])
    lod = DroneLOD(r, scene.n, span=0.7, lod_px=30.0)
    eye = np.zeros(3)
    pos = np.array([[10.0, 0.0, 0.0], [0.0, 30.0, 0.0], [0.0, 0.0, 5.0]])
    px = lod.pixels(pos, eye, 45.0, 480)
    focal = 240.0 / math.tan(math.radians(22.5))
    np.testing.assert_allclose(px, 0.7 * focal / np.array([10.0, 30.0, 5.0]))
    assert px[0] == pytest.approx(40.56, abs=0.01)
    assert lod.apply(pos, eye, 45.0, 480) == 1  # only the drone 30 m away is coarse
    names = scene.mission.drones.names
    for i, name in enumerate(names):
        for part in ("canopy", "motor1", "prop3"):
            alpha = r.geom_rgba[r.geom(f"{name}/{part}").id, 3]
            assert (alpha == 0) == (i == 1), (name, part)
        for part in ("hub", "arm_x", "arm_y"):  # the shape that shows at a few pixels
            assert r.geom_rgba[r.geom(f"{name}/{part}").id, 3] > 0
    # MuJoCo leaves the hidden parts out of the scene: 9 fewer geoms for the coarse drone
    data = mujoco.MjData(r)
    mujoco.mj_forward(r, data)
    scn = mujoco.MjvScene(r, 2000)
    opt, cam = mujoco.MjvOption(), mujoco.MjvCamera()
    mujoco.mjv_updateScene(r, data, opt, None, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
    coarse = scn.ngeom
    lod.apply(pos * 0.1, eye, 45.0, 480)  # all near: full detail back
    mujoco.mjv_updateScene(r, data, opt, None, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
    assert scn.ngeom - coarse == 9
    assert DroneLOD(r, scene.n, span=0.7, lod_px=0.0).apply(pos, eye, 45.0, 480) == 0
    # a drone out of view loses every visual geom, core parts too, and gets them back
    lod.apply(pos * 0.1, eye, 45.0, 480, out=np.array([False, False, True]))
    mujoco.mjv_updateScene(r, data, opt, None, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
    assert scn.ngeom == coarse + 9 - 12  # 12 visual geoms, the collision one never drawn
    # the farthest visual part, a propeller disc (radius 0.12 m) at (0.23, 0, 0.035) m:
    # |(0.23, 0, 0.035)| + 0.12 = 0.3527 m, beyond the collision radius (0.3523 m)
    assert lod.bound[0] == pytest.approx(math.hypot(0.23, 0.035) + 0.12, abs=1e-4)
    lod.apply(pos * 0.1, eye, 45.0, 480)
    mujoco.mjv_updateScene(r, data, opt, None, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
    assert scn.ngeom == coarse + 9


def test_blob_shadows_fade_with_height(scene) -> None:
    import mujoco

    scn = mujoco.MjvScene(scene.model, 10)
    pos = np.array([[1.0, 2.0, 0.0], [0.0, 0.0, SHADOW_FADE], [5.0, 5.0, -1.0]])
    assert add_blob_shadows(scn, pos, 0.35) == 2  # none for the drone below the floor
    g0, g1 = scn.geoms[0], scn.geoms[1]
    assert g0.rgba[3] == pytest.approx(SHADOW_RGBA[3])
    assert g1.rgba[3] == pytest.approx(SHADOW_RGBA[3] / 2)  # half at SHADOW_FADE
    np.testing.assert_allclose(g0.pos, [1.0, 2.0, 0.02])
    # a flat disc: 4 mm thick (a cylinder from mjv_initGeom would be as tall as it is wide)
    assert g0.type == mujoco.mjtGeom.mjGEOM_ELLIPSOID
    np.testing.assert_allclose(g0.size, [0.35, 0.35, 0.002])
    full = mujoco.MjvScene(scene.model, 1)
    assert add_blob_shadows(full, pos, 0.35) == 1  # never past maxgeom


@pytest.mark.usefixtures("renderer_available")
@pytest.mark.parametrize("caption", [False, True])
def test_pipeline_frames_match_the_bare_renderer(scene, tmp_path: Path, caption: bool) -> None:
    """Both readback paths (ffmpeg flips, or a top-down frame for a caption) come out upright."""
    import mujoco

    from mjswarm.viz.video import FramePipeline

    w, h = 96, 72
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    preset = QUALITIES["draft"]
    seen: list[object] = []

    def annotate(frame: np.ndarray, cap: object) -> np.ndarray:
        seen.append(cap)
        return frame

    out = tmp_path / "p.mp4"
    pipe = FramePipeline(
        scene.model, [out], width=w, height=h, fps=10, quality=preset,
        annotate=annotate if caption else None,
    )  # fmt: skip
    for k in range(3):
        pipe.scene(data, "chase")
        pipe.submit(0, f"frame {k}")
    pipe.close()
    assert pipe.frames == 3 and pipe.renderer_name
    assert seen == (["frame 0", "frame 1", "frame 2"] if caption else [])
    frames = iio.imread(out, index=None)
    assert frames.shape == (3, h, w, 3)
    ref_model = render_model(scene.model, preset)
    with mujoco.Renderer(ref_model, h, w) as r:
        r.update_scene(data, camera="chase")
        ref = r.render().astype(float)
    got = frames[1].astype(float)
    assert np.abs(got - ref).mean() < 8.0  # the same picture, up to H.264
    assert np.abs(got[::-1] - ref).mean() > 2 * np.abs(got - ref).mean()  # and not upside down


@pytest.mark.usefixtures("renderer_available")
def test_video_leaves_the_flight_bit_identical_and_follow_camera(
    tmp_path: Path, tiny_yaml: Path, cli
) -> None:
    from mjswarm.io.record import load_recording

    plain, filmed = tmp_path / "a.npz", tmp_path / "b.npz"
    size = ("--width", "64", "--height", "48", "--fps", "10", "--duration", "1", "-q")
    assert cli("sim", tiny_yaml, "--out", plain, "--duration", "1", "-q")[0] == 0
    rc, _, err = cli(
        "sim", tiny_yaml, "--out", filmed, "--video", tmp_path / "f.mp4",
        "--camera", "follow", "--quality", "high", *size,
    )  # fmt: skip
    assert rc == 0, err
    a, b = load_recording(plain), load_recording(filmed)
    for key in ("pos", "quat", "vel", "omega", "rotor_speed"):
        np.testing.assert_array_equal(a[key], b[key])
    frames = iio.imread(tmp_path / "f.mp4", index=None)
    assert frames.shape == (11, 48, 64, 3) and frames.std() > 5.0


@pytest.mark.usefixtures("renderer_available")
def test_bad_quality_and_camera_are_one_line_errors(tmp_path: Path, tiny_yaml: Path, cli) -> None:
    rc, _, err = cli("sim", tiny_yaml, "--video", tmp_path / "x.mp4", "--quality", "ultra")
    assert rc == 2 and "--quality" in err and "Traceback" not in err
    rc, _, err = cli("sim", tiny_yaml, "--video", tmp_path / "x.mp4", "--camera", "nope", "-q")
    assert rc == 2 and "follow" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())


@pytest.mark.usefixtures("renderer_available")
def test_mission_quality_is_the_default_and_the_flag_overrides_it(
    tmp_path: Path, tiny_yaml: Path, cli
) -> None:
    import yaml

    raw = yaml.safe_load(tiny_yaml.read_text())
    raw["render"] = {"quality": "draft"}
    mission = tmp_path / "draft.yaml"
    mission.write_text(yaml.safe_dump(raw))
    size = ("--width", "32", "--height", "32", "--fps", "5", "--duration", "0.4")
    rc, _, err = cli("sim", mission, "--video", tmp_path / "a.mp4", *size)
    assert rc == 0 and "quality draft" in err
    rc, _, err = cli("sim", mission, "--video", tmp_path / "b.mp4", *size, "--quality", "high")
    assert rc == 0 and "quality high" in err


@pytest.mark.usefixtures("renderer_available")
def test_blob_shadows_only_for_the_drones_nearest_the_camera(
    scene, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mujoco

    from mjswarm.viz import video

    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)

    def shadows(scn) -> list[np.ndarray]:
        return [
            np.array(g.pos)
            for g in scn.geoms[: scn.ngeom]
            if g.type == mujoco.mjtGeom.mjGEOM_ELLIPSOID and g.category == 4 and g.rgba[0] == 0
        ]

    pipe = video.FramePipeline(
        scene.model, [tmp_path / "s.mp4"], width=32, height=32, fps=5, quality="normal",
        n_drones=scene.n, span=0.7,
    )  # fmt: skip
    try:
        assert len(shadows(pipe.scene(data, "chase"))) == scene.n
        pipe.submit()
        monkeypatch.setattr(video, "MAX_BLOB_SHADOWS", 1)
        scn = pipe.scene(data, "chase")
        got = shadows(scn)
        eye = 0.5 * (np.asarray(scn.camera[0].pos) + np.asarray(scn.camera[1].pos))
        pos = data.xpos[1 : scene.n + 1]
        nearest = pos[np.argmin(np.linalg.norm(pos - eye, axis=1))]
        assert len(got) == 1
        np.testing.assert_allclose(got[0][:2], nearest[:2])
        pipe.submit()
    finally:
        pipe.close()


def test_drone_visual_parts_are_massless_and_never_collide(scene) -> None:
    """The quadrotor's look costs the physics nothing: one collision cylinder, Table 1 inertia."""
    import mujoco

    m = scene.model
    for i, name in enumerate(scene.mission.drones.names):
        body = i + 1
        assert m.body(body).name == f"{name}/body"
        assert m.body_mass[body] == pytest.approx(3.23, abs=1e-12)
        np.testing.assert_allclose(m.body_inertia[body], [0.11, 0.19, 0.30], atol=1e-12)
        geoms = range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body])
        colliding = [g for g in geoms if m.geom_contype[g] or m.geom_conaffinity[g]]
        assert [m.geom(g).name for g in colliding] == [f"{name}/collision"]
        g = colliding[0]
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
        np.testing.assert_allclose(m.geom_size[g][:2], [0.35, 0.04])
        parts = {m.geom(g).name.split("/")[-1] for g in geoms} - {"collision"}
        assert {"hub", "arm_x", "arm_y", "prop1", "prop4", "motor2"} <= parts


def _camera(far: float = 100.0):
    """A camera at the origin looking along +y (up +z), 45 deg vertical field, near plane 1 m."""
    from types import SimpleNamespace

    t = math.tan(math.radians(22.5))
    return SimpleNamespace(
        pos=np.zeros(3), forward=np.array([0.0, 1.0, 0.0]), up=np.array([0.0, 0.0, 1.0]),
        frustum_near=1.0, frustum_far=far, frustum_top=t, frustum_bottom=-t,
        frustum_width=0.0, frustum_center=0.0, orthographic=0,
    )  # fmt: skip


def test_view_cull_hides_exactly_what_cannot_show(scene) -> None:
    """Hand numbers, spheres of radius 1 m, 640x480, 45 deg vertical field, near plane 1 m.

    Right plane x = k z with k = (4/3) tan 22.5 deg = 0.55228 (half-width from the aspect
    ratio), unit normal (1, 0, -k) / 1.14236: at depth 10 m a sphere is out when
    x > 5.5228 + 1.14236 = 6.665. Top plane y = tan 22.5 deg z: out when y > 4.1421 + 1.0824 =
    5.2245 at 10 m. Size: focal 240 / tan 22.5 deg = 579.4 px, a 2 m sphere covers under
    1 px beyond 1158.8 m.
    """
    from mjswarm.viz.quality import ViewCull

    r = render_model(scene.model, QUALITIES["normal"])
    cull = ViewCull(r, scene.n, width=640, height=480, min_px=1.0)
    # the fixture's candidates: its two obstacles and the target, never the drones or floor
    bodies = {r.body(int(r.geom_bodyid[g])).name for g in cull.ids}
    assert {"obstacle0", "obstacle1"} <= bodies and all(
        int(r.geom_bodyid[g]) > scene.n for g in cull.ids
    )
    centres = np.array(
        [
            [0.0, 10.0, 0.0],  # in view
            [0.0, -5.0, 0.0],  # behind the camera
            [0.0, 0.5, 0.0],  # straddles the near plane: kept
            [6.6, 10.0, 0.0],  # just inside the right plane
            [6.7, 10.0, 0.0],  # just outside it
            [-6.7, 10.0, 0.0],  # just outside the left plane
            [0.0, 10.0, 5.1],  # inside the top plane
            [0.0, 10.0, 5.3],  # outside it
            [0.0, 10.0, -5.3],  # outside the bottom plane
            [0.0, 1100.0, 0.0],  # 1.05 px
            [0.0, 1200.0, 0.0],  # 0.97 px
        ]
    )
    cull.radius = np.ones(len(centres))
    got = cull.cull(centres, _camera(far=5000.0))
    want = [False, True, False, False, True, True, False, True, True, False, True]
    assert got.tolist() == want
    cull.frustum = False  # a shadow map or reflections: only the size rule
    assert cull.cull(centres, _camera(far=5000.0)).tolist() == [False] * 10 + [True]
    cull.min_px = 0.0
    assert not cull.cull(centres, _camera(far=5000.0)).any()


@pytest.mark.usefixtures("renderer_available")
def test_culled_obstacles_leave_the_frame_pixel_identical(scene, tmp_path: Path) -> None:
    """The follow camera at t = 0 looks along +x from (-1.82, 0, 6.05), 2.1 m behind the leader
    at (0, 0, 5) and 30 deg above: the box at (-6, 6, 5) and the drone at (-3, 0, 5) are behind
    it, the drone at (0, -3, 5) is atan(3 / 1.82) = 59 deg aside of a view 29 deg half-wide
    (4:3, 45 deg high); all are culled, and the frame is the same pixel for pixel."""
    import mujoco

    from mjswarm.viz.video import FramePipeline

    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    rgba = scene.model.geom_rgba.copy()
    frames: dict[bool, np.ndarray] = {}
    culled: dict[bool, int] = {}
    hidden: set[int] = set()
    for on in (True, False):
        got: list[np.ndarray] = []

        def grab(frame: np.ndarray, _cap: object, got: list[np.ndarray] = got) -> np.ndarray:
            got.append(frame.copy())
            return frame

        pipe = FramePipeline(
            scene.model, [tmp_path / f"c{on}.mp4"], width=96, height=72, fps=10,
            quality="normal", n_drones=scene.n, span=0.7, annotate=grab,
        )  # fmt: skip
        if not on:
            pipe.cull.frustum, pipe.cull.min_px = False, 0.0
        try:
            pipe.scene(data, "follow")
            culled[on] = pipe.culled + int(pipe.lod.out.sum())
            if on:
                hidden = {int(pipe.model.geom_bodyid[g]) for g in pipe.cull.ids[pipe.cull.hidden]}
                drones_out = pipe.lod.out.copy()
            pipe.submit()
        finally:
            pipe.close()
        frames[on] = got[0]
    assert culled[False] == 0 and culled[True] >= 2
    assert scene.model.body("obstacle1").id in hidden
    assert drones_out.tolist() == [False, True, True]  # behind; 59 deg aside (half-width 29)
    np.testing.assert_array_equal(scene.model.geom_rgba, rgba)  # the render copy's alpha only
    np.testing.assert_array_equal(frames[True], frames[False])


def test_coarse_drones_draw_their_core_parts_as_cheaper_shapes(scene) -> None:
    import mujoco

    g = mujoco.mjtGeom
    r = render_model(scene.model, QUALITIES["normal"])
    lod = DroneLOD(r, scene.n, span=0.7, lod_px=30.0)
    eye = np.zeros(3)
    pos = np.array([[10.0, 0.0, 0.0], [0.0, 30.0, 0.0], [0.0, 0.0, 5.0]])
    assert lod.apply(pos, eye, 45.0, 480) == 1  # 40.6, 13.5 and 81.1 px: the second is coarse
    m = scene.model
    for i, name in enumerate(scene.mission.drones.names):
        arm, hub = r.geom(f"{name}/arm_x").id, r.geom(f"{name}/hub").id
        assert (m.geom_type[arm], m.geom_type[hub]) == (g.mjGEOM_CAPSULE, g.mjGEOM_CYLINDER)
        if i == 1:
            # capsule radius 0.012 m, half-length 0.23 m: the box holding it, 0.242 m long
            assert r.geom_type[arm] == g.mjGEOM_BOX
            np.testing.assert_allclose(r.geom_size[arm], [0.012, 0.012, 0.242])
            # cylinder radius 0.07 m, half-height 0.03 m: the ellipsoid with its outline
            assert r.geom_type[hub] == g.mjGEOM_ELLIPSOID
            np.testing.assert_allclose(r.geom_size[hub], [0.07, 0.07, 0.03])
        else:
            for gid in (arm, hub):
                assert r.geom_type[gid] == m.geom_type[gid]
                np.testing.assert_array_equal(r.geom_size[gid], m.geom_size[gid])
    lod.apply(pos * 0.1, eye, 45.0, 480)  # all near: the true shapes back
    np.testing.assert_array_equal(r.geom_type, m.geom_type)
    plane = np.asarray(m.geom_type) == g.mjGEOM_PLANE
    np.testing.assert_array_equal(r.geom_size[~plane], m.geom_size[~plane])


@pytest.mark.usefixtures("renderer_available")
@pytest.mark.parametrize("camera", ["chase", "top"])
def test_coarse_floor_grid_and_box_faces_draw_the_same_picture(scene, camera: str) -> None:
    """Under directional light a flat face looks the same drawn as one quad or many."""
    import mujoco

    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    coarse = render_model(scene.model, QUALITIES["normal"])
    fine = render_model(scene.model, QUALITIES["normal"])
    fine.vis.quality.numquads = scene.model.vis.quality.numquads
    fine.geom_size[:] = scene.model.geom_size
    assert (coarse.vis.quality.numquads, fine.vis.quality.numquads) == (1, 4)
    frames = []
    for model in (coarse, fine):
        with mujoco.Renderer(model, 120, 160) as rnd:
            rnd.update_scene(data, camera=camera)
            frames.append(rnd.render().astype(int))
    assert frames[0].std() > 5.0  # a picture, not a blank
    assert np.abs(frames[0] - frames[1]).max() <= 2


def test_render_copy_keeps_fine_grids_under_a_spot_light() -> None:
    import mujoco

    xml = """<mujoco><worldbody><light type="spot" pos="0 0 5"/>
      <geom name="floor" type="plane" size="50 50 1"/>
      <geom type="box" size="1 1 1" pos="0 0 1"/></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    r = render_model(m, QUALITIES["normal"])
    assert r.vis.quality.numquads == m.vis.quality.numquads == 4  # a spot light varies
    np.testing.assert_array_equal(r.geom_size, m.geom_size)  # across a face: kept
    m.light_type[:] = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    r = render_model(m, QUALITIES["normal"])
    assert r.vis.quality.numquads == 1 and r.geom_size[0, 2] == 12.5
