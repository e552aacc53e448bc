"""``mjswarm sim --out`` and the Recorder: schema, row convention, memory, truncation, loading.

The fixture mission ``tests/data/tiny.yaml``: 3 drones starting at rest at
(0, 0, 5), (-3, 0, 5), (0, -3, 5); 2 s at 100 Hz control with dt_physics
0.002 s; a sphere of radius 1 m at (4, 4, 5) moving at (0.5, 0, 0) m/s and a
static box of half size 0.5 m at (-6, 6, 5); a static target at (8, 8, 5).
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import pytest

import mjswarm
from mjswarm.errors import ConfigError, RecordingError
from mjswarm.io import record
from mjswarm.io.record import (
    COMMAND_KEYS,
    OPTIONAL,
    REQUIRED,
    SCHEMA_VERSION,
    Recorder,
    Recording,
    load_recording,
    sample_bytes,
)

T_FULL = 2 * 100 + 1  # duration * control_hz + 1 (sample 0 is the initial state)
N, M = 3, 2
SEED = 7


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory, tiny_yaml: Path, cli_rc) -> Path:
    out = tmp_path_factory.mktemp("rec") / "tiny.npz"
    assert cli_rc("sim", tiny_yaml, "--out", out, "--seed", SEED, "-q") == 0
    return out


@pytest.fixture(scope="module")
def arrays(recorded: Path) -> dict[str, np.ndarray]:
    with np.load(recorded, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def meta(arrays: dict[str, np.ndarray]) -> dict[str, object]:
    return json.loads(str(arrays["meta"]))


def test_is_a_plain_npz_with_every_required_key(recorded: Path, arrays: dict) -> None:
    assert zipfile.is_zipfile(recorded)
    missing = [k for k in REQUIRED if k not in arrays]
    assert not missing
    assert not list(recorded.parent.glob(".*.part*"))


def test_shapes(arrays: dict) -> None:
    t = T_FULL
    expected = {
        "time": (t,),
        "pos": (t, N, 3),
        "quat": (t, N, 4),
        "vel": (t, N, 3),
        "omega": (t, N, 3),
        "rotor_speed": (t, N, 4),
        "wrench": (t, N, 4),
        "ref_pos": (t, N, 3),
        "ref_vel": (t, N, 3),
        "ref_acc": (t, N, 3),
        "ref_yaw": (t, N),
        "obstacle_pos": (t, M, 3),
        "obstacle_vel": (t, M, 3),
        "obstacle_radius": (M,),
        "target_pos": (t, 3),
        "contact_obstacle": (t, N),
        "contact_drone": (t, N),
        "contact_floor": (t, N),
        "crashed": (t, N),
        "clearance": (t, N),
        "floor_clearance": (t, N),
        "drone_radius": (),
        "scene_xml": (),
        "meta": (),
    }
    assert set(expected) == set(REQUIRED) | set(OPTIONAL)
    for key, shape in expected.items():
        assert arrays[key].shape == shape, key


def test_dtypes(arrays: dict) -> None:
    for key, (kind, ndim) in {**REQUIRED, **OPTIONAL}.items():
        arr = arrays[key]
        assert arr.ndim == ndim, key
        if kind == "f":
            assert arr.dtype == np.float64, key
        elif kind == "b":
            assert arr.dtype == np.bool_, key
        else:
            assert arr.dtype.kind == "U", key


def test_time_axis(arrays: dict) -> None:
    time = arrays["time"]
    assert time[0] == 0.0
    assert np.all(np.diff(time) > 0)
    np.testing.assert_allclose(np.diff(time), 0.01, atol=1e-12)
    assert time[-1] == pytest.approx(2.0, abs=1e-9)


def test_sample_zero_is_the_initial_state(arrays: dict) -> None:
    np.testing.assert_array_equal(arrays["pos"][0], [[0, 0, 5], [-3, 0, 5], [0, -3, 5]])
    np.testing.assert_array_equal(arrays["vel"][0], 0.0)
    np.testing.assert_array_equal(arrays["omega"][0], 0.0)
    np.testing.assert_array_equal(arrays["quat"][0], [[1, 0, 0, 0]] * N)


def test_state_is_physical(arrays: dict) -> None:
    for key in ("pos", "quat", "vel", "omega"):
        assert np.all(np.isfinite(arrays[key])), key
    for key in COMMAND_KEYS:  # every row but the final state has a command
        assert np.all(np.isfinite(arrays[key][:-1])), key
    np.testing.assert_allclose(np.linalg.norm(arrays["quat"], axis=-1), 1.0, atol=1e-9)
    speed = arrays["rotor_speed"][:-1]
    assert np.all((speed >= 0.0) & (speed <= 711.3 + 1e-9))
    # the recorded wrench is what the recorded rotor speeds produce (eq. 5)
    w2 = speed**2
    ct, cd, lct = 3.13e-5, 7.5e-7, 0.23 * 3.13e-5
    u = np.stack(
        [
            ct * w2.sum(axis=-1),
            lct * (w2[..., 3] - w2[..., 1]),
            lct * (w2[..., 2] - w2[..., 0]),
            cd * (-w2[..., 0] + w2[..., 1] - w2[..., 2] + w2[..., 3]),
        ],
        axis=-1,
    )
    np.testing.assert_allclose(arrays["wrench"][:-1], u, rtol=1e-9, atol=1e-12)
    # the drones fly: they hold altitude roughly and do not tumble
    assert np.all(np.abs(arrays["pos"][..., 2] - 5.0) < 1.0)


def test_world_is_recorded(arrays: dict) -> None:
    time = arrays["time"]
    np.testing.assert_allclose(arrays["obstacle_radius"], [1.0, math.sqrt(0.75)], rtol=1e-12)
    assert float(arrays["drone_radius"]) == pytest.approx(0.35)
    sphere = arrays["obstacle_pos"][:, 0]
    np.testing.assert_allclose(sphere[:, 0], 4.0 + 0.5 * time, atol=1e-9)
    np.testing.assert_allclose(sphere[:, 1:], [[4.0, 5.0]] * len(time), atol=1e-12)
    np.testing.assert_allclose(arrays["obstacle_vel"][:, 0], [[0.5, 0, 0]] * len(time))
    np.testing.assert_allclose(arrays["obstacle_pos"][:, 1], [[-6.0, 6.0, 5.0]] * len(time))
    np.testing.assert_allclose(arrays["obstacle_vel"][:, 1], 0.0)
    np.testing.assert_allclose(arrays["target_pos"], [[8.0, 8.0, 5.0]] * len(time))
    assert not arrays["contact_obstacle"].any()
    assert not arrays["contact_drone"].any()
    assert not arrays["contact_floor"].any() and not arrays["crashed"].any()
    # every obstacle within the 8.3 m the query reaches at every row (tiny's drones fly
    # within 7 m of the sphere)
    assert np.isfinite(arrays["clearance"]).all() and (arrays["clearance"] > 0.5).all()
    # the floor (z = 0) from the collision disc (radius 0.35 m, half-height 0.04 m) tilted
    # so that its axis has world z component c: its lowest point is 0.04 c + 0.35 sqrt(1 - c^2)
    # below the centre
    q = arrays["quat"]
    c = 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)
    lowest = arrays["pos"][..., 2] - 0.04 * c - 0.35 * np.sqrt(np.maximum(1.0 - c**2, 0.0))
    np.testing.assert_allclose(arrays["floor_clearance"], lowest, atol=1e-6)


def test_scene_xml_replays_alone(arrays: dict) -> None:
    model = mujoco.MjModel.from_xml_string(str(arrays["scene_xml"]))
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "drone2/body") == 3
    assert model.opt.timestep == pytest.approx(0.002)


def test_meta(meta: dict, recorded: Path, tiny_yaml: Path) -> None:
    assert meta["schema_version"] == SCHEMA_VERSION == 4
    assert meta["truncated"] is False
    assert "converted_from" not in meta
    assert meta["mjswarm_version"] == mjswarm.__version__
    assert meta["mujoco_version"] == mujoco.__version__
    assert meta["scene"] == str(tiny_yaml)
    assert meta["seed"] == SEED
    assert meta["dt_physics"] == pytest.approx(0.002)
    assert meta["dt_control"] == pytest.approx(0.01)
    assert meta["drone_names"] == ["drone0", "drone1", "drone2"]
    assert meta["leader_index"] == 0
    offsets = meta["formation_offsets"]
    assert offsets == [[0, 0, 0], [-3, 0, 0], [0, -3, 0]]
    assert offsets[meta["leader_index"]] == [0, 0, 0]
    assert meta["leader_path"] == "target"
    # the improved field's reach: influence 3.5 + margin 0.3 + lead 1.5 + focal 3.0
    assert meta["clearance_range"] == pytest.approx(8.3)
    assert meta["crash"] == {"max_tilt_deg": 90.0, "max_rate": 10.0, "on_crash": "continue"}
    assert meta["crash_time"] == [None] * N and meta["crash_reason"] == [""] * N
    # how it was flown: the mission file's choices, the one override given, the command
    assert meta["overrides"] == {"seed": SEED} and meta["perturb"] == 0.0
    assert meta["command"][:2] == ["mjswarm", "sim"] and "--seed" in meta["command"]
    assert meta["planner"] == "paper" and meta["controller"] == "baseline"  # the file's
    assert meta["safety"]["active"] is False and meta["commands_from"] == "mission"
    assert meta["duration"] == 2.0 and meta["record_every"] == 1
    assert meta["model_from"] == "mission"  # a .yaml is built, not read from MJCF
    assert set(meta["versions"]) == {"mjswarm", "mujoco", "numpy", "python"}
    assert meta["versions"]["numpy"] == np.__version__


def test_load_recording_accepts_the_file(recorded: Path, arrays: dict) -> None:
    rec = load_recording(recorded)
    assert rec.meta["seed"] == SEED
    np.testing.assert_array_equal(rec["pos"], arrays["pos"])


# ------------------------------------------------------------ bad recordings
def _resave(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def test_rejects_a_truncated_file(recorded: Path, tmp_path: Path) -> None:
    data = recorded.read_bytes()
    bad = tmp_path / "truncated.npz"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError, match=r"truncated\.npz.*not a readable"):
        load_recording(bad)


def test_rejects_a_foreign_npz(tmp_path: Path) -> None:
    bad = tmp_path / "foreign.npz"
    _resave(bad, {"x": np.arange(3.0), "y": np.zeros((2, 2))})
    with pytest.raises(RecordingError, match="not an mjswarm recording"):
        load_recording(bad)


def test_rejects_a_missing_key(arrays: dict, tmp_path: Path) -> None:
    bad = tmp_path / "no_wrench.npz"
    _resave(bad, {k: v for k, v in arrays.items() if k != "wrench"})
    with pytest.raises(RecordingError, match="missing key 'wrench'"):
        load_recording(bad)


def test_rejects_a_schema_from_the_future(arrays: dict, meta: dict, tmp_path: Path) -> None:
    bad = tmp_path / "future.npz"
    newer = dict(meta, schema_version=SCHEMA_VERSION + 1)
    _resave(bad, dict(arrays, meta=np.array(json.dumps(newer))))
    with pytest.raises(RecordingError, match=rf"schema version {SCHEMA_VERSION + 1}.*newer"):
        load_recording(bad)


def test_rejects_a_wrong_kind_or_rank(arrays: dict, tmp_path: Path) -> None:
    bad = tmp_path / "flat.npz"
    _resave(bad, dict(arrays, pos=arrays["pos"].reshape(T_FULL, -1)))
    with pytest.raises(RecordingError, match="'pos'.*2 dims"):
        load_recording(bad)
    _resave(bad, dict(arrays, contact_drone=arrays["contact_drone"].astype(np.float64)))
    with pytest.raises(RecordingError, match="'contact_drone'"):
        load_recording(bad)


SERIES = [
    "pos",
    "quat",
    "vel",
    "omega",
    "rotor_speed",
    "ref_pos",
    "obstacle_pos",
    "target_pos",
    "wrench",
    "ref_vel",
    "ref_yaw",
    "obstacle_vel",
    "contact_obstacle",
    "contact_drone",
    "contact_floor",
    "crashed",
    "clearance",
    "floor_clearance",
]


@pytest.mark.parametrize("key", SERIES)
def test_rejects_series_of_unequal_length(arrays: dict, tmp_path: Path, key: str) -> None:
    bad = tmp_path / "short.npz"
    _resave(bad, dict(arrays, **{key: arrays[key][:-1]}))
    with pytest.raises(RecordingError, match=rf"'{key}' has {T_FULL - 1} samples"):
        load_recording(bad)


def test_a_file_from_before_the_crash_columns_still_loads(arrays: dict, tmp_path: Path) -> None:
    old = tmp_path / "v020.npz"
    _resave(old, {k: v for k, v in arrays.items() if k not in OPTIONAL})
    rec = load_recording(old)
    assert not set(OPTIONAL) & set(rec.arrays)
    np.testing.assert_array_equal(rec["pos"], arrays["pos"])
    # one of them without the others is not a recording this project wrote
    _resave(old, {k: v for k, v in arrays.items() if k != "crashed"})
    with pytest.raises(RecordingError, match="has 'contact_floor' but not 'crashed'"):
        load_recording(old)
    _resave(old, dict(arrays, clearance=arrays["clearance"].astype(np.float32)))
    with pytest.raises(RecordingError, match="'clearance' has dtype float32"):
        load_recording(old)


@pytest.mark.parametrize("kind", ["text", "npy", "pickle", "empty"])
def test_a_file_that_is_not_an_npz_archive_is_named_so(tmp_path: Path, kind: str) -> None:
    import pickle

    bad = tmp_path / f"{kind}.npz"
    if kind == "text":
        bad.write_text("time,x\n0,1\n")
    elif kind == "npy":
        with open(bad, "wb") as fh:
            np.save(fh, np.arange(3.0))
    elif kind == "pickle":
        bad.write_bytes(pickle.dumps({"pos": [1, 2, 3]}))
    else:
        bad.write_bytes(b"")
    with pytest.raises(RecordingError) as err:
        load_recording(bad)
    msg = str(err.value)
    assert msg == f"{bad}: not an .npz archive (an mjswarm recording is one)"
    assert "allow_pickle" not in msg


def test_an_npz_holding_python_objects_is_refused_without_unpickling(tmp_path: Path) -> None:
    bad = tmp_path / "objects.npz"
    np.savez(bad, meta=np.array([{"schema_version": 2}], dtype=object))
    with pytest.raises(RecordingError, match="holds pickled Python objects") as err:
        load_recording(bad)
    assert "allow_pickle" not in str(err.value)


def test_rejects_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="no such recording"):
        load_recording(tmp_path / "nothing.npz")


# -------------------------------------------------------------- decimation
def test_record_hz_decimates(tmp_path: Path, tiny_yaml: Path, arrays: dict, cli_rc) -> None:
    out = tmp_path / "slow.npz"
    assert cli_rc("sim", tiny_yaml, "--out", out, "--seed", SEED, "--record-hz", 20, "-q") == 0
    rec = load_recording(out)
    # 20 Hz from 100 Hz: one sample in 5, 2 s -> 40 ticks kept + the initial state
    assert rec["time"].shape == (41,)
    np.testing.assert_allclose(np.diff(rec["time"]), 0.05, atol=1e-12)
    assert rec.meta["record_dt"] == pytest.approx(0.05)
    # row k of both is the state at 0.05 k s and the command of the tick starting there
    for key in ("time", "pos", "quat", "vel", "omega", "obstacle_pos", *COMMAND_KEYS):
        np.testing.assert_array_equal(rec[key], arrays[key][::5], err_msg=key)
    assert np.isnan(rec["rotor_speed"][-1]).all()  # t = 2 s: the final state


# ---------------------------------------------------------- row convention
def test_row_zero_holds_the_first_ticks_command_and_the_final_row_none(arrays: dict) -> None:
    # the first tick's rotor speeds are flown from t = 0: no zero sample at the start
    assert np.all(arrays["rotor_speed"][0] > 100.0)
    assert np.all(arrays["wrench"][0, :, 0] > 1.0)
    # nothing is commanded after the final state: NaN, not a repeated or zero command
    for key in COMMAND_KEYS:
        assert np.isnan(arrays[key][-1]).all(), key
        assert np.isfinite(arrays[key][-2]).all(), key
    for key in ("time", "pos", "quat", "vel", "omega", "obstacle_pos", "target_pos"):
        assert np.isfinite(arrays[key][-1]).all(), key


class _Rigid:
    """The recorded drones as free rigid bodies of ``scene_xml``, flown under given wrenches.

    Thrust ``U1`` along the body z axis (the axis is re-read before every physics step),
    body torques ``U2..U4`` plus the rotors' gyroscopic torque, as the paper's eq. 4.
    """

    def __init__(self, rec: Recording) -> None:
        from mjswarm.vehicle.airframe import Airframe

        self.model = mujoco.MjModel.from_xml_string(str(rec["scene_xml"]))
        self.data = mujoco.MjData(self.model)
        self.n = rec.n
        self.airframe = Airframe.from_model(self.model, prefix="drone0/")
        self.substeps = int(round(rec.meta["dt_control"] / rec.meta["dt_physics"]))

    def fly(self, rec: Recording, k: int, wrench: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Start from the state of row ``k``; one control period per row of ``wrench``."""
        m, d, n = self.model, self.data, self.n
        mujoco.mj_resetData(m, d)
        q, v = d.qpos[: 7 * n].reshape(n, 7), d.qvel[: 6 * n].reshape(n, 6)
        f = d.qfrc_applied[: 6 * n].reshape(n, 6)
        q[:, :3], q[:, 3:], v[:, :3], v[:, 3:] = (
            rec[x][k] for x in ("pos", "quat", "vel", "omega")
        )
        mujoco.mj_forward(m, d)
        for w, s in zip(wrench, speed, strict=True):
            spin = self.airframe.rotor_inertia * (s @ self.airframe.rotor_spin)
            f[:, 3] = w[:, 1] + spin * v[:, 4]
            f[:, 4] = w[:, 2] - spin * v[:, 3]
            f[:, 5] = w[:, 3]
            for _ in range(self.substeps):
                mujoco.mj_step1(m, d)
                f[:, :3] = d.xmat[1 : n + 1].reshape(n, 3, 3)[:, :, 2] * w[:, :1]
                mujoco.mj_step2(m, d)
        return d.qpos[: 7 * n].reshape(n, 7).copy()


