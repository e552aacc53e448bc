"""Tests of mjswarm.planning.formation: slot geometry, gain conditions and the consensus planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.planning.consensus import (
    ConsensusGains,
    ConsensusPlanner,
    check_gains,
    default_adjacency,
    leader_matrix,
)
from mjswarm.planning.formation import Formation, slot_error, slot_states
from mjswarm.planning.paths import PathSample, Spiral

R = 0.3  # drone radius [m] used throughout


def _square() -> Formation:
    return Formation.shape("square", 4, spacing=10.0, drone_radius=R)


def _hexagon() -> Formation:
    return Formation.shape("hexagon", 6, spacing=10.0, drone_radius=R)


# --------------------------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("yaw_deg", "expected_behind", "expected_left_up"),
    [
        (0.0, [-10.0, 0.0, 0.0], [0.0, 5.0, 1.0]),
        (90.0, [0.0, -10.0, 0.0], [-5.0, 0.0, 1.0]),
        (180.0, [10.0, 0.0, 0.0], [0.0, -5.0, 1.0]),
    ],
)
def test_slot_positions_for_rotated_leader(yaw_deg, expected_behind, expected_left_up):
    form = Formation.from_offsets([[0, 0, 0], [-10, 0, 0], [0, 5, 1]], drone_radius=R)
    lp = np.array([3.0, -4.0, 12.0])
    pos, vel, acc = slot_states(
        form,
        lp,
        leader_vel=np.zeros(3),
        leader_acc=np.zeros(3),
        leader_yaw=math.radians(yaw_deg),
        leader_yaw_rate=0.0,
    )
    np.testing.assert_allclose(pos[0], lp, atol=1e-12)
    np.testing.assert_allclose(pos[1], lp + expected_behind, atol=1e-12)
    np.testing.assert_allclose(pos[2], lp + expected_left_up, atol=1e-12)
    np.testing.assert_array_equal(vel, 0.0)
    np.testing.assert_array_equal(acc, 0.0)


def test_outer_follower_flies_faster_on_a_turn():
    # leader at 2 m/s along +x turning left at 0.2 rad/s; followers 10 m right and left
    form = Formation.from_offsets([[0, 0, 0], [0, -10, 0], [0, 10, 0]], drone_radius=R)
    vl = np.array([2.0, 0.0, 0.0])
    al = np.array([0.0, 0.4, 0.0])  # v * psi' for a coordinated turn
    pos, vel, acc = slot_states(
        form,
        np.zeros(3),
        leader_vel=vl,
        leader_acc=al,
        leader_yaw=0.0,
        leader_yaw_rate=0.2,
    )
    assert np.linalg.norm(vel[1]) == pytest.approx(2.0 + 10.0 * 0.2)  # outer: 4 m/s
    assert np.linalg.norm(vel[2]) == pytest.approx(2.0 - 10.0 * 0.2)  # inner: 0 m/s
    np.testing.assert_allclose(vel[1], [4.0, 0.0, 0.0], atol=1e-12)
    # centripetal term -psi'^2 r on top of the leader's acceleration
    np.testing.assert_allclose(acc[1], al + [0.0, 0.04 * 10.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(acc[2], al + [0.0, -0.04 * 10.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(vel[0], vl)
    np.testing.assert_allclose(acc[0], al)


def _turning_leader(t: np.ndarray):
    """A smooth leader trajectory with exact derivatives (position and an independent yaw)."""
    pos = np.stack([t**2 / 4, 3 * np.sin(t), 0.5 * t + 10], axis=-1)
    vel = np.stack([t / 2, 3 * np.cos(t), 0.5 + 0 * t], axis=-1)
    acc = np.stack([0.5 + 0 * t, -3 * np.sin(t), 0 * t], axis=-1)
    yaw = 0.3 * t + 0.8 * np.sin(0.7 * t)
    yaw_rate = 0.3 + 0.56 * np.cos(0.7 * t)
    yaw_acc = -0.392 * np.sin(0.7 * t)
    return pos, vel, acc, yaw, yaw_rate, yaw_acc


def test_slot_state_derivatives_match_finite_differences():
    form = _hexagon()
    t = np.linspace(0.3, 9.0, 40)
    h = 1e-4

    def states(tt):
        p, v, a, y, yr, ya = _turning_leader(tt)
        return slot_states(
            form,
            p,
            leader_vel=v,
            leader_acc=a,
            leader_yaw=y,
            leader_yaw_rate=yr,
            leader_yaw_acc=ya,
        )

    pos, vel, acc = states(t)
    assert pos.shape == (40, 6, 3)
    pp, vp, _ = states(t + h)
    pm, vm, _ = states(t - h)
    np.testing.assert_allclose((pp - pm) / (2 * h), vel, atol=2e-6)
    np.testing.assert_allclose((vp - vm) / (2 * h), acc, atol=2e-6)
    # the batched call equals one call per sample
    p, v, a, y, yr, ya = _turning_leader(t)
    k = 17
    single = slot_states(
        form,
        p[k],
        leader_vel=v[k],
        leader_acc=a[k],
        leader_yaw=y[k],
        leader_yaw_rate=yr[k],
        leader_yaw_acc=ya[k],
    )
    np.testing.assert_array_equal(single[0], pos[k])
    np.testing.assert_array_equal(single[2], acc[k])


def test_slot_error_is_distance_from_slot():
    form = _square()
    t = 5
    lp = np.tile([1.0, 2.0, 10.0], (t, 1))
    yaw = np.linspace(0, np.pi, t)
    slots, _, _ = slot_states(
        form,
        lp,
        leader_vel=np.zeros(3),
        leader_acc=np.zeros(3),
        leader_yaw=yaw,
        leader_yaw_rate=0.0,
    )
    pos = slots.copy()
    pos[:, 1] += [3.0, 4.0, 0.0]
    pos[:, 2, 2] -= 2.0
    err = slot_error(pos, lp, leader_yaw=yaw, formation=form)
    assert err.shape == (t, 4)
    np.testing.assert_allclose(err[:, 1], 5.0)
    np.testing.assert_allclose(err[:, 2], 2.0)
    np.testing.assert_allclose(err[:, 3], 0.0, atol=1e-12)
    np.testing.assert_array_equal(err[:, 0], 0.0)


# --------------------------------------------------------------------------------------------
# constructors and validation
# --------------------------------------------------------------------------------------------


def test_from_polar_matches_eqs_11_12():
    form = Formation.from_polar(
        [(10.0, math.pi, 0.0), (5.0, math.pi / 2, 1.0), (8.0, -math.pi / 4, -1.0)],
        leader=1,
        drone_radius=R,
    )
    expected = [
        [-10.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 5.0, 1.0],
        [8 / math.sqrt(2), -8 / math.sqrt(2), -1.0],
    ]
    np.testing.assert_allclose(form.offsets, expected, atol=1e-12)
    assert form.leader == 1
    np.testing.assert_allclose(form.polar[0], [10.0, math.pi, 0.0])


def test_from_expected_final_mission_1():
    finals = np.array([[7, 20, 15], [-3, 10, 15], [7, 10, 15], [-3, 20, 15]], dtype=float)
    form = Formation.from_expected_final(finals, leader=0, drone_radius=R)
    np.testing.assert_allclose(
        form.offsets, [[0, 0, 0], [-10, -10, 0], [0, -10, 0], [-10, 0, 0]], atol=1e-12
    )
    turned = Formation.from_expected_final(finals, leader=0, leader_yaw=math.pi / 2, drone_radius=R)
    np.testing.assert_allclose(
        turned.offsets, [[0, 0, 0], [-10, 10, 0], [-10, 0, 0], [0, 10, 0]], atol=1e-12
    )
    # the slots at the leader's end state are the expected end positions
    for form_, yaw in ((form, 0.0), (turned, math.pi / 2)):
        pos, _, _ = slot_states(
            form_,
            finals[0],
            leader_vel=np.zeros(3),
            leader_acc=np.zeros(3),
            leader_yaw=yaw,
            leader_yaw_rate=0.0,
        )
        np.testing.assert_allclose(pos, finals, atol=1e-12)


def test_named_shapes():
    sq = _square()
    np.testing.assert_allclose(sq.offsets, [[0, 0, 0], [0, 10, 0], [-10, 0, 0], [-10, 10, 0]])
    hexa = Formation.shape("hexagon", 7, spacing=4.0, drone_radius=R)
    np.testing.assert_allclose(np.linalg.norm(hexa.offsets[1:], axis=1), 4.0)
    # regular: neighbours on the ring are one side apart
    ring = hexa.offsets[1:]
    d = np.linalg.norm(ring[:, None] - ring[None], axis=-1)
    np.testing.assert_allclose(np.sort(d, axis=1)[:, 1], 4.0)
    line = Formation.shape("line", 3, spacing=5.0, leader=1, drone_radius=R)
    np.testing.assert_allclose(line.offsets, [[0, 5, 0], [0, 0, 0], [0, -5, 0]], atol=1e-12)
    vee = Formation.shape("v", 5, spacing=5.0, drone_radius=R)
    assert (vee.offsets[1:, 0] < 0).all()  # all behind the leader
    np.testing.assert_allclose(np.linalg.norm(vee.offsets[3] - vee.offsets[1]), 5.0)


def test_duplicate_slot_rejected():
    with pytest.raises(ConfigError, match="drones 1 and 2 have the same slot"):
        Formation.from_offsets([[0, 0, 0], [-5, 0, 0], [-5, 0, 0]], drone_radius=R)


def test_slots_too_close_rejected():
    with pytest.raises(ConfigError, match=r"drones 1 and 2 are 0\.5 m apart.*0\.6 m"):
        Formation.from_offsets([[0, 0, 0], [-5, 0, 0], [-5, 0.5, 0]], drone_radius=R)
    with pytest.raises(ConfigError, match="drones 0 and 1"):
        Formation.from_polar([(0.4, 0.0, 0.0)], drone_radius=R)


def test_bad_shape_name_lists_valid_ones():
    with pytest.raises(ConfigError, match="'circle'.*hexagon, line, square, v"):
        Formation.shape("circle", 4, spacing=5.0, drone_radius=R)
    with pytest.raises(ConfigError, match="hexagon"):
        Formation.shape("hexagon", 8, spacing=5.0, drone_radius=R)


@pytest.mark.parametrize(
    ("offsets", "kwargs", "pattern"),
    [
        ([[0, 0, 0], [np.nan, 0, 0]], {}, "drone 1 is not finite"),
        ([[0, 0, 0], [np.inf, 0, 0]], {}, "not finite"),
        ([[0, 0], [1, 0]], {}, r"shape \(N, 3\)"),
        ([[0, 0, 0], [-5, 0, 0]], {"leader": 2}, r"leader index 2 out of range; valid: 0\.\.1"),
        ([[1, 0, 0], [-5, 0, 0]], {}, "leader's .* offset must be"),
        ([[0, 0, 0], [-5, 0, 0]], {"drone_radius": -1.0}, "drone_radius"),
    ],
)
def test_formation_validation(offsets, kwargs, pattern):
    kwargs = {"drone_radius": R} | kwargs
    with pytest.raises(ConfigError, match=pattern):
        Formation.from_offsets(offsets, **kwargs)


def test_formation_is_frozen():
    form = _square()
    with pytest.raises(AttributeError):
        form.leader = 1  # type: ignore[misc]
    with pytest.raises(ValueError):
        form.offsets[0, 0] = 1.0


# --------------------------------------------------------------------------------------------
# gain conditions
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [2, 3, 4, 6, 20, 200])
def test_default_gains_pass_default_graph(n):
    adj = default_adjacency(n, leader=n // 2)
    check_gains(ConsensusGains(), adj, leader=n // 2)
    lam = np.linalg.eigvalsh(leader_matrix(adj, leader=n // 2))
    assert lam.min() == pytest.approx(1.0)
    assert lam.max() < 5.0


@pytest.mark.parametrize(
    ("beta", "gamma", "pattern"),
    [
        ([0.0, 32, 24, 8], [4, 3], "beta0 must be > 0"),
        ([16, -1, 24, 8], [4, 3], "beta1 must be > 0"),
        ([16, 32, 0, 8], [4, 3], "beta2 must be > 0"),
        ([16, 32, 24, -8], [4, 3], "beta3 must be > 0"),
        ([16, 32, 24, 8], [0, 3], "gamma0 must be > 0"),
        ([16, 32, 24, 8], [4, -3], "gamma1 must be > 0"),
        ([16, 2, 4, 8], [4, 3], r"beta1\*beta2 > beta0\*beta3"),
        ([1, 4, 1, 3], [4, 3], "lambda_min"),
    ],
)
def test_each_violated_condition_raises(beta, gamma, pattern):
    with pytest.raises(ConfigError, match=pattern):
        check_gains(ConsensusGains(beta=beta, gamma=gamma), default_adjacency(4))


def test_lambda_min_condition_is_the_stability_boundary():
    # beta = (1, 4, 1, 3): b1 b2 > b0 b3 holds; the quartic s^4 + lam(...) is stable exactly
    # for lam > b1^2 / (b1 b2 b3 - b0 b3^2) = 16 / 3.  Scaling every edge weight by w scales
    # the eigenvalues of H (default graph, lambda_min = 1) by w.
    gains = ConsensusGains(beta=np.array([1.0, 4, 1, 3]), gamma=np.array([4.0, 3]))
    bound = 16.0 / 3.0
    for lam in (0.98 * bound, 1.02 * bound):
        roots = np.roots([1, 3 * lam, lam, 4 * lam, lam])
        assert (roots.real.max() < 0) == (lam > bound)
    with pytest.raises(ConfigError, match=r"beta1\^2/.* = 5\.33333; got lambda_min = 3"):
        check_gains(gains, 3.0 * default_adjacency(5))  # passes lam > b1/(b2 b3) = 4/3
    with pytest.raises(ConfigError, match="lambda_min"):
        check_gains(gains, 0.98 * bound * default_adjacency(5))
    check_gains(gains, 1.02 * bound * default_adjacency(5))


def test_disconnected_follower_raises():
    adj = default_adjacency(5)
    adj[3, :] = 0.0  # follower 3 listens to nobody (others still listen to it)
    with pytest.raises(ConfigError, match=r"followers \[3\] are not linked to the leader"):
        check_gains(ConsensusGains(), adj)
    # two followers that only see each other
    adj = np.zeros((4, 4))
    adj[1, 0] = 1.0
    adj[2, 3] = adj[3, 2] = 1.0
    with pytest.raises(ConfigError, match=r"followers \[2, 3\]"):
        check_gains(ConsensusGains(), adj)
    # linked through another follower only: fine
    adj = np.zeros((3, 3))
    adj[1, 0] = 1.0
    adj[2, 1] = 1.0
    check_gains(ConsensusGains(), adj)


def _stable(gains: ConsensusGains, adj: np.ndarray) -> bool:
    """Brute force: every root of every eigenvalue's closed-loop polynomial in Re < 0."""
    lam = np.linalg.eigvals(leader_matrix(adj))
    b0, b1, b2, b3 = gains.beta
    g0, g1 = gains.gamma
    worst = max(
        max(
            np.roots([1, lam_i * b3, lam_i * b2, lam_i * b1, lam_i * b0]).real.max(),
            np.roots([1, lam_i * g1, lam_i * g0]).real.max(),
        )
        for lam_i in lam
    )
    return bool(worst < 0)


