"""The compiled substeps (mjswarm.kernels.substeps) against MuJoCo's Python functions and
NumPy, bit for bit: a small reference loop written here steps the same model with
``mujoco.mj_step1`` / ``mj_step2`` and NumPy's arithmetic, with moving mocap bodies, rotor
dynamics and contacts; a simulation's compiled substeps record what its Python substep loop
records (with rotor dynamics, and in the realistic preset's aerodynamics in wind, the
tick's turbulence noise picked up where a call that returned after contacts left it); a
MuJoCo error inside a compiled step is an exception, not the end of the process.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import mjswarm
from mjswarm.io.record import Recorder
from mjswarm.kernels import substeps as ks

XML = """
<mujoco>
  <option timestep="0.002" integrator="Euler"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="d0" pos="0 0 1"><freejoint/><geom type="sphere" size="0.2" mass="1"/></body>
    <body name="d1" pos="1 0 1.2"><freejoint/><geom type="box" size="0.2 0.2 0.05" mass="1"/></body>
    <body name="fixed" mocap="true" pos="-3 0 1"><geom type="sphere" size="0.1"/></body>
    <body name="wall" mocap="true" pos="1.8 0 1"><geom type="box" size="0.3 1 1"/></body>
  </worldbody>
</mujoco>
"""
N, SUBSTEPS, TICKS = 2, 5, 24
ALLOC_T = np.ascontiguousarray(
    np.array(
        [
            [2e-5, 2e-5, 2e-5, 2e-5],
            [0.0, 3e-6, 0.0, -3e-6],
            [-3e-6, 0.0, 3e-6, 0.0],
            [4e-7, -4e-7, 4e-7, -4e-7],
        ]  # fmt: skip
    ).T
)
SPIN = np.array([1.0, -1.0, 1.0, -1.0])
J_TP, A_UP, A_DOWN, W_MAX = 3e-5, math.exp(-0.002 / 0.03), math.exp(-0.002 / 0.05), 800.0


def _world() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_string(XML)
    d = mujoco.MjData(m)
    d.qvel[3:6] = [0.4, -0.3, 0.2]  # drone 0 turns: the thrust follows its z axis
    d.qvel[6:9] = [0.0, 0.0, -0.5]
    mujoco.mj_forward(m, d)
    return m, d


def _commands(tick: int) -> np.ndarray:
    base = np.array([[430.0, 460.0, 440.0, 450.0], [600.0, 300.0, 610.0, 290.0]])
    return base + 25.0 * math.sin(0.7 * tick)


def _reference(motors: bool) -> tuple[np.ndarray, np.ndarray, list[tuple[int, ...]]]:
    """Ticks of substeps with MuJoCo's Python functions and NumPy's arithmetic."""
    m, d = _world()
    qfrc = d.qfrc_applied[: 6 * N].reshape(N, 6)
    z_axis, omega = d.xmat[1 : N + 1, 2::3], d.qvel[: 6 * N].reshape(N, 6)[:, 3:6]
    step = np.array([[-0.004, 0.0, 0.0]])
    speed = np.full((N, 4), 450.0)
    contacts: list[tuple[int, ...]] = []
    for tick in range(TICKS):
        command = _commands(tick)
        applied = (command * command) @ ALLOC_T

        def wrench(w: np.ndarray, u: np.ndarray) -> np.ndarray:
            jt = J_TP * (w @ SPIN)
            qfrc[:, 3] = u[:, 1] + jt * omega[:, 1]
            qfrc[:, 4] = u[:, 2] - jt * omega[:, 0]
            qfrc[:, 5] = u[:, 3]
            return u[:, 0:1]

        if not motors:  # held for the tick, the gyroscopic term at the tick's rates
            thrust = wrench(command, applied)
        for sub in range(SUBSTEPS):
            d.mocap_pos[[1]] += step
            mujoco.mj_step1(m, d)
            if motors:  # each substep's, from the rotors' actual speeds
                thrust = wrench(speed, (speed * speed) @ ALLOC_T)
            np.multiply(z_axis, thrust, out=qfrc[:, 0:3])
            mujoco.mj_step2(m, d)
            if motors:
                decay = np.where(command > speed, A_UP, A_DOWN)
                speed -= command
                speed *= decay
                speed += command
                np.clip(speed, 0.0, W_MAX, out=speed)
            if d.ncon:
                contacts.append((tick, sub, *d.contact.geom[: d.ncon].ravel().tolist()))
    return d.qpos.copy(), d.qvel.copy(), contacts


def _call(m: mujoco.MjModel, d: mujoco.MjData, count: int, first: bool, **kw: object) -> int:
    """One call of the compiled substeps on the drones' rows of ``d``."""
    args = {
        "ids": np.zeros(0, dtype=np.int64), "step": np.zeros((0, 3)),
        "command": np.zeros((N, 4)), "applied": np.zeros((N, 4)), "speed": np.zeros((N, 4)),
        "motors": False, "thrust": np.zeros(N), **kw,
    }  # fmt: skip
    params = np.array([J_TP, A_UP, A_DOWN, W_MAX])
    air = ks.still_air()
    return int(
        ks.substeps_in_air(
            m._address,
            d._address,
            count,
            first,
            kw["ncon"],
            d.mocap_pos,
            args["ids"],
            args["step"],
            d.qfrc_applied[: 6 * N].reshape(N, 6),
            d.xmat[1 : N + 1],
            d.qvel[: 6 * N].reshape(N, 6),
            args["command"],
            args["applied"],
            args["speed"],
            SPIN,
            ALLOC_T,
            params,
            args["motors"],
            args["thrust"],
            kw["text"],
            False,  # no aerodynamics: its arrays unread
            0.0,
            np.empty((0, 7)),
            np.empty((0, 3)),
            *air[:5],
            np.empty((count, 0, 5)),
            *air[6:],
        )  # fmt: skip
    )


