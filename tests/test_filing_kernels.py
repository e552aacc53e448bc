"""The file's compiled parts against hand-made tracks and NumPy written here."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mjswarm.kernels import filing as kernels
from mjswarm.planning.filing import LeaderTrack
from mjswarm.planning.guided import drawn_to


def test_behind_at_measures_the_track_back_to_the_nearest_point() -> None:
    # the track: the leader at the origin, then 1 m back along -x, 1 m more, 1 m along -y
    leader = np.zeros(3)
    back = np.array([[-1.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [-2.0, -1.0, 0.5]])
    seg = np.linalg.norm(np.diff(back, axis=0), axis=1)  # 1, sqrt(1.25)
    a = np.array([[-1.9, 0.2, 9.0], [0.4, 0.0, 0.0]])  # the height does not count
    b = np.array([[-2.1, -0.8, 0.0], [np.nan, 0.0, 0.0]])
    got = kernels.behind_at(leader, back, seg, a, b)
    assert got[0] == 2.0 and got[1] == 0.0
    assert got[2] == pytest.approx(2.0 + np.sqrt(1.25), abs=1e-15)
    assert got[3] == 0.0  # a NaN point: the first (np.argmin's first NaN)


def test_leader_track_behind_at_is_numpys_nearest_point_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        p = int(rng.integers(1, 40))
        scale = 10 ** rng.uniform(-2, 2)
        back = rng.normal(size=(p, 3)) * scale
        leader = rng.normal(size=3) * scale
        pts = rng.normal(size=(int(rng.integers(1, 8)), 3)) * scale
        track = LeaderTrack(np.zeros(1), file_spacing=1.0)
        track.reset(back[-1], 0.0)
        track._trail = list(back[::-1])  # oldest first, as recorded
        trail, _, behind = track.track_of(leader, p)
        gap = trail[None, :, :2] - pts[:, None, :2]
        want = behind[np.argmin(np.einsum("wpk,wpk->wp", gap, gap), axis=1)]
        assert_array_equal(track.behind_at(leader, pts[:2], pts[2:]), want)


def test_drawn_to_slows_within_reach_and_is_numpys_bits() -> None:
    ref = np.zeros((3, 3))
    goals = np.array([[3.0, 4.0, 0.0], [0.3, 0.4, 0.0], [0.0, 0.0, 0.0]])
    got = drawn_to(ref, goals, 2.0, 1.0)
    # 5 m away: at the speed, 2 m/s toward it; 0.5 m (within reach 1 m): 2 x 0.5 = 1 m/s
    np.testing.assert_allclose(got, [[1.2, 1.6, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 0.0]])
    rng = np.random.default_rng(2)
    ref = rng.normal(size=(200, 3))
    goals = ref + rng.normal(size=(200, 3)) * 10 ** rng.uniform(-10, 2, size=(200, 1))
    gap = goals - ref
    dist = np.maximum(np.linalg.norm(gap, axis=1, keepdims=True), 1e-9)
    assert_array_equal(drawn_to(ref, goals, 1.5, 0.8), gap * np.minimum(1.5 / 0.8, 1.5 / dist))