def _tilt_deg(q1: np.ndarray, q2: np.ndarray) -> float:
    """Largest rotation angle between two sets of unit quaternions [deg]."""
    # |q1 - q2| = 2 sin(angle / 4) for unit quaternions of the same sign (well conditioned)
    sign = np.where(np.sum(q1 * q2, axis=-1) < 0, -1.0, 1.0)[..., None]
    chord = np.linalg.norm(q1 - sign * q2, axis=-1)
    return float(np.rad2deg(4 * np.arcsin(np.clip(chord / 2, 0.0, 1.0))).max())


def test_row_k_state_under_row_k_command_integrates_to_row_k_plus_1(recorded: Path) -> None:
    rec = load_recording(recorded)
    body = _Rigid(rec)
    w, s = rec["wrench"], rec["rotor_speed"]
    t = rec["time"].shape[0]
    # one control period from every row, under that row's command: row k + 1
    for k in range(0, t - 1, 7):
        q = body.fly(rec, k, w[k : k + 1], s[k : k + 1])
        np.testing.assert_allclose(q[:, :3], rec["pos"][k + 1], rtol=0, atol=1e-9)
        assert _tilt_deg(q[:, 3:], rec["quat"][k + 1]) < 1e-6
    # one second open loop from the initial state under rows 0-99: row 100
    q = body.fly(rec, 0, w[:100], s[:100])
    np.testing.assert_allclose(q[:, :3], rec["pos"][100], rtol=0, atol=1e-8)
    assert _tilt_deg(q[:, 3:], rec["quat"][100]) < 1e-6
    # the neighbouring row's commands (the old, off-by-one reading) miss by degrees
    q = body.fly(rec, 0, w[1:101], s[1:101])
    assert _tilt_deg(q[:, 3:], rec["quat"][100]) > 2.0


