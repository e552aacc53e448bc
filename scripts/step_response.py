"""Step responses of the MPC (and the PD baseline) in the step-response scene.

Prints settling time (2 % band), overshoot and steady-state error of each step, measured
on the recorded MuJoCo trajectory: the paper's Figs. 4-5.

    python scripts/step_response.py
"""

from __future__ import annotations

from mjswarm.experiments.steps import attitude_step, position_steps, report


def main() -> None:
    print("MPC, position and yaw steps (scenes/step_response.xml):")
    print(report(position_steps()))
    print("\nMPC attitude loop alone, from hover:")
    print(report([attitude_step("roll", 10), attitude_step("pitch", 10), attitude_step("yaw", 30)]))
    print("\nPD baseline, position and yaw steps:")
    print(report(position_steps(controller="baseline")))


if __name__ == "__main__":
    main()
