"""Step responses of the MPC (and the PD baseline) in the step-response scene.

Prints settling time (2 % band), overshoot and steady-state error of each step, measured
on the recorded MuJoCo trajectory: the paper's Figs. 4-5.

    python scripts/step_response.py [SCENE] [--airframe NAME] [--physics PRESET]
        [--turbulence SIGMA]

SCENE defaults to the repository's ``scenes/step_response.xml``; ``--airframe`` flies
it with another registered airframe (``drones.airframe``: ``paper``, ``cf2``, ``x2``),
``--physics`` in another preset (``physics.preset``: ``ideal``, ``realistic``). Step
responses are measured in still air: ``--turbulence`` (sigma [m/s], default 0) gives the
realistic preset's turbulence its intensity.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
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
    parser.add_argument(
        "--airframe",
        default=None,
        help="fly the scene with this registered airframe (default: the scene's)",
    )
    parser.add_argument(
        "--physics",
        choices=("ideal", "realistic"),
        default=None,
        help="fly the scene in this physics preset (default: the scene's)",
    )
    parser.add_argument(
        "--turbulence",
        type=float,
        default=0.0,
        metavar="SIGMA",
        help="turbulence sigma [m/s] in the realistic preset (default: 0, still air)",
    )
    args = parser.parse_args(argv)
    from mjswarm.errors import MjswarmError

    try:
        if args.airframe is None and args.physics is None:
            _print_steps(args.scene)
        else:
            with tempfile.TemporaryDirectory() as tmp:
                scene = _with_airframe(
                    args.scene, args.airframe, Path(tmp), args.physics, args.turbulence
                )
                label = ", ".join(
                    [str(args.scene)]
                    + ([f"airframe {args.airframe}"] if args.airframe else [])
                    + (
                        [f"{args.physics} physics, sigma {args.turbulence:g}"]
                        if args.physics
                        else []
                    )
                )
                _print_steps(scene, label)
    except MjswarmError as exc:  # a missing or malformed scene: one line, exit code 2
        parser.exit(2, f"{parser.prog}: error: {' '.join(str(exc).split())}\n")
    return 0


def _with_airframe(
    scene: Path,
    airframe: str | None,
    tmp: Path,
    physics: str | None = None,
    turbulence: float = 0.0,
) -> Path:
    """A copy of the scene's mission (``.yaml``) that flies ``airframe`` (None: its own)
    in ``physics`` (None: its own; ``realistic``: turbulence of ``turbulence`` m/s)."""
    import yaml

    from mjswarm.errors import ConfigError
    from mjswarm.scene.builder import load_scene
    from mjswarm.vehicle.airframe import AIRFRAMES

    if airframe is not None and airframe not in AIRFRAMES.names():
        valid = ", ".join(AIRFRAMES.names())
        raise ConfigError(f"--airframe: unknown airframe {airframe!r}; valid: {valid}")
    mission = scene.with_suffix(".yaml") if scene.suffix == ".xml" else scene
    load_scene(scene)  # a missing or malformed scene fails here, naming the file
    try:
        data = yaml.safe_load(mission.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{mission}: cannot read the scene's mission: {exc}") from None
    if airframe is not None:
        data.setdefault("drones", {})["airframe"] = airframe
    if physics is not None:
        section = data.setdefault("physics", {})
        section["preset"] = physics
        if physics == "realistic":
            section.setdefault("wind", {}).setdefault("turbulence", {})["sigma"] = turbulence
    out = tmp / f"{mission.stem}_{airframe or 'own'}_{physics or 'own'}.yaml"
    out.write_text(yaml.safe_dump(data), encoding="utf-8")
    return out


def _print_steps(scene: Path, label: str | None = None) -> None:
    from mjswarm.experiments.steps import attitude_step, position_steps, report

    steps = report(position_steps(scene))  # a bad scene fails here, before any output
    print(f"MPC, position and yaw steps ({label or scene}):")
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
