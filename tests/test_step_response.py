"""Step responses of the MPC in the MuJoCo step-response scene (the paper's Figs. 4-5).

Bounds from the issue: attitude steps of 10 deg roll, 10 deg pitch and 30 deg yaw settle to
2 % within 1.0 s, 0.9 s and 2.0 s with at most 10 % overshoot; 1 m position steps in x, y
and z settle within 3 s with at most 10 % overshoot and less than 1 cm steady-state error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mjswarm.experiments.steps import analyse, attitude_step, position_steps

STEP_SCENE = Path(__file__).resolve().parent.parent / "scenes" / "step_response.xml"


@pytest.fixture(scope="module")
def position_results() -> dict:
    return {r.name: r for r in position_steps(STEP_SCENE)}


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_position_step(position_results: dict, axis: str) -> None:
    r = position_results[axis]
    assert r.target - r.start == pytest.approx(1.0)
    assert r.settling_time <= 3.0
    assert r.overshoot <= 10.0
    assert r.steady_state_error < 0.01


def test_yaw_step_in_flight(position_results: dict) -> None:
    r = position_results["yaw"]
    assert r.target - r.start == pytest.approx(30.0)
    assert r.settling_time <= 2.0 and r.overshoot <= 10.0


@pytest.mark.parametrize(
    ("axis", "angle", "limit"), [("roll", 10, 1.0), ("pitch", 10, 0.9), ("yaw", 30, 2.0)]
)
def test_attitude_step(axis: str, angle: float, limit: float) -> None:
    r = attitude_step(STEP_SCENE, axis, angle)
    assert r.target - r.start == pytest.approx(angle, abs=0.05)
    assert r.settling_time <= limit
    assert r.overshoot <= 10.0


def test_baseline_is_slower_than_mpc(position_results: dict) -> None:
    baseline = {r.name: r for r in position_steps(STEP_SCENE, controller="baseline")}
    assert baseline["x"].settling_time > position_results["x"].settling_time


def test_analyse_on_a_hand_made_response() -> None:
    t = np.linspace(0.0, 5.0, 501)
    y = 1.0 - np.exp(-t / 0.5) * np.cos(2 * t)  # overshoots a little, settles near 2 s
    r = analyse("x", t, y, start=0.0, target=1.0)
    err = np.abs(y - 1.0)
    last_out = t[np.nonzero(err > 0.02)[0][-1] + 1]
    assert r.settling_time == pytest.approx(last_out)
    assert r.overshoot == pytest.approx((y.max() - 1.0) * 100.0)
    never = analyse("x", t, 0.5 * np.ones_like(t), start=0.0, target=1.0)
    assert never.settling_time == float("inf")
