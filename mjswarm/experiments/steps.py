"""Step-response experiments of the controllers (the paper's Figs. 4-5).

Position and yaw steps fly a one-drone scene whose leader path is a schedule
of raw steps (``leader.path: steps``; the repository's
``scenes/step_response.xml``) as any scene; roll and pitch steps drive the
attitude loop alone on the same scene, with the thrust that holds the
altitude at the commanded tilt. Every number is measured on the recorded
MuJoCo trajectory.

The scene file is always passed in: the package ships no scene files, and
``scripts/step_response.py`` passes the repository's.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.experiments.runs import prepare
from mjswarm.io.record import Recorder
from mjswarm.rotations import quat_to_euler
from mjswarm.sim.simulation import Simulation
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe

AXES = {"x": 0, "y": 1, "z": 2}
ANGLES = {"roll": 0, "pitch": 1, "yaw": 2}


@dataclass(frozen=True)
class StepResult:
    """One step response.

    Attributes:
        name: e.g. ``"x"`` or ``"roll"``.
        time: ``(T,)`` time since the step [s].
        value: ``(T,)`` the stepped quantity [m or deg].
        start, target: its value before the step and the commanded value.
        settling_time: time from which the value stays inside the 2 % band of the step [s].
        overshoot: largest excursion beyond the target, percent of the step.
        steady_state_error: mean absolute error over the last 0.5 s [m or deg].
    """

    name: str
    time: np.ndarray
    value: np.ndarray
    start: float
    target: float
    settling_time: float
    overshoot: float
    steady_state_error: float


def analyse(
    name: str, time: np.ndarray, value: np.ndarray, *, start: float, target: float
) -> StepResult:
    """Settling (2 % band), overshoot and steady-state error of one step.

    Args:
        time: ``(T,)`` times since the step [s].
        value: ``(T,)`` the response.
        start, target: the value before the step and the commanded one.
    """
    step = target - start
    if step == 0:
        raise ConfigError(f"step {name}: zero step size")
    err = value - target
    outside = np.abs(err) > 0.02 * abs(step)
    if outside[-1]:
        settling = float("inf")  # never settled within the record
    elif outside.any():
        settling = float(time[np.nonzero(outside)[0][-1] + 1])  # first sample back inside
    else:
        settling = 0.0
    beyond = err * np.sign(step)
    overshoot = float(max(0.0, beyond.max()) / abs(step) * 100.0)
    tail = time >= time[-1] - 0.5
    return StepResult(
        name=name,
        time=time,
        value=value,
        start=start,
        target=target,
        settling_time=settling,
        overshoot=overshoot,
        steady_state_error=float(np.abs(err[tail]).mean()),
    )


def position_steps(scene: str | Path, *, controller: str | None = None) -> list[StepResult]:
    """Fly a step-response scene and analyse each of its steps.

    Every row of the scene's ``leader.steps`` changes one quantity (x, y, z or
    yaw); its response is analysed from the row's time to the next row's.

    Args:
        scene: a one-drone scene or mission file with ``leader.path: steps``
            (the shipped ``step_response``).
        controller: a registered controller name to fly instead of the mission's.
    """
    prep = prepare(scene, controller=controller)
    if prep.mission.leader.path != "steps":
        raise ConfigError(f"{scene}: a step response needs leader.path: steps")
    rows = np.asarray(prep.mission.leader.settings.steps, dtype=np.float64)
    duration = prep.mission.timing.duration
    sim = Simulation(prep)
    rec = Recorder(duration)
    sim.run(duration, [rec])
    t = rec.arrays["time"]
    pos = rec.arrays["pos"][:, 0]
    yaw = np.rad2deg(np.unwrap(quat_to_euler(rec.arrays["quat"][:, 0])[:, 2]))
    start = prep.mission.drones.start[0]
    yaw0 = float(np.rad2deg(prep.mission.drones.start_yaw[0]))
    prev = np.zeros(4)
    out = []
    for k, row in enumerate(rows):
        t0 = row[0]
        t1 = rows[k + 1, 0] if k + 1 < len(rows) else duration
        now = row[1:]
        changed = np.nonzero(now != prev)[0]
        if changed.size != 1:
            raise ConfigError(f"step row {k} must change exactly one of x, y, z, yaw")
        i = int(changed[0])
        window = (t >= t0) & (t <= t1 + 1e-9)
        if i < 3:
            name = "xyz"[i]
            series, s0, s1 = pos[window, i], start[i] + prev[i], start[i] + now[i]
        else:
            name = "yaw"
            series, s0, s1 = yaw[window], yaw0 + prev[3], yaw0 + now[3]
        out.append(analyse(name, t[window] - t0, series, start=s0, target=s1))
        prev = now
    return out


class _AttitudeStep:
    """A controller that steps one Euler angle of the MPC's attitude loop.

    The collective thrust holds the weight at the commanded tilt; the other
    angles are held at their start values.
    """

    def __init__(self, inner: object, *, axis: int, angle: float, t_step: float, dt: float) -> None:
        self.inner = inner
        self.axis, self.angle, self.t_step, self.dt = axis, angle, t_step, dt
        self.ticks = 0
        self.euler0 = np.zeros(3)

    def reset(self, state: DroneState) -> None:
        self.inner.reset(state)  # type: ignore[attr-defined]
        self.euler0 = quat_to_euler(state.quat)[0]
        self.ticks = 0

    def applied(self, wrench: np.ndarray) -> None:
        self.inner.applied(wrench)  # type: ignore[attr-defined]

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        del ref
        euler_ref = self.euler0.copy()
        if self.ticks * self.dt >= self.t_step - 1e-9:
            euler_ref[self.axis] += self.angle
        self.ticks += 1
        airframe = self.inner.airframe  # type: ignore[attr-defined]
        thrust = airframe.weight / (np.cos(euler_ref[0]) * np.cos(euler_ref[1]))
        return self.inner.attitude_wrench(  # type: ignore[attr-defined]
            state, np.array([thrust]), euler_ref[None, :]
        )


def attitude_step(
    scene: str | Path,
    axis: str,
    angle_deg: float,
    *,
    t_step: float = 0.5,
    hold: float = 3.0,
) -> StepResult:
    """Step one Euler angle of the MPC's attitude loop from hover.

    Args:
        scene: a one-drone scene or mission file (the shipped
            ``step_response``); its drone starts in hover.
        axis: ``"roll"``, ``"pitch"`` or ``"yaw"``.
        angle_deg: the step [deg].
        t_step: when the step is commanded [s].
        hold: how long it is held and measured [s].
    """
    from mjswarm.control.mpc import MPCController

    if axis not in ANGLES:
        raise ConfigError(f"unknown axis {axis!r}; valid: {', '.join(ANGLES)}")
    prep = prepare(scene)
    mission = dataclasses.replace(prep.mission, controller="mpc")
    # the airframe and control period the simulation will use, without building it twice
    airframe = Airframe.from_model(prep.model, prefix=f"{mission.drones.names[0]}/")
    dt = mission.timing.dt_control
    # typed when the mission was loaded: every registered controller's settings are there;
    # the rotors' lag and drag taken from the physics flown, as the simulator's MPC does
    settings = mission.controller_settings["mpc"].for_physics(mission.physics, airframe)
    inner = MPCController(airframe, settings, dt=dt)
    ctrl = _AttitudeStep(
        inner, axis=ANGLES[axis], angle=np.deg2rad(angle_deg), t_step=t_step, dt=dt
    )
    sim = Simulation(prep.model, mission, controller=ctrl)
    rec = Recorder(t_step + hold)
    sim.run(t_step + hold, [rec])
    t = rec.arrays["time"]
    euler = np.rad2deg(np.unwrap(quat_to_euler(rec.arrays["quat"][:, 0]), axis=0))
    # the step is commanded at the first tick at or after t_step; sample k holds the state
    # reached by tick k, so the response to that tick starts at sample index k + 1 - 1
    k0 = int(np.searchsorted(t, t_step - 1e-9))
    start = float(euler[k0, ANGLES[axis]])
    base = float(np.rad2deg(ctrl.euler0[ANGLES[axis]]))
    return analyse(
        axis, t[k0:] - t[k0], euler[k0:, ANGLES[axis]], start=start, target=base + angle_deg
    )


def report(results: list[StepResult]) -> str:
    """A text table of step results."""
    lines = [f"{'step':<6} {'size':>8} {'settling [s]':>13} {'overshoot [%]':>14} {'ss error':>10}"]
    for r in results:
        size = r.target - r.start
        lines.append(
            f"{r.name:<6} {size:>8.2f} {r.settling_time:>13.3f} {r.overshoot:>14.2f} "
            f"{r.steady_state_error:>10.2e}"
        )
    return "\n".join(lines)
