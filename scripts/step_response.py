"""Step responses of the MPC (and the PD baseline) in the step-response scene.

Prints settling time (2 % band), overshoot and steady-state error of each step, measured
on the recorded MuJoCo trajectory: the paper's Figs. 4-5.

    python scripts/step_response.py [SCENE]

SCENE defaults to the repository's ``scenes/step_response.xml``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mjswarm.experiments.steps import attitude_step, position_steps, report

STEP_SCENE = Path(__file__).resolve().parent.parent / "scenes" / "step_response.xml"


def main(argv: list[str]) -> None:
    scene = Path(argv[0]) if argv else STEP_SCENE
    print(f"MPC, position and yaw steps ({scene}):")
    print(report(position_steps(scene)))
    print("\nMPC attitude loop alone, from hover:")
    print(
        report(
            [
                attitude_step(scene, "roll", 10),
                attitude_step(scene, "pitch", 10),
                attitude_step(scene, "yaw", 30),
            ]
        )
    )
    print("\nPD baseline, position and yaw steps:")
    print(report(position_steps(scene, controller="baseline")))


if __name__ == "__main__":
    main(sys.argv[1:])
