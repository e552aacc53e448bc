"""Step responses of the MPC (and the PD baseline) in the step-response scene.

Prints settling time (2 % band), overshoot and steady-state error of each step, measured
on the recorded MuJoCo trajectory: the paper's Figs. 4-5.

    python scripts/step_response.py [SCENE]

SCENE defaults to the repository's ``scenes/step_response.xml``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

STEP_SCENE = Path(__file__).resolve().parent.parent / "scenes" / "step_response.xml"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument(
        "scene",
        nargs="?",
        type=Path,
        default=STEP_SCENE,
        help="the step-response scene .xml or mission .yaml (default: %(default)s)",
    )
    args = parser.parse_args(argv)
    from mjswarm.errors import MjswarmError

    try:
        _print_steps(args.scene)
    except MjswarmError as exc:  # a missing or malformed scene: one line, exit code 2
        parser.exit(2, f"{parser.prog}: error: {' '.join(str(exc).split())}\n")
    return 0


def _print_steps(scene: Path) -> None:
    from mjswarm.experiments.steps import attitude_step, position_steps, report

    steps = report(position_steps(scene))  # a bad scene fails here, before any output
    print(f"MPC, position and yaw steps ({scene}):")
    print(steps)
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
    sys.exit(main(sys.argv[1:]))