@pytest.mark.parametrize("directed", [False, True])
def test_check_gains_against_brute_force_roots(directed):
    # random graphs and gains: accepted gains are always stable; for undirected graphs
    # (symmetric H) the conditions are also necessary, so stable gains are always accepted.
    rng = np.random.default_rng(7 if directed else 8)
    accepted = rejected_stable = unstable = 0
    for _ in range(400):
        n = int(rng.integers(2, 8))
        adj = rng.uniform(0.2, 3.0, (n, n)) * (rng.uniform(size=(n, n)) < 0.5)
        if not directed:
            adj = np.triu(adj, 1) + np.triu(adj, 1).T
        adj[1:, 0] = np.where(rng.uniform(size=n - 1) < 0.5, rng.uniform(0.2, 3.0, n - 1), 0)
        adj[1, 0] = rng.uniform(0.2, 3.0)  # somebody sees the leader
        gains = ConsensusGains(beta=rng.uniform(0.2, 6.0, 4) ** 2, gamma=rng.uniform(0.1, 4.0, 2))
        try:
            check_gains(gains, adj)
            ok = True
        except ConfigError as exc:
            ok = False
            if "not linked" in str(exc):
                continue
        stable = _stable(gains, adj)
        unstable += not stable
        if ok:
            accepted += 1
            assert stable, (gains, adj)
        elif stable:
            rejected_stable += 1
    if not directed:
        assert rejected_stable == 0
    assert accepted > 20 and unstable > 20  # both sides were exercised


