"""The followers' goals off their slots: drawn to a goal that stays put
(:func:`mjswarm.planning.guided.drawn_to`), and their own ways among moving obstacles; the
rules on hand numbers, and the benchmark's flights that fail without them."""

from __future__ import annotations

import numpy as np
import pytest
from test_guided import _arrives_without_contact
from test_guided_parts import _straight_track

from mjswarm.planning.guided import drawn_to


def test_a_goal_that_stays_put_draws_the_reference_at_the_speed_easing_within_reach() -> None:
    ref = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 4.0], [5.0, 5.0, 5.0], [0.0, 0.0, 0.0]])
    goals = np.array([[7.0, 2.0, 3.0], [0.0, 1.5, 4.0], [5.0, 5.0, 5.0], [3.0, 0.0, 4.0]])
    vel = drawn_to(ref, goals, 1.5, 3.0)
    # 6 m away: the speed along the gap; 1.5 m away (half the reach): half the speed;
    # there: at rest; 5 m away (a 3-4-5 gap): the speed, 0.3 and 0.4 of it per metre
    np.testing.assert_allclose(
        vel, [[1.5, 0.0, 0.0], [0.0, 0.75, 0.0], [0.0, 0.0, 0.0], [0.9, 0.0, 1.2]], atol=1e-12
    )


def test_the_track_length_behind_the_leader_is_read_at_the_nearest_track_point() -> None:
    track = _straight_track()  # points every 0.5 m from (0, 0) to (10, 0)
    leader = np.array([10.0, 0.0, 0.0])
    points = np.array([[10.0, 1.0], [7.1, -0.4], [0.2, 3.0], [-5.0, 0.0]])
    np.testing.assert_allclose(track.behind_at(leader, points), [0.0, 3.0, 10.0, 10.0])


@pytest.mark.slow
def test_a_follower_ahead_of_its_place_is_not_drawn_back_into_the_leader() -> None:
    # the benchmark's doorway seed 3: the square starts with two followers ahead of the
    # leader and files into the door. Drawn back along the track to their places at the
    # leader's speed, they met it head-on in the door's mouth and all four hovered there
    # for 6 s (stuck); left to the field there, every drone goes through
    _arrives_without_contact("doorway", 3)


@pytest.mark.slow
def test_followers_behind_their_places_in_a_forest_catch_up() -> None:
    # the benchmark's forest020 seed 6: a 7-drone hexagon at 1.5 m/s through 0.20
    # trunks/m^2. Drawn to the points of the track in their sight by the field's
    # attraction alone, the followers made 0.3-0.6 m/s: the leader at its target at 80 s,
    # the last follower 61 m along at 120 s, 17 m from its slot. Drawn to them at up to
    # the leader's speed, every drone arrives
    _arrives_without_contact("forest020", 6)


@pytest.mark.slow
def test_followers_on_ways_of_their_own_to_their_slots_are_drawn_along_them() -> None:
    # the benchmark's swap32_cluttered seed 0: 32 drones swap places among 25 static and
    # 25 moving spheres. The leader is across at 24 s and each follower then flies a
    # guide path of its own to its slot. With the track's points drawing the followers
    # but the paths' carrots left to the field's attraction, a follower was 7.0 m from its
    # slot at 90 s
    _arrives_without_contact("swap32_cluttered", 0)


@pytest.mark.slow
def test_followers_among_moving_spheres_go_their_ways_among_the_static_obstacles() -> None:
    # the benchmark's moving40 seed 9: a 4-drone square at 2 m/s through 40 spheres
    # moving at up to 1.5 m/s. Planned among the moving spheres as they were (each
    # inflated by the metre or so it covers in the horizon) the followers' ways were
    # found, if at all, the long way round (50-100 m for a 46 m flight) and swapped
    # sides from one plan to the next: a follower 37 m from its slot at 90 s. Among the
    # static obstacles alone, past the spheres by the field and the filter, every drone
    # arrives
    _arrives_without_contact("moving40", 9)
