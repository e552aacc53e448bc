"""The compiled mixer, consensus step and planner tick (mjswarm.kernels) against references
written here, and the planner's one-call tick against the same planner's separate calls.

Each kernel is its maths' one implementation in the package; the references below are
small NumPy versions written for the test (the mixer's closed-form priority solution, the
consensus laws propagated by ``scipy.linalg.expm`` of the whole loop), held to 1e-12
relative: products may add in another order than NumPy's. The potential field is held to
hand-derived values, finite differences, brute force and a reference written in the test
in tests/test_apf.py, tests/test_surface_field.py and tests/test_fast_paths.py.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from mjswarm import kernels
from mjswarm.errors import ConfigError
from mjswarm.planning.consensus import ConsensusPlanner, leader_matrix
from mjswarm.planning.formation import Formation, slot_states
from mjswarm.planning.planner import MissionPlanner
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.mixer import Mixer

needs_numba = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")

RTOL = 1e-12


def _close(ref: np.ndarray, out: np.ndarray) -> None:
    np.testing.assert_array_equal(np.isnan(out), np.isnan(ref))
    np.testing.assert_allclose(out, ref, rtol=RTOL, atol=1e-300)


# ----------------------------------------------------------------------------- the mixer


def _mix_reference(mixer: Mixer, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The priority mixer in NumPy: roll/pitch scaled into range, then the thrust share in
    the interval where some yaw part fits, then the yaw part left (mjswarm.vehicle.mixer)."""
    alloc = mixer.airframe.allocation
    inv_t = np.linalg.solve(alloc, np.eye(4)).T
    big = mixer.airframe.max_rotor_speed**2
    plus = inv_t[3] > 0
    sign = np.where(plus, 1.0, -1.0)
    share, k = inv_t[0, 0], abs(inv_t[3, 0])
    rp = wrench[:, 1:2] * inv_t[1] + wrench[:, 2:3] * inv_t[2]
    pg, mg = rp[:, plus], rp[:, ~plus]
    p_lo, p_hi = np.minimum(pg[:, 0], pg[:, 1]), np.maximum(pg[:, 0], pg[:, 1])
    m_lo, m_hi = np.minimum(mg[:, 0], mg[:, 1]), np.maximum(mg[:, 0], mg[:, 1])
    spread = np.maximum(p_hi - p_lo, m_hi - m_lo)
    scale = np.where(spread > big, big / np.where(spread > 0, spread, 1.0), 1.0)
    rp = rp * scale[:, None]
    p_lo, p_hi, m_lo, m_hi = p_lo * scale, p_hi * scale, m_lo * scale, m_hi * scale
    t_lo, t_hi = -(p_lo + m_lo) / 2.0, big - (p_hi + m_hi) / 2.0
    t = np.minimum(np.maximum(wrench[:, 0] * share, t_lo), np.maximum(t_lo, t_hi))
    v_lo = np.maximum(-t - p_lo, t + m_hi - big)
    v_hi = np.minimum(big - t - p_hi, t + m_lo)
    v = np.minimum(np.maximum(wrench[:, 3] * k, v_lo), np.maximum(v_lo, v_hi))
    w2 = np.minimum(np.maximum(t[:, None] + rp + sign * v[:, None], 0.0), big)
    return np.sqrt(w2), w2 @ alloc.T