def test_bad_adjacency_rejected():
    with pytest.raises(ConfigError, match="square"):
        check_gains(ConsensusGains(), np.zeros((3, 2)))
    adj = default_adjacency(3)
    adj[1, 2] = -1.0
    with pytest.raises(ConfigError, match=r"a\[1, 2\] = -1"):
        check_gains(ConsensusGains(), adj)
    with pytest.raises(ConfigError, match="shape"):
        ConsensusGains(beta=np.array([1.0, 2, 3]))


# --------------------------------------------------------------------------------------------
# the consensus planner
# --------------------------------------------------------------------------------------------


def _leader_kwargs(s: PathSample) -> dict:
    return {
        "leader_acc": s.acc,
        "leader_jerk": s.jerk,
        "leader_yaw": float(s.yaw),
        "leader_yaw_rate": float(s.yaw_rate),
        "leader_yaw_acc": float(s.yaw_acc),
    }


def _straight(t: float) -> PathSample:
    v = np.array([2.0, 1.0, 0.0])
    z = np.zeros(3)
    return PathSample(
        t=np.float64(t),
        pos=np.array([0.0, 0.0, 15.0]) + v * t,
        vel=v,
        acc=z,
        jerk=z,
        yaw=np.float64(math.atan2(1.0, 2.0)),
        yaw_rate=np.float64(0.0),
        yaw_acc=np.float64(0.0),
    )


