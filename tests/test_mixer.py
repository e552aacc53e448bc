"""The mixer: wrench -> rotor speeds within [0, w_max], with prioritised saturation.

Hand inverse of eq. 5 (rotor 1 +x, 2 -y, 3 -x, 4 +y):

    w1^2 = U1 / (4 c_T) - U3 / (2 l c_T) - U4 / (4 c_d)
    w2^2 = U1 / (4 c_T) - U2 / (2 l c_T) + U4 / (4 c_d)
    w3^2 = U1 / (4 c_T) + U3 / (2 l c_T) - U4 / (4 c_d)
    w4^2 = U1 / (4 c_T) + U2 / (2 l c_T) + U4 / (4 c_d)

Limits with w_max = 711.3 rad/s (w_max^2 = 505947.69 rad^2/s^2):
roll authority l c_T w_max^2 = 3.6423 N m (w4 = w_max, w2 = 0); at hover
thrust (w^2 = w_h^2 = 253085.46 on every rotor) the yaw authority is
4 c_d (w_max^2 - w_h^2) = 0.75859 N m.
"""

from __future__ import annotations

import numpy as np
import pytest

from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.mixer import Mixer

C_T = 3.13e-5
C_D = 7.5e-7
ARM = 0.23
W_MAX = 711.3
W2_MAX = W_MAX**2
WEIGHT = 3.23 * 9.81
W2_HOVER = WEIGHT / (4 * C_T)

ROLL_AUTHORITY = ARM * C_T * W2_MAX  # 3.6423 N m
YAW_AUTHORITY_AT_HOVER = 4 * C_D * (W2_MAX - W2_HOVER)  # 0.75859 N m


@pytest.fixture(scope="module")
def mixer() -> Mixer:
    return Mixer(Airframe.default())


def eq5(w2: np.ndarray) -> np.ndarray:
    """Wrench ``(N, 4)`` of squared rotor speeds ``(N, 4)`` (paper eq. 5)."""
    w1, w2_, w3, w4 = w2.T
    return np.stack(
        [
            C_T * (w1 + w2_ + w3 + w4),
            ARM * C_T * (w4 - w2_),
            ARM * C_T * (w3 - w1),
            C_D * (-w1 + w2_ - w3 + w4),
        ],
        axis=1,
    )


def inverse_eq5(u: np.ndarray) -> np.ndarray:
    """Squared rotor speeds ``(N, 4)`` for a wrench ``(N, 4)``, no limits."""
    u1, u2, u3, u4 = u.T
    t, r, p, y = u1 / (4 * C_T), u2 / (2 * ARM * C_T), u3 / (2 * ARM * C_T), u4 / (4 * C_D)
    return np.stack([t - p - y, t - r + y, t + p - y, t + r + y], axis=1)


def test_hand_inverse_is_an_inverse() -> None:
    rng = np.random.default_rng(1)
    w2 = rng.uniform(0, W2_MAX, size=(50, 4))
    np.testing.assert_allclose(inverse_eq5(eq5(w2)), w2, rtol=1e-9)