@needs_numba
def test_mixer_equals_a_reference() -> None:
    mixer = Mixer(Airframe.default())
    weight = mixer.airframe.weight
    rng = np.random.default_rng(3)
    k = 4000
    # hover to far beyond saturation in thrust, roll/pitch and yaw, and negative thrust
    scale = rng.uniform(0.0, 4.0, (k, 1))
    wrench = np.column_stack(
        [rng.uniform(-0.5, 4.0, k) * weight, rng.normal(size=(k, 3)) * [0.5, 0.5, 0.05] * scale]
    )
    wrench[::97] = np.nan
    wrench[5, 2] = np.inf
    with np.errstate(all="ignore"):
        speed_ref, applied_ref = _mix_reference(mixer, wrench)
        speed, applied = mixer(wrench)
    assert (speed_ref[np.isfinite(speed_ref)] <= mixer.airframe.max_rotor_speed).all()
    # the sample saturates: some drones get less than they asked for
    ok = np.isfinite(applied_ref).all(axis=1)
    assert (np.abs(applied_ref[ok] - wrench[ok]).max(axis=1) > 1e-3).sum() > k // 10
    _close(speed_ref, speed)
    np.testing.assert_array_equal(np.isnan(applied), np.isnan(applied_ref))
    np.testing.assert_allclose(applied[ok], applied_ref[ok], rtol=RTOL, atol=1e-12 * weight)
    # one drone, hover: the thrust delivered exactly; a row alone is the row of a stack
    hover = np.array([[weight, 0.0, 0.0, 0.0]])
    s, a = mixer(hover)
    np.testing.assert_allclose(a[0, 0], weight, rtol=1e-12)
    for i in (0, 1, 200):
        s1, a1 = mixer(wrench[i : i + 1])
        np.testing.assert_array_equal(s1[0], speed[i])
        np.testing.assert_array_equal(a1[0], applied[i])
    with pytest.raises(ValueError, match=r"shape \(N, 4\)"):
        mixer(np.zeros((2, 3)))


# ----------------------------------------------------------------------------- consensus


class _DenseReference:
    """The consensus laws of eqs. 22-23 over the whole loop, propagated by ``expm``.

    The state is the followers' slot error xi = reference - slot: horizontally
    [xi, xi', xi'', xi'''] with xi'''' = -sum_k beta_k H xi^(k), vertically [z, z'] with
    z'' = -H (gamma0 z + gamma1 z'); the outputs add the slots of the leader's state.
    """

    def __init__(self, c: ConsensusPlanner, pos: np.ndarray, dt: float) -> None:
        self.c = c
        h = leader_matrix(c.adjacency, leader=c.formation.leader)
        f = h.shape[0]
        b, g = c.gains.beta, c.gains.gamma
        a_h = np.zeros((4 * f, 4 * f))
        for k in range(3):
            a_h[k * f : (k + 1) * f, (k + 1) * f : (k + 2) * f] = np.eye(f)
        for k in range(4):
            a_h[3 * f :, k * f : (k + 1) * f] = -b[k] * h
        a_v = np.block([[np.zeros((f, f)), np.eye(f)], [-g[0] * h, -g[1] * h]])
        self.phi_h, self.phi_v = scipy.linalg.expm(a_h * dt), scipy.linalg.expm(a_v * dt)
        self.h, self.g, self.f = h, g, f
        fol = c.formation.followers
        self.fol = fol
        sp, _, _ = slot_states(
            c.formation, np.zeros(3), leader_vel=np.zeros(3), leader_acc=np.zeros(3),
            leader_yaw=0.0, leader_yaw_rate=0.0,
        )  # fmt: skip
        err = pos - sp
        self.xh = np.zeros((4 * f, 2))
        self.xh[:f] = err[fol, :2]
        self.xv = np.zeros(2 * f)
        self.xv[:f] = err[fol, 2]

    def step(self, lead: tuple[np.ndarray, ...], yaw: float, rate: float) -> tuple[np.ndarray, ...]:
        f = self.f
        self.xh = self.phi_h @ self.xh
        self.xv = self.phi_v @ self.xv
        ez, dez = self.xv[:f], self.xv[f:]
        ddez = -self.h @ (self.g[0] * ez + self.g[1] * dez)
        dddez = -self.h @ (self.g[0] * dez + self.g[1] * ddez)
        n = self.c.formation.n
        err = np.zeros((4, n, 3))
        err[:, self.fol, :2] = self.xh.reshape(4, f, 2)
        err[:, self.fol, 2] = np.stack([ez, dez, ddez, dddez])
        # the slots' offsets: R(psi) d and its derivatives (yaw acceleration and jerk 0)
        c, s = np.cos(yaw), np.sin(yaw)
        d = self.c.formation.offsets
        r = np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]])
        q = np.column_stack([-r[:, 1], r[:, 0], np.zeros(n)])
        rh = r * [1.0, 1.0, 0.0]
        offsets = (r, rate * q, -(rate**2) * rh, -(rate**3) * q)
        return tuple(lead[k] + offsets[k] + err[k] for k in range(4))