def _simulate(form, leader, *, seconds, dt, gains=None, check=True, seed=0, spread=5.0):
    """Reset followers `spread`-ish metres off their slots at rest, then step the planner."""
    rng = np.random.default_rng(seed)
    planner = ConsensusPlanner(form, gains, check=check)
    s0 = leader(0.0)
    start, _, _ = slot_states(
        form,
        s0.pos,
        leader_vel=s0.vel,
        leader_acc=s0.acc,
        leader_yaw=float(s0.yaw),
        leader_yaw_rate=float(s0.yaw_rate),
    )
    start = start + rng.uniform(-spread, spread, start.shape)
    start[form.leader] = s0.pos
    planner.reset(start, leader_pos=s0.pos, leader_vel=s0.vel, **_leader_kwargs(s0))
    steps = round(seconds / dt)
    out = np.empty((steps, 4, form.n, 3))
    errs = np.empty((steps, form.n))
    for k in range(steps):
        s = leader((k + 1) * dt)
        p, v, a = planner.step(s.pos, s.vel, **_leader_kwargs(s), dt=dt)
        sp, sv, sa = slot_states(
            form,
            s.pos,
            leader_vel=s.vel,
            leader_acc=s.acc,
            leader_yaw=float(s.yaw),
            leader_yaw_rate=float(s.yaw_rate),
            leader_yaw_acc=float(s.yaw_acc),
        )
        out[k] = [p, v, a, sp]
        errs[k] = np.linalg.norm(p - sp, axis=1)
        if k == 0:
            # first reference stays next to where the drones are
            assert np.abs(p - start).max() < 0.1
        np.testing.assert_array_equal(p[form.leader], s.pos)
        np.testing.assert_array_equal(v[form.leader], s.vel)
    return planner, out, errs