def test_hover_wrench_gives_hover_speed(mixer: Mixer) -> None:
    speed, applied = mixer(np.array([[WEIGHT, 0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(speed, 503.076, atol=1e-3)
    np.testing.assert_allclose(applied, [[WEIGHT, 0.0, 0.0, 0.0]], atol=1e-12)


def test_round_trip_of_any_reachable_wrench_is_exact(mixer: Mixer) -> None:
    # every rotor speed within [0, w_max]: the wrench is reachable and its speeds unique.
    # [100, 600, 100, 300] rad/s: thrust + roll alone would put rotor 4 below zero
    # (w^2 = 117500 - 135000); only its yaw share (+107500) brings it back to 90000.
    speed_in = np.array([[100.0, 600.0, 100.0, 300.0], [0.0, 0.0, 0.0, 0.0], [W_MAX] * 4])
    rng = np.random.default_rng(7)
    speed_in = np.vstack([speed_in, rng.uniform(0.0, W_MAX, size=(2000, 4))])
    wrench = eq5(speed_in**2)
    speed, applied = mixer(wrench)
    np.testing.assert_allclose(applied, wrench, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(speed**2, speed_in**2, rtol=1e-9, atol=1e-6 * W2_MAX)
    np.testing.assert_allclose(speed**2, np.clip(inverse_eq5(wrench), 0, None), atol=1e-6 * W2_MAX)


def test_speeds_stay_in_range_for_wild_wrenches(mixer: Mixer) -> None:
    rng = np.random.default_rng(12345)
    n = 4000
    scale = rng.choice([1e-6, 1.0, 1e3, 1e9], size=(n, 1))
    wrench = rng.normal(size=(n, 4)) * np.array([50.0, 5.0, 5.0, 1.0]) * scale
    wrench[: n // 4, 0] = -np.abs(wrench[: n // 4, 0])  # negative thrust demands too
    wrench[n // 4 : n // 2, 1:] = 0.0  # pure (possibly huge) thrust
    speed, applied = mixer(wrench)
    assert speed.shape == (n, 4)
    assert np.all(np.isfinite(speed))
    assert np.all(speed >= 0.0)
    assert np.all(speed <= W_MAX * (1 + 1e-12))
    # what the controller is told it applied is what those speeds produce
    np.testing.assert_allclose(applied, eq5(speed**2), rtol=1e-9, atol=1e-9)


def test_zero_and_negative_thrust_switch_rotors_off(mixer: Mixer) -> None:
    speed, applied = mixer(np.array([[0.0, 0.0, 0.0, 0.0], [-100.0, 0.0, 0.0, 0.0]]))
    np.testing.assert_array_equal(speed, 0.0)
    np.testing.assert_array_equal(applied, 0.0)


def test_huge_thrust_saturates_all_rotors(mixer: Mixer) -> None:
    speed, applied = mixer(np.array([[1e6, 0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(speed, W_MAX, rtol=1e-12)
    assert applied[0, 0] == pytest.approx(4 * C_T * W2_MAX, rel=1e-12)  # 63.35 N


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_saturating_yaw_at_hover_is_cut_to_the_authority(mixer: Mixer, sign: float) -> None:
    wrench = np.array([[WEIGHT, 0.0, 0.0, sign * 100.0]])
    _, applied = mixer(wrench)
    np.testing.assert_allclose(applied[0, :3], [WEIGHT, 0.0, 0.0], atol=1e-9)
    assert applied[0, 3] == pytest.approx(sign * YAW_AUTHORITY_AT_HOVER, rel=1e-9)


def test_saturating_yaw_keeps_thrust_roll_and_pitch(mixer: Mixer) -> None:
    rng = np.random.default_rng(99)
    n = 300
    # thrust, roll and pitch that fit comfortably
    base_w2 = rng.uniform(0.25 * W2_MAX, 0.75 * W2_MAX, size=(n, 4))
    base = eq5(base_w2)
    base[:, 3] = 0.0
    demand = base.copy()
    demand[:, 3] = rng.choice([-1.0, 1.0], size=n) * rng.uniform(5.0, 500.0, size=n)
    _, applied = mixer(demand)
    np.testing.assert_allclose(applied[:, :3], demand[:, :3], rtol=1e-9, atol=1e-9)
    # the largest yaw that keeps every rotor in [0, w_max^2], by hand:
    # rotors 2, 4 carry +U4 / (4 c_d), rotors 1, 3 carry -U4 / (4 c_d)
    w2 = inverse_eq5(base)
    up = 4 * C_D * np.minimum.reduce([W2_MAX - w2[:, 1], W2_MAX - w2[:, 3], w2[:, 0], w2[:, 2]])
    down = 4 * C_D * np.minimum.reduce([w2[:, 1], w2[:, 3], W2_MAX - w2[:, 0], W2_MAX - w2[:, 2]])
    expected = np.clip(demand[:, 3], -down, up)
    np.testing.assert_allclose(applied[:, 3], expected, rtol=1e-9, atol=1e-12)
    assert np.all(np.abs(applied[:, 3]) < np.abs(demand[:, 3]))
    assert np.all(np.sign(applied[:, 3]) == np.sign(demand[:, 3]))


def test_roll_beyond_authority_is_capped(mixer: Mixer) -> None:
    speed, applied = mixer(np.array([[WEIGHT, 10.0, 0.0, 0.0], [WEIGHT, -10.0, 0.0, 0.0]]))
    np.testing.assert_allclose(applied[:, 1], [ROLL_AUTHORITY, -ROLL_AUTHORITY], rtol=1e-9)
    np.testing.assert_allclose(applied[:, 2], 0.0, atol=1e-9)
    # all of the roll authority: one of rotors 2, 4 at w_max, the other stopped
    np.testing.assert_allclose(speed[:, [1, 3]], [[0.0, W_MAX], [W_MAX, 0.0]], atol=1e-6)


def test_roll_and_pitch_beyond_authority_keep_their_ratio(mixer: Mixer) -> None:
    rng = np.random.default_rng(5)
    n = 200
    demand = np.zeros((n, 4))
    demand[:, 0] = WEIGHT
    demand[:, 1:3] = rng.normal(size=(n, 2)) * 30.0
    speed, applied = mixer(demand)
    ratio_in = np.arctan2(demand[:, 2], demand[:, 1])
    ratio_out = np.arctan2(applied[:, 2], applied[:, 1])
    np.testing.assert_allclose(ratio_out, ratio_in, atol=1e-9)
    assert np.all(np.abs(applied[:, 1]) <= ROLL_AUTHORITY * (1 + 1e-9))
    assert np.all(np.abs(applied[:, 2]) <= ROLL_AUTHORITY * (1 + 1e-9))
    assert np.all((speed >= 0) & (speed <= W_MAX * (1 + 1e-12)))


def test_roll_within_authority_keeps_thrust_when_the_share_fits(mixer: Mixer) -> None:
    # roll 2 N m needs w4^2 - w2^2 = 2 / (l c_T) = 277816, i.e. +-138908 around the
    # hover share 253085: inside [0, w_max^2], so everything is delivered
    demand = np.array([[WEIGHT, 2.0, -1.0, 0.1]])
    _, applied = mixer(demand)
    np.testing.assert_allclose(applied, demand, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("roll", [10.0, 0.9 * ROLL_AUTHORITY], ids=["beyond", "within"])
@pytest.mark.parametrize("load", [0.8, 1.0], ids=["0.8mg", "mg"])
def test_roll_demand_keeps_reachable_thrust(mixer: Mixer, roll: float, load: float) -> None:
    # priority thrust over yaw: with a (near-)saturated roll, thrust is kept and yaw gives
    thrust = load * WEIGHT  # 25.349 N or 31.686 N
    _, applied = mixer(np.array([[thrust, roll, 0.0, 0.0]]))
    delivered = min(roll, ROLL_AUTHORITY)
    assert applied[0, 1] == pytest.approx(delivered, rel=1e-9)
    # reachable by hand: w2 = 0, w4^2 = delivered / (l c_T), and
    # w1^2 = w3^2 = (thrust / c_T - w4^2) / 2 >= 0 (151962 for 0.8 m g beyond authority,
    # 197 for m g: the hover thrust is only just reachable)
    w4_sq = delivered / (ARM * C_T)
    w13_sq = (thrust / C_T - w4_sq) / 2
    assert 0.0 <= w13_sq <= W2_MAX
    assert applied[0, 0] == pytest.approx(thrust, rel=1e-6)
