"""The paper's four missions under the ideal and the realistic physics, side by side.

For each of ``square_static``, ``square_dynamic``, ``hexagon_static`` and
``hexagon_dynamic`` (``scenes/*.xml``) and the formation scenes ``formation_s_path``
and ``formation_spiral`` it flies four variants with the same seed:

- ``ideal``: the paper's physics (``physics.preset: ideal``);
- ``realistic``: ``physics.preset: realistic`` in still air (its turbulence off,
  ``--turbulence 0``);
- ``realistic+turb``: the preset as it is, in Dryden turbulence of sigma = 1 m/s on every
  axis (or ``--sigma``), MIL-F-8785C scale lengths at 20 m;
- ``realistic+turb-dw``: the same without downwash (``physics.aero.downwash: false``);

and prints the verdict (``success``), the slot error (RMS and max over followers, after
settling, as :mod:`mjswarm.io.metrics` measures it), the closest approach to an obstacle
surface (``min_clearance``) and between drones (``min_inter_agent_distance``).
``--airframe`` flies every scene with another registered airframe (``drones.airframe``);
``--duration`` shortens every run.

    python scripts/realistic_missions.py                      # all six, about 5 minutes
    python scripts/realistic_missions.py --missions hexagon_dynamic --sigma 2 --json out.json
    python scripts/realistic_missions.py --airframe cf2 --duration 20

It prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

MISSIONS = (
    "square_static",
    "square_dynamic",
    "hexagon_static",
    "hexagon_dynamic",
    "formation_s_path",
    "formation_spiral",
)
VARIANTS = ("ideal", "realistic", "realistic+turb", "realistic+turb-dw")


def _variant(scene: Any, name: str, sigma: float) -> Any:
    from mjswarm.scene.mission import with_physics
    from mjswarm.vehicle.physics import physics_settings

    mission = scene.mission
    if name == "ideal":
        return scene
    mission = with_physics(mission, "realistic", turbulence=0.0)  # still air
    if name != "realistic":
        aero = {"downwash": False} if name.endswith("-dw") else None
        wind = {"turbulence": {"sigma": sigma}}
        physics = physics_settings("realistic", None, aero, wind)
        mission = dataclasses.replace(mission, physics=physics)
    return dataclasses.replace(scene, mission=mission)


def _load(path: Path, airframe: str | None) -> Any:
    """The scene, or its mission (``.yaml``) flown with ``airframe``."""
    import tempfile

    import yaml

    from mjswarm.scene.builder import load_scene

    if airframe is None:
        return load_scene(path)
    data = yaml.safe_load(path.with_suffix(".yaml").read_text(encoding="utf-8"))
    data.setdefault("drones", {})["airframe"] = airframe
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{path.stem}_{airframe}.yaml"
        out.write_text(yaml.safe_dump(data), encoding="utf-8")
        return load_scene(out)


def fly(
    path: Path,
    name: str,
    sigma: float,
    *,
    airframe: str | None = None,
    duration: float | None = None,
) -> dict[str, Any]:
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import DivergedError, Simulation

    scene = _variant(_load(path, airframe), name, sigma)
    if duration is None:
        duration = scene.mission.timing.duration
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene, duration=duration)
    t0 = time.perf_counter()
    try:
        sim.run(duration, [rec])
    except DivergedError as exc:
        return {"variant": name, "success": False, "error": str(exc)}
    m = compute_metrics(rec.recording())
    slot = m["slot_error"]
    return {
        "variant": name,
        "success": bool(m["success"]),
        "slot_rms": slot["rms"],
        "slot_max": slot["max"],
        "min_clearance": m["min_clearance"],
        "min_inter_agent": m["min_inter_agent_distance"],
        "final_error_max": m["final_position_error_max"],
        "crashes": len(m["crashes"]),
        "wall_s": time.perf_counter() - t0,
    }


def _num(v: Any) -> str:
    return "-" if v is None else f"{v:.3f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--missions", default=",".join(MISSIONS))
    parser.add_argument("--sigma", type=float, default=1.0, help="turbulence sigma [m/s]")
    parser.add_argument("--airframe", help="fly every scene with this registered airframe")
    parser.add_argument("--duration", type=float, help="seconds of flight (default: each's)")
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()
    rows = []
    print(
        f"{'mission':<16} {'variant':<18} {'success':>7} {'slot rms':>9} {'slot max':>9} "
        f"{'min clear':>9} {'min pair':>9} {'final max':>9} {'crashes':>7}"
    )
    for mission in args.missions.split(","):
        for variant in args.variants.split(","):
            path = ROOT / "scenes" / f"{mission}.xml"
            result = fly(path, variant, args.sigma, airframe=args.airframe, duration=args.duration)
            row = {"mission": mission, "airframe": args.airframe or "paper", **result}
            rows.append(row)
            if "error" in row:
                print(f"{mission:<16} {variant:<18} diverged: {row['error']}")
                continue
            print(
                f"{mission:<16} {variant:<18} {str(row['success']):>7} {_num(row['slot_rms']):>9} "
                f"{_num(row['slot_max']):>9} {_num(row['min_clearance']):>9} "
                f"{_num(row['min_inter_agent']):>9} {_num(row['final_error_max']):>9} "
                f"{row['crashes']:>7}",
                flush=True,
            )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