def _compiled(motors: bool) -> tuple[np.ndarray, np.ndarray, list[tuple[int, ...]]]:
    """The same ticks through the compiled substeps, called as the simulator calls them."""
    m, d = _world()
    step = np.array([[-0.004, 0.0, 0.0]])
    speed = np.full((N, 4), 450.0)
    ncon, text, thrust = ks.ncon_view(d), np.zeros(1024, dtype=np.uint8), np.zeros(N)
    contacts: list[tuple[int, ...]] = []
    for tick in range(TICKS):
        command = _commands(tick)
        applied = (command * command) @ ALLOC_T
        done = 0
        while done < SUBSTEPS:
            k = _call(
                m, d, SUBSTEPS - done, done == 0, ncon=ncon, text=text, ids=np.array([1]),
                step=step, command=command, applied=applied, speed=speed, motors=motors,
                thrust=thrust,
            )  # fmt: skip
            assert k > 0, ks.error_text(text)
            done += k
            assert ncon[0] == d.ncon
            if d.ncon:
                contacts.append((tick, done - 1, *d.contact.geom[: d.ncon].ravel().tolist()))
    return d.qpos.copy(), d.qvel.copy(), contacts


@pytest.mark.parametrize("motors", [False, True], ids=["held rotors", "rotor dynamics"])
def test_compiled_substeps_equal_mujocos_python_steps_bit_for_bit(motors: bool) -> None:
    qpos, qvel, contacts = _reference(motors)
    got_qpos, got_qvel, got_contacts = _compiled(motors)
    # the wall reached drone 1 (box geom 2) and drone 0 is off its start: the test saw both
    assert any(2 in c[2:] and 4 in c[2:] for c in contacts), contacts
    assert len({c[:2] for c in contacts}) > 3  # several substeps with contacts, over ticks
    np.testing.assert_array_equal(got_qpos, qpos)
    np.testing.assert_array_equal(got_qvel, qvel)
    assert got_contacts == contacts