@needs_numba
@pytest.mark.parametrize(("n", "leader"), [(2, 0), (6, 0), (6, 2), (12, 11)])
def test_consensus_steps_equal_a_reference(n: int, leader: int) -> None:
    rng = np.random.default_rng(n)
    angle = np.arange(n) * 2.0 * np.pi / n
    offsets = np.column_stack([3.0 * np.cos(angle), 3.0 * np.sin(angle), 0.2 * angle])
    offsets -= offsets[leader]
    formation = Formation(offsets, leader, drone_radius=0.2)
    pos = offsets + rng.normal(size=(n, 3)) * 2.0
    c = ConsensusPlanner(formation)
    c.reset(pos, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.0)
    ref = _DenseReference(c, pos, 0.01)
    for step in range(200):
        t = step * 0.01
        lead = (
            np.array([np.cos(t), np.sin(t), 0.1 * t]),
            np.array([-np.sin(t), np.cos(t), 0.1]),
            np.array([-np.cos(t), -np.sin(t), 0.0]),
            np.zeros(3),
        )
        out = c.step(
            lead[0], lead[1], leader_acc=lead[2], leader_jerk=lead[3], leader_yaw=0.3,
            leader_yaw_rate=0.3, dt=0.01,
        )  # fmt: skip
        expected = ref.step(lead, 0.3, 0.3)
        for k in range(3):
            np.testing.assert_allclose(out[k], expected[k], rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(c.jerk, expected[3], rtol=RTOL, atol=1e-12)
        np.testing.assert_array_equal(out[0][leader], lead[0] + 0.0)  # the leader's own row
    # the followers moved towards their slots
    assert np.abs(out[0] - pos).max() > 0.1
    # a malformed leader vector: an error, and the state kept
    before = c.errors
    with pytest.raises(ConfigError, match="leader_vel must have shape"):
        c.step(lead[0], np.zeros(2), leader_acc=lead[2], leader_jerk=lead[3], leader_yaw=0.3,
               leader_yaw_rate=0.3, dt=0.01)  # fmt: skip
    np.testing.assert_array_equal(c.errors, before)


@needs_numba
def test_consensus_kernel_worlds_are_independent() -> None:
    """Two worlds in one call of the consensus kernel: each world's rows are its own call's."""
    from mjswarm.kernels.planner import consensus_step

    rng = np.random.default_rng(5)
    n, f = 5, 4
    args = [
        rng.normal(size=s)
        for s in ((2, 4 * f, 2), (2, 2 * f), (2, 4 * f, 4 * f), (2, 2 * f, 2 * f), (2, f, f))
    ]
    gamma = rng.uniform(1, 4, (2, 2))
    rows = np.array([[1, 2, 3, 4], [0, 1, 3, 4]])
    offset, lead = rng.normal(size=(2, 4, n, 3)), rng.normal(size=(2, 4, 3))
    jerk = np.zeros((2, n, 3))
    xh, xv = args[0].copy(), args[1].copy()
    both = consensus_step(jerk, xh, xv, *args[2:], gamma, rows, offset, lead)
    for w in (0, 1):
        jerk1 = np.zeros((1, n, 3))
        xh1, xv1 = args[0][w : w + 1].copy(), args[1][w : w + 1].copy()
        sl = slice(w, w + 1)
        one = consensus_step(
            jerk1, xh1, xv1, *(a[sl] for a in args[2:]), gamma[sl], rows[sl], offset[sl], lead[sl]
        )
        np.testing.assert_array_equal(one[:, 0], both[:, w])
        np.testing.assert_array_equal(jerk1[0], jerk[w])
        np.testing.assert_array_equal(xh1[0], xh[w])
        np.testing.assert_array_equal(xv1[0], xv[w])
        # and the product is the transition's: xh <- phi_h xh
        np.testing.assert_allclose(xh[w], args[2][w] @ args[0][w], rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------- the planner


def _planner_runs(scene: Path, ticks: int, fused: bool) -> list[tuple[np.ndarray, ...]]:
    """The references (and the consensus jerk) of ``ticks`` ticks; the last entry of each
    is the number of surface pairs the world's query gave."""
    from mjswarm.experiments.runs import prepare
    from mjswarm.sim.simulation import Simulation

    sim = Simulation(prepare(str(scene), physics="ideal", planner="paper"))
    planner = sim.planner
    assert isinstance(planner, MissionPlanner)
    assert planner._fused  # the paper's missions take the one-call tick
    planner._fused = fused
    got: list[tuple[np.ndarray, ...]] = []
    plan = planner.plan

    def record(state, world):  # type: ignore[no-untyped-def]
        ref = plan(state, world)
        surfaces = np.array(len(world.proximity.surfaces))
        got.append((ref.pos, ref.vel, ref.acc, ref.yaw, ref.yaw_rate, planner.consensus.jerk,
                    surfaces))  # fmt: skip
        return ref

    planner.plan = record  # type: ignore[method-assign]
    sim.run(ticks * sim.dt_control, [])
    return got


@needs_numba
@pytest.mark.parametrize(
    "name", ["hexagon_dynamic.xml", "square_static.xml", "formation_s_path.yaml"]
)
def test_one_call_tick_equals_the_separate_calls(name: str, repo_root: Path) -> None:
    """The paper planner's tick in one kernel call equals the same tick made of the
    consensus step, the surface field, the field and the reference update called apart
    (the path the planners that choose their own goals take), bit for bit: obstacles near,
    and a leader on an S path turning its heading."""
    scene = repo_root / "scenes" / name
    fused = _planner_runs(scene, 400, True)
    apart = _planner_runs(scene, 400, False)
    assert len(fused) == len(apart) == 400
    for a, b in zip(fused, apart):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    # the references moved; surfaces were in the field's range (obstacles), or the leader
    # turned (the slots' offsets rotating)
    assert np.abs(fused[-1][0] - fused[0][0]).max() > 1.0
    if "path" in name:  # a new heading, so new slot offsets, at almost every tick
        assert len({float(tick[3][0]) for tick in fused}) > 300
    else:
        assert sum(int(tick[-1]) for tick in fused) > 100


@needs_numba
def test_planner_tick_worlds_are_independent(repo_root: Path) -> None:
    """Two worlds in one call of ``paper_tick`` give each world's rows of its own call."""
    from mjswarm.experiments.runs import prepare
    from mjswarm.kernels import planner as kern
    from mjswarm.sim.simulation import Simulation

    sims = []
    for seconds in (3.0, 5.0):  # two instants of the mission: different states and pairs
        sim = Simulation(prepare(str(repo_root / "scenes" / "hexagon_dynamic.xml")))
        sim.run(seconds, [])
        sims.append(sim)
    calls = []
    for sim in sims:
        p, state, world = sim.planner, sim.drone_state(), sim.world_state()
        assert isinstance(p, MissionPlanner) and world.obstacle_inset is not None
        assert isinstance(p.consensus, ConsensusPlanner)
        pairs = world.proximity.pairs
        assert len(pairs) > 0
        p._offset_w[0] = p.consensus.offset_stack(p.yaw0, 0.0)
        p._scalars[0, kern.GOAL_X : kern.GOAL_X + 3] = world.target_pos
        calls.append(
            [
                *(x.copy() for x in (p._mem[0], p._mem[1], p._mem[2])),
                *(x.copy() for x in p._consensus_w),
                p._offset_w,
                state.pos[None],
                state.vel[None],
                pairs.drone,
                pairs.other,
                pairs.dist,
                pairs.direction,
                pairs.point_other,
                world.obstacle_vel[None],
                world.obstacle_inset[None],
                p._cap_w,
                p._gains_w,
                p._floor_gains_w,
                p._scalars.copy(),
                p._flags.copy(),
            ]  # fmt: skip
        )
    alone = []
    for args in calls:
        mine = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        alone.append((kern.paper_tick(*mine), mine))
    # both worlds stacked: the world axis concatenated, the pairs listed one world after the
    # other, each world's first pair in its flags
    stacked = [np.concatenate([a, b]) for a, b in zip(*calls)]
    stacked[-1][1, kern.PAIRS_START] = calls[0][14].shape[0]  # world 1's first pair
    (out, yaws) = kern.paper_tick(*stacked)
    for w, ((one_out, one_yaws), mine) in enumerate(alone):
        np.testing.assert_array_equal(out[:, w], one_out[:, 0])
        np.testing.assert_array_equal(yaws[:, w], one_yaws[:, 0])
        for k in range(0, 6):  # the memory advanced in place alike
            np.testing.assert_array_equal(stacked[k][w], mine[k][0])


# ----------------------------------------------------------------------------- no numba


def test_a_command_line_run_without_numba(tmp_path: Path, tiny_yaml: Path, repo_root: Path):
    """``mjswarm sim`` in a fresh process where numba cannot be imported at all: the kernels
    need it, so the run stops with one line naming it (exit code 2), no traceback."""
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "numba.py").write_text("raise ImportError('numba blocked by the test')\n")
    out = tmp_path / "run.npz"
    paths = os.pathsep.join([str(blocker), str(repo_root), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=paths)
    argv = [sys.executable, "-m", "mjswarm.cli", "sim", str(tiny_yaml), "--out", str(out)]
    proc = subprocess.run(
        [*argv, "--duration", "0.3", "-q"], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 2, proc.stderr
    assert "numba cannot be imported" in proc.stderr and "required" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()
    code = "import mjswarm.kernels as k; print(k.available())"
    probe = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60
    )
    assert probe.stdout.split() == ["False"], probe.stderr


_NOTICE_CHILD = """
import sys
sys.path.insert(0, sys.argv[1])
from mjswarm.cli import logs
logs.tell_compiling()
logs.tell_compiling()  # asked twice: still one line
import cached_kernel
cached_kernel.double(1.5)
print("loaded", file=sys.stderr, flush=True)
if sys.argv[2] == "off":
    logs.tell_compiling(False)  # as -q, or a command's end
if sys.argv[2] in ("more", "off"):
    from numba import njit

    @njit
    def one(x):
        return x + 1.0

    @njit
    def two(x):
        return x + 2.0

    one(1.0), two(1.0)
"""


@needs_numba
def test_the_compiling_notice_shows_while_numba_compiles(tmp_path: Path, repo_root: Path):
    """The command line's one line (``logs.tell_compiling``) comes when a kernel is compiled
    (an empty cache, or a function the cache lacks), once however often it was asked for,
    never when the kernels load from the cache, and not once it is turned off."""
    from mjswarm.cli import logs

    (tmp_path / "cached_kernel.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef double(x):\n    return 2.0 * x\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(repo_root), env.get("PYTHONPATH", "")])

    def run(mode: str) -> list[str]:
        argv = [sys.executable, "-c", _NOTICE_CHILD, str(tmp_path), mode]
        proc = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=120)
        assert proc.returncode == 0, proc.stderr
        return proc.stderr.splitlines()

    assert run("cached") == [logs.COMPILING, "loaded"]  # the cache empty: compiled
    assert run("cached") == ["loaded"]  # loaded from the cache: nothing said
    assert run("more") == ["loaded", logs.COMPILING]  # two new functions: one line
    assert run("off") == ["loaded"]