# ------------------------------------------------------------- version 1
def _as_version_1(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """What mjswarm 0.1 wrote for the same run: row k's command is the tick ending at time[k]."""
    v1 = dict(arrays)
    for key in COMMAND_KEYS:
        old = np.empty_like(arrays[key])
        old[1:] = arrays[key][:-1]
        # row 0: zero rotor speeds and wrench; references repeated from row 1
        old[0] = 0.0 if key in ("rotor_speed", "wrench") else arrays[key][0]
        v1[key] = old
    meta = json.loads(str(arrays["meta"]))
    del meta["truncated"]
    v1["meta"] = np.array(json.dumps(dict(meta, schema_version=1)))
    return v1


@pytest.fixture(scope="module")
def version_1(recorded: Path, arrays: dict) -> Path:
    path = recorded.with_name("tiny_v1.npz")
    _resave(path, _as_version_1(arrays))
    return path


def test_version_1_is_converted_to_version_2_rows(version_1: Path, arrays: dict) -> None:
    rec = load_recording(version_1)
    assert rec.meta["converted_from"] == 1
    assert rec.meta["schema_version"] == 2 and rec.meta["truncated"] is False
    assert json.loads(str(rec["meta"]))["converted_from"] == 1
    for key in arrays:
        if key != "meta":
            np.testing.assert_array_equal(rec[key], arrays[key], err_msg=key)


def test_version_1_replays_plots_and_reports(version_1: Path, tmp_path: Path, cli) -> None:
    from mjswarm.viz.replay import load_replay

    rep = load_replay(version_1)
    assert rep.times.shape == (T_FULL,)
    rc, out, err = cli("plot", version_1, "-o", tmp_path / "figs")
    assert rc == 0, err
    assert len(list((tmp_path / "figs").glob("*.png"))) == 8
    rc, out, err = cli("report", version_1, "--json")
    assert rc == 0, err
    assert json.loads(out)["drones"] == N


# ------------------------------------------------ Python API and truncation
@pytest.fixture(scope="module")
def tiny_scene(tiny_yaml: Path) -> mjswarm.Scene:
    return mjswarm.load_scene(tiny_yaml)


def test_in_memory_recording_equals_the_saved_file(tiny_scene, tmp_path: Path) -> None:
    sim = mjswarm.Simulation(tiny_scene)
    rec = Recorder.for_scene(tiny_scene)
    sim.run(0.5, [rec])
    mem = rec.recording()
    assert isinstance(mem, Recording) and mem.n == N and mem["pos"].shape == (51, N, 3)
    rec.save(tmp_path / "r.npz")
    disk = load_recording(tmp_path / "r.npz")
    assert mem.meta == disk.meta
    assert mem.meta["scene"] == tiny_scene.source
    assert set(mem.arrays) == set(disk.arrays) == set(REQUIRED) | set(OPTIONAL)
    for key in (*REQUIRED, *OPTIONAL):
        np.testing.assert_array_equal(mem[key], disk[key], err_msg=key)


def test_an_interrupted_run_saves_a_valid_truncated_recording(tiny_scene, tmp_path: Path) -> None:
    full = Recorder.for_scene(tiny_scene)
    mjswarm.Simulation(tiny_scene).run(2.0, [full])
    cut = Recorder.for_scene(tiny_scene)
    mjswarm.Simulation(tiny_scene).run(2.0, [cut], stop=lambda sim: sim.tick_count >= 37)
    cut.save(tmp_path / "cut.npz", truncated=True)
    rec = load_recording(tmp_path / "cut.npz")
    assert rec.truncated and rec.meta["truncated"] is True
    # 37 ticks: the initial state and the 37 states they reached, up to t = 0.37 s
    assert rec["time"].shape == (38,)
    assert rec["time"][-1] == pytest.approx(0.37)
    whole = full.arrays
    for key in ("time", "pos", "quat", "vel", "omega", "obstacle_pos", "contact_drone"):
        np.testing.assert_array_equal(rec[key], whole[key][:38], err_msg=key)
    for key in COMMAND_KEYS:  # the commands of rows 0-36; none after the last state
        np.testing.assert_array_equal(rec[key][:-1], whole[key][:37], err_msg=key)
        assert np.isnan(rec[key][-1]).all()
    cut.save(tmp_path / "whole.npz")
    assert load_recording(tmp_path / "whole.npz").meta["truncated"] is False


# ------------------------------------------------------------------ memory
@pytest.mark.parametrize("touch_bytes", [1, record.TOUCH_BYTES])
def test_small_chunks_record_the_same_rows(
    tiny_scene, monkeypatch, tmp_path: Path, touch_bytes: int
) -> None:
    one = Recorder.for_scene(tiny_scene)
    mjswarm.Simulation(tiny_scene).run(2.0, [one])
    monkeypatch.setattr(record, "CHUNK_BYTES", 1)  # 16 rows a chunk: 13 chunks for 201 rows
    # the next chunk written 2 rows per row recorded (1), or all at once when needed (default)
    monkeypatch.setattr(record, "TOUCH_BYTES", touch_bytes)
    many = Recorder(None)
    mjswarm.Simulation(tiny_scene).run(2.0, [many])
    many.save(tmp_path / "many.npz")  # streamed chunk by chunk
    saved = load_recording(tmp_path / "many.npz")
    joined = many.arrays
    for key, value in one.arrays.items():
        np.testing.assert_array_equal(joined[key], value, err_msg=key)
        np.testing.assert_array_equal(saved[key], value, err_msg=key)


def test_rows_read_across_chunks_while_recording(tiny_scene, monkeypatch) -> None:
    from mjswarm.sim.hooks import HookBase

    monkeypatch.setattr(record, "CHUNK_BYTES", 1)  # 16 rows a chunk
    rec = Recorder(None)
    read: list[dict[str, np.ndarray]] = []

    class Reader(HookBase):  # reads what was recorded up to each tick, as a viewer would
        def after_tick(self, sim: object) -> None:
            had = sum(r["time"].shape[0] for r in read)
            read.append(rec.rows(had, rec.samples))

    mjswarm.Simulation(tiny_scene).run(0.5, [rec, Reader()])
    assert rec.samples == 51 and len(rec._chunks["time"]) == 4
    whole = rec.arrays
    assert [r["time"].shape[0] for r in read[:3]] == [2, 1, 1]  # the first: rows 0 and 1
    for key in ("time", "pos", "quat", "obstacle_pos", "clearance", "contact_drone"):
        got = np.concatenate([r[key] for r in read])
        np.testing.assert_array_equal(got, whole[key], err_msg=key)
    np.testing.assert_array_equal(rec.rows(10, 40)["pos"], whole["pos"][10:40])
    assert rec.rows(49, 99)["time"].shape == (2,)  # no further than recorded


def test_memory_grows_with_the_samples_not_the_duration(tiny_scene) -> None:
    import tracemalloc

    # 2000 s would be 200 001 rows, about 170 MiB; 0.2 s of it fit in one 8 MiB chunk (and
    # the next one, allocated ahead)
    assert 200_001 * sample_bytes(N, M) > 150 * 2**20
    rec = Recorder.for_scene(tiny_scene, duration=2000.0)
    sim = mjswarm.Simulation(tiny_scene)
    tracemalloc.start()
    try:
        sim.run(0.2, [rec])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 32 * 2**20
    assert rec.samples == 21


def test_a_recording_too_large_is_refused_before_any_tick(tiny_scene) -> None:
    # 2 s: 201 rows of sample_bytes(3, 2) bytes, above a 100 kB limit
    need = 201 * sample_bytes(N, M)
    assert need > 100_000
    with pytest.raises(ConfigError, match=r"would take about [\d.]+ KiB, more than the limit of "
                       r"97\.7 KiB \(max_bytes\)"):  # fmt: skip
        Recorder.for_scene(tiny_scene, max_bytes=100_000)
    with pytest.raises(ConfigError, match=r"1e\+09 s .* TiB.*half the physical memory"):
        Recorder.for_scene(tiny_scene, duration=1e9)
    # without the scene up front: refused when the run starts, before its first tick
    sim = mjswarm.Simulation(tiny_scene)
    with pytest.raises(ConfigError, match="would take about"):
        sim.run(1.0, [Recorder(1e9)])
    assert sim.tick_count == 0


def test_a_run_longer_than_announced_stops_at_the_limit(tiny_scene, tmp_path: Path) -> None:
    rec = Recorder(None, max_bytes=50_000)
    sim = mjswarm.Simulation(tiny_scene)
    with pytest.raises(ConfigError, match=r"reached its limit of 48\.8 KiB \(max_bytes\)"):
        sim.run(2.0, [rec])
    # the samples kept fill the budget (57 would be 50 046 bytes)
    assert 40 <= rec.samples and rec.samples * sample_bytes(N, M) <= 50_000
    rec.save(tmp_path / "kept.npz", truncated=True)  # what was kept is still a recording
    assert load_recording(tmp_path / "kept.npz")["time"].shape == (rec.samples,)


def test_cli_refuses_a_recording_that_would_not_fit(tiny_yaml: Path, tmp_path: Path, cli) -> None:
    out = tmp_path / "huge.npz"
    rc, _, err = cli("sim", tiny_yaml, "--duration", "1e9", "--out", out, "-q")
    assert rc == 2
    assert "would take about" in err and "TiB" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


# -------------------------------------------------------- exact clearance
@pytest.fixture(scope="module")
def box_and_cylinder() -> Recording:
    # two drones fly 10 s towards (16, 0, 3) past a box (half sizes 1, 1, 3) at (7, 2.6, 3)
    # and a full-height cylinder (radius 0.6 m) at (11, -2.2, 3), about 1.4 m from each
    mission = mjswarm.mission_from_dict(
        {
            "name": "box_and_cylinder",
            "timing": {"duration": 10.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20, -20, 0], "upper": [30, 20, 20]},
            "drones": {"start": [[0, 0, 3], [-3, 0, 3]]},
            "formation": {"offsets": [[0, 0, 0], [-3, 0, 0]]},
            "leader": {"path": "target", "speed": 2.0},
            "target": {"pos": [16, 0, 3]},
            "obstacles": [
                {"shape": "box", "half_size": [1, 1, 3], "pos": [7, 2.6, 3]},
                {"shape": "cylinder", "radius": 0.6, "half_height": 3, "pos": [11, -2.2, 3]},
            ],
            "controller": {"type": "baseline"},
        }
    )
    scene = mjswarm.build_scene(mission)
    rec = Recorder.for_scene(scene)
    mjswarm.Simulation(scene).run(10.0, [rec])
    return rec.recording()