def test_planner_converges_on_straight_line():
    form = _square()
    dt = 0.01
    _, out, err = _simulate(form, _straight, seconds=12.0, dt=dt)
    assert err[0].max() > 1.0
    t = (np.arange(err.shape[0]) + 1) * dt
    assert err[t >= 9.0].max() < 0.01  # below 1 cm after 9 s from up to ~8.7 m off
    assert err[-1].max() < 1e-3
    # velocity and acceleration of the reference are the derivatives of its position
    p, v, a = out[:, 0], out[:, 1], out[:, 2]
    # (at the reset the horizontal snap and the vertical acceleration jump, eqs. 22-23, so
    # the differences are loose in the first second and tight after it)
    dp = (p[2:] - p[:-2]) / (2 * dt)
    dv = (v[2:] - v[:-2]) / (2 * dt)
    np.testing.assert_allclose(dp[..., :2], v[1:-1, :, :2], atol=1e-2)
    np.testing.assert_allclose(dv[..., :2], a[1:-1, :, :2], atol=1e-2)
    np.testing.assert_allclose(dp[99:], v[100:-1], atol=2e-4)
    np.testing.assert_allclose(dv[99:], a[100:-1], atol=2e-4)
    # horizontally the reference starts at rest and its acceleration never jumps
    # (|jerk| stays below 20 m/s^3 here, a step would be metres per second squared)
    assert np.abs(a[0, :, :2]).max() < 0.05
    assert np.abs(np.diff(a[:, :, :2], axis=0)).max() < 20.0 * dt


