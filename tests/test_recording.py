"""``mjswarm sim --out``: the recording's schema, contents and validation on load.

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
from mjswarm.errors import RecordingError
from mjswarm.io.record import REQUIRED, SCHEMA_VERSION, load_recording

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
        "drone_radius": (),
        "scene_xml": (),
        "meta": (),
    }
    assert set(expected) == set(REQUIRED)
    for key, shape in expected.items():
        assert arrays[key].shape == shape, key


def test_dtypes(arrays: dict) -> None:
    for key, (kind, ndim) in REQUIRED.items():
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
    for key in ("pos", "quat", "vel", "omega", "rotor_speed", "wrench"):
        assert np.all(np.isfinite(arrays[key])), key
    np.testing.assert_allclose(np.linalg.norm(arrays["quat"], axis=-1), 1.0, atol=1e-9)
    speed = arrays["rotor_speed"]
    assert np.all((speed >= 0.0) & (speed <= 711.3 + 1e-9))
    # the recorded wrench is what the recorded rotor speeds produce (eq. 5)
    w2 = speed[1:] ** 2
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
    np.testing.assert_allclose(arrays["wrench"][1:], u, rtol=1e-9, atol=1e-12)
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


def test_scene_xml_replays_alone(arrays: dict) -> None:
    model = mujoco.MjModel.from_xml_string(str(arrays["scene_xml"]))
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "drone2/body") == 3
    assert model.opt.timestep == pytest.approx(0.002)


def test_meta(meta: dict, recorded: Path, tiny_yaml: Path) -> None:
    assert meta["schema_version"] == SCHEMA_VERSION == 1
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
]


@pytest.mark.parametrize("key", SERIES)
def test_rejects_series_of_unequal_length(arrays: dict, tmp_path: Path, key: str) -> None:
    bad = tmp_path / "short.npz"
    _resave(bad, dict(arrays, **{key: arrays[key][:-1]}))
    with pytest.raises(RecordingError, match=rf"'{key}' has {T_FULL - 1} samples"):
        load_recording(bad)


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
    for key in ("time", "pos", "quat", "vel", "omega", "rotor_speed", "obstacle_pos"):
        np.testing.assert_array_equal(rec[key], arrays[key][::5], err_msg=key)