def test_metrics_clearance_agrees_with_an_offline_evaluation_of_the_poses(
    box_and_cylinder: Recording,
) -> None:
    from mjswarm.io.metrics import compute_metrics, evaluate_clearance

    rec = box_and_cylinder
    reach = rec.meta["clearance_range"]
    recorded = rec["clearance"]
    # the scene rebuilt from scene_xml alone, the recorded poses put in, measured again
    offline = evaluate_clearance(rec)
    assert offline.source == "exact" and np.isfinite(offline.obstacle).all()
    seen = np.isfinite(recorded)
    assert seen.mean() > 0.5  # most rows have an obstacle within the 8.3 m
    np.testing.assert_array_equal(seen, offline.obstacle < reach)
    assert np.abs(recorded[seen] - offline.obstacle[seen]).max() < 0.01
    assert np.abs(rec["floor_clearance"] - offline.floor).max() < 0.01
    m = compute_metrics(rec)
    assert m["clearance"]["source"] == "recorded"
    assert m["min_clearance"] == pytest.approx(offline.obstacle.min(), abs=0.01)
    assert 0.5 < m["min_clearance"] < 3.0  # it came close to a surface, without touching
    assert m["min_floor_clearance"] == pytest.approx(offline.floor.min(), abs=0.01)
    assert m["collisions"]["total"] == 0 and m["crashes"] == [] and m["success"] is True