def test_planner_converges_on_a_circle():
    form = _hexagon()
    circle = Spiral(np.array([0.0, 0.0, 15.0]), radius=20.0, speed=2.0, start_angle=-math.pi / 2)
    dt = 0.005
    _, out, err = _simulate(form, circle.sample, seconds=12.0, dt=dt, seed=3)
    t = (np.arange(err.shape[0]) + 1) * dt
    assert err[t >= 10.0].max() < 0.01  # below 1 cm after 10 s
    # the reference jerk (planner.jerk) is the derivative of the reference acceleration
    planner, out2, _ = _simulate(form, circle.sample, seconds=2.0, dt=dt, seed=3)
    acc = [out2[-1, 2]]
    jerk = []
    for k in (1, 2):
        s = circle.sample(2.0 + k * dt)
        acc.append(planner.step(s.pos, s.vel, **_leader_kwargs(s), dt=dt)[2])
        jerk.append(planner.jerk)
    np.testing.assert_allclose((acc[2] - acc[0]) / (2 * dt), jerk[0], atol=1e-3)
    # on the slots, in the leader's frame a drone at (dx, dy) flies at
    # (v_L - omega dy, omega dx): faster outside the (left) turn, slower inside
    speed = np.linalg.norm(out[-1, 1], axis=1)
    omega = 2.0 / 20.0
    dx, dy = form.offsets[:, 0], form.offsets[:, 1]
    np.testing.assert_allclose(speed, np.hypot(2.0 - omega * dy, omega * dx), atol=1e-3)
    assert speed[dy < -1].min() > 2.0 > speed[dy > 1].max()


def test_planner_is_exact_in_dt():
    form = _square()
    _, out_a, _ = _simulate(form, _straight, seconds=3.0, dt=0.01)
    _, out_b, _ = _simulate(form, _straight, seconds=3.0, dt=0.005)
    np.testing.assert_allclose(out_a[:, :3], out_b[1::2, :3], atol=1e-9)


@pytest.mark.parametrize(
    "beta",
    [
        [16.0, 2.0, 4.0, 8.0],  # beta1 beta2 < beta0 beta3
        [1.0, 4.0, 1.0, 3.0],  # lambda_min = 1 < 16/3
    ],
)
def test_planner_diverges_with_gains_that_fail_the_check(beta):
    form = _square()
    gains = ConsensusGains(beta=np.array(beta), gamma=np.array([4.0, 3.0]))
    with pytest.raises(ConfigError):
        ConsensusPlanner(form, gains)
    with np.errstate(over="ignore", invalid="ignore"):
        _, _, err = _simulate(form, _straight, seconds=40.0, dt=0.01, gains=gains, check=False)
    final = err[-1].max()
    # the same run with the default gains is below 1 mm by then
    assert not np.isfinite(final) or final > 10.0 * err[0].max()


def test_planner_reset_and_errors():
    form = _square()
    planner = ConsensusPlanner(form)
    np.testing.assert_array_equal(planner.errors, 0.0)
    s = _straight(0.0)
    slots, _, _ = slot_states(
        form,
        s.pos,
        leader_vel=s.vel,
        leader_acc=s.acc,
        leader_yaw=float(s.yaw),
        leader_yaw_rate=0.0,
    )
    pos = slots + [[0, 0, 0], [1, 0, 0], [0, 2, 0], [0, 0, -3]]
    planner.reset(pos, leader_pos=s.pos, leader_vel=s.vel, leader_yaw=float(s.yaw))
    np.testing.assert_allclose(planner.errors, pos - slots, atol=1e-12)
    with pytest.raises(ConfigError, match="dt"):
        planner.step(s.pos, s.vel, **_leader_kwargs(s), dt=0.0)
    with pytest.raises(ConfigError, match=r"positions must have shape \(4, 3\)"):
        planner.reset(pos[:3], leader_pos=s.pos, leader_vel=s.vel, leader_yaw=0.0)