@pytest.mark.parametrize("n", [1, 2, 6])
def test_the_rotor_wrench_sums_as_numpy_does(n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(50):
        w = rng.uniform(100.0, 900.0, (n, 4))
        qvel = rng.normal(size=(n, 6))
        omega = qvel[:, 3:6]
        qfrc, thrust = np.zeros((n, 6)), np.empty(n)
        ks.rotor_wrench(w, SPIN, J_TP, ALLOC_T, w, False, qvel, qfrc, thrust)
        torque = qfrc[:, 3:6]
        u, jt = (w * w) @ ALLOC_T, J_TP * (w @ SPIN)
        np.testing.assert_array_equal(thrust, u[:, 0])
        np.testing.assert_array_equal(torque[:, 0], u[:, 1] + jt * omega[:, 1])
        np.testing.assert_array_equal(torque[:, 1], u[:, 2] - jt * omega[:, 0])
        np.testing.assert_array_equal(torque[:, 2], u[:, 3])


def test_the_motor_step_follows_the_command_within_its_limits() -> None:
    speed = np.array([[0.0, 300.0, 900.0, np.nan], [10.0, 700.0, 0.5, 400.0]])
    command = np.array([[0.0, 100.0, 2000.0, 5.0], [-50.0, 760.0, 0.0, np.nan]])
    ks.motor_step(speed, command, 0.5, 0.25, 800.0)
    # w <- (w - c) a + c, a = 0.5 rising and 0.25 falling, within [0, 800], NaN kept
    want = np.array([[0.0, 150.0, 800.0, np.nan], [0.0, 730.0, 0.125, np.nan]])
    np.testing.assert_array_equal(speed, want)


def test_the_ncon_view_reads_mjdata() -> None:
    m, d = _world()
    view = ks.ncon_view(d)
    d.mocap_pos[1] = [1.0, 0.0, 1.2]  # the wall through drone 1
    mujoco.mj_forward(m, d)
    assert d.ncon > 0 and view[0] == d.ncon
    d.mocap_pos[1] = [5.0, 0.0, 1.0]
    mujoco.mj_forward(m, d)
    assert d.ncon == 0 and view[0] == 0


def _sweep_mission(forces: list[dict], physics: dict | None = None) -> dict:
    """Two drones hovering while a box sweeps through them (contacts, crashes); ``physics``
    replaces the rotor dynamics the mission flies with (``forces`` added to it)."""
    return {
        "name": "sweep",
        "timing": {"duration": 2.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
        "drones": {"start": [[0, 0, 3], [0, 3, 3]]},
        "formation": {"offsets": [[0, 0, 0], [0, 3, 0]]},
        "leader": {"path": "hover"},
        "apf": {"field": "off"},
        "obstacles": [
            {
                "shape": "box",
                "half_size": [0.5, 3, 3],
                "pos": [2.5, 0, 3],
                "motion": {
                    "type": "linear",
                    "velocity": [-2, 0, 0],
                    "lower": [-15, -1, 2],
                    "upper": [15, 1, 4],
                },
            }
        ],  # fmt: skip
        "physics": {**(physics or {"motors": {"enabled": True}}), "forces": forces},
    }


def _sweep(forces: list[dict], physics: dict | None = None) -> dict[str, np.ndarray]:
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(_sweep_mission(forces, physics)))
    rec = Recorder.for_scene(scene)
    sim = mjswarm.Simulation(scene)
    sim.run(scene.mission.timing.duration, [rec])
    out = rec.recording()
    crashes = {key: np.array(out.meta[key]) for key in ("crash_time", "crash_reason")}
    return {**out.arrays, **crashes}


#: the realistic preset (its aerodynamics inside the compiled substeps) in a mean wind,
#: a gust and Dryden turbulence
REALISTIC = {
    "preset": "realistic",
    "wind": {
        "mean": [1.5, -0.5, 0.0],
        "gusts": [{"start": 0.1, "duration": 0.3, "amplitude": [0, 2.0, -1.0]}],
        "turbulence": {"sigma": 1.0},
    },
}


@pytest.mark.parametrize("physics", [None, REALISTIC], ids=["rotor dynamics", "realistic"])
def test_a_simulations_compiled_substeps_record_what_its_python_loop_records(
    monkeypatch: pytest.MonkeyPatch, physics: dict | None
) -> None:
    calls = [0]
    step1 = mujoco.mj_step1

    def counted(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        calls[0] += 1
        step1(m, d)

    monkeypatch.setattr(mujoco, "mj_step1", counted)
    # rotor dynamics (and the aerodynamics), no Python force: the compiled substeps
    compiled = _sweep([], physics)
    assert calls[0] == 0  # no step through MuJoCo's Python functions
    # a constant zero force: the substeps run one at a time with Python between them
    stepwise = _sweep([{"type": "constant", "force": [0, 0, 0]}], physics)
    monkeypatch.setattr(ks, "COMPILED", False)  # where the guard cannot be built
    fallback = _sweep([], physics)
    assert calls[0] == 2 * 5 * 200  # two runs of 200 ticks of 5 substeps
    assert compiled["contact_obstacle"].any() and compiled["crashed"].any()
    assert compiled.keys() == stepwise.keys() == fallback.keys()
    for key, value in compiled.items():
        np.testing.assert_array_equal(value, fallback[key], err_msg=key)
        if key not in ("scene_xml", "meta"):  # the missions differ by the force they list
            np.testing.assert_array_equal(value, stepwise[key], err_msg=key)


def test_a_mujoco_error_in_a_compiled_step_raises_with_mujocos_message() -> None:
    m, d = _world()
    m.opt.solver = 17  # no such solver: mj_fwdConstraint calls mju_error
    d.mocap_pos[1] = [1.0, 0.0, 1.2]  # contacts, so that the constraint solver runs
    with pytest.raises(mujoco.FatalError, match="unknown solver type 17") as python:
        mujoco.mj_step(m, d)
    mujoco.mj_resetData(m, d)
    ncon, text = ks.ncon_view(d), np.zeros(1024, dtype=np.uint8)
    d.mocap_pos[1] = [1.0, 0.0, 1.2]  # contacts, so that the constraint solver runs
    assert _call(m, d, 5, True, ncon=ncon, text=text) == -1  # the first substep failed
    assert ks.error_text(text) == str(python.value)  # and the process goes on
    m.opt.solver = mujoco.mjtSolver.mjSOL_NEWTON  # a good model steps on
    assert _call(m, d, 1, True, ncon=ncon, text=text) == 1


def test_a_simulation_reports_a_mujoco_error_as_a_flight_error() -> None:
    for forces in ([], [{"type": "constant", "force": [0, 0, 0]}]):  # compiled, stepwise
        mission = _sweep_mission(forces)
        scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
        sim = mjswarm.Simulation(scene)
        sim.run(1.0)  # until the box touches the drones: the constraint solver runs
        assert sim.data.ncon
        sim.model.opt.solver = 17
        with pytest.raises(ks.MujocoError, match="unknown solver type 17"):
            sim.run(0.05)


def test_an_error_in_one_thread_leaves_another_threads_steps_alone() -> None:
    """The guard's frame is per thread (the kernel releases the GIL): a world failing on
    one thread returns its error there, while a world on another thread steps on."""
    import threading

    worlds = [_world(), _world()]
    worlds[0][0].opt.solver = 17
    for _, d in worlds:
        d.mocap_pos[1] = [1.0, 0.0, 1.2]  # contacts at every substep
    results: list[list[int]] = [[], []]
    texts = [np.zeros(1024, dtype=np.uint8) for _ in worlds]

    def fly(k: int) -> None:
        m, d = worlds[k]
        ncon = ks.ncon_view(d)
        for _ in range(200):
            results[k].append(_call(m, d, 5, True, ncon=ncon, text=texts[k]))

    threads = [threading.Thread(target=fly, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results[0] == [-1] * 200
    assert "unknown solver type 17" in ks.error_text(texts[0])
    assert all(k >= 1 for k in results[1])  # no error: substeps done (fewer after contacts)
    assert results[1][0] == 1  # the first call returned after its substep's contacts
    assert ks.error_text(texts[1]) == "unknown MuJoCo error"  # nothing written there
    assert worlds[1][1].time == pytest.approx(sum(results[1]) * 0.002)