def test_recorded_clearance_agrees_with_mujoco_pair_distances(box_and_cylinder) -> None:
    # a third way: MuJoCo's pair distance (mj_geomDistance) from each drone's collision
    # geom to each obstacle's geom, on a plain model compiled from scene_xml
    rec = box_and_cylinder
    model = mujoco.MjModel.from_xml_string(str(rec["scene_xml"]))
    data = mujoco.MjData(model)
    geom, body = mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_BODY
    drones = [mujoco.mj_name2id(model, geom, f"drone{i}/collision") for i in range(2)]
    obstacles = [
        int(model.body_geomadr[mujoco.mj_name2id(model, body, f"obstacle{j}")]) for j in range(2)
    ]
    reach = rec.meta["clearance_range"]
    for k in range(0, rec["time"].shape[0], 25):
        data.qpos[:14] = np.concatenate([rec["pos"][k], rec["quat"][k]], axis=1).ravel()
        mujoco.mj_kinematics(model, data)
        for i, g in enumerate(drones):
            dist = min(mujoco.mj_geomDistance(model, data, g, o, 50.0, None) for o in obstacles)
            if np.isfinite(rec["clearance"][k, i]):
                assert rec["clearance"][k, i] == pytest.approx(dist, abs=1e-6)
            else:
                assert dist >= reach
