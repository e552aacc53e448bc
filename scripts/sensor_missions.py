"""A mission flown on the true state and on the estimate (``physics.sensors``), side by side.

For each mission (default ``hexagon_dynamic``) and physics (``ideal``, ``realistic`` in
still air) it
flies the mission with the sensors off and on (the defaults of
:class:`mjswarm.vehicle.sensors.SensorSettings`, or ``--sensors JSON``), same seed, and
prints the verdict, the slot error (RMS and max over followers, as
:mod:`mjswarm.io.metrics` measures it, on the true positions), the clearances and the
estimate's position error (RMS and max over drones and samples). Then the cost of a
control tick with and without sensors, interleaved in this process (CPU time of this
thread, median of ``--repeats`` runs of ``--bench`` seconds each).

    python scripts/sensor_missions.py
    python scripts/sensor_missions.py --missions "" --sizes 6,100     # the cost alone
    python scripts/sensor_missions.py --nees 15 --physics ""          # the filter's consistency
    python scripts/sensor_missions.py --missions hexagon_static --physics ideal \\
        --sensors '{"fix": {"rate_hz": 50, "pos_std": 0.02, "latency": 0.04}}'

It prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _scene(path: Path, physics: str, sensors: Any) -> Any:
    from mjswarm.scene.builder import load_scene
    from mjswarm.scene.mission import with_physics
    from mjswarm.vehicle.physics import physics_settings

    scene = load_scene(path)
    mission = scene.mission
    if physics != "ideal":  # in still air: the realistic preset's turbulence off
        mission = with_physics(mission, physics, turbulence=0.0)
    if sensors is not None:
        raw = dict(mission.source.get("physics") or {})
        settings = physics_settings(
            physics, raw.get("motors"), raw.get("aero"), raw.get("wind"), sensors
        )
        mission = dataclasses.replace(mission, physics=settings)
    return dataclasses.replace(scene, mission=mission)


def fly(path: Path, physics: str, sensors: Any) -> dict[str, Any]:
    import numpy as np

    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import DivergedError, Simulation

    scene = _scene(path, physics, sensors)
    duration = scene.mission.timing.duration
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene, duration=duration)
    t0 = time.perf_counter()
    try:
        sim.run(duration, [rec])
    except DivergedError as exc:
        return {"success": False, "error": str(exc)}
    recording = rec.recording()
    m = compute_metrics(recording)
    out = {
        "success": bool(m["success"]),
        "slot_rms": m["slot_error"]["rms"],
        "slot_max": m["slot_error"]["max"],
        "min_clearance": m["min_clearance"],
        "min_inter_agent": m["min_inter_agent_distance"],
        "crashes": len(m["crashes"]),
        "wall_s": time.perf_counter() - t0,
    }
    if "est_pos" in recording.arrays:
        err = np.linalg.norm(recording["est_pos"] - recording["pos"], axis=-1)
        out["est_rms"] = float(np.sqrt(np.mean(err**2)))
        out["est_max"] = float(err.max())
    return out


def tick_cost(path: Any, physics: str, sensors: Any, seconds: float, repeats: int) -> dict:
    """Median CPU time per tick [us], sensors off and on, interleaved.

    ``path``: a scene file, or a number of drones for the benchmark's grid mission
    (``scripts/bench.py``).
    """
    from mjswarm.sim.simulation import Simulation

    if isinstance(path, int):
        from bench import swarm_mission  # scripts/bench.py

        from mjswarm.scene.builder import build_scene
        from mjswarm.scene.mission import mission_from_dict

        def scene(raw: Any) -> Any:
            mission = swarm_mission(path)
            if raw is not None:
                mission["physics"] = {**mission["physics"], "sensors": raw}
            return build_scene(mission_from_dict(mission, origin=f"grid {path}"))

        sims = {"off": Simulation(scene(None)), "on": Simulation(scene(sensors))}
    else:
        sims = {
            "off": Simulation(_scene(path, physics, None)),
            "on": Simulation(_scene(path, physics, sensors)),
        }
    ticks = int(round(seconds / sims["off"].dt_control))
    times: dict[str, list[float]] = {"off": [], "on": []}
    for _ in range(repeats):
        for key, sim in sims.items():
            sim.reset()
            t0 = time.thread_time()
            for _ in range(ticks):
                sim.step()
            times[key].append((time.thread_time() - t0) / ticks * 1e6)
    off, on = statistics.median(times["off"]), statistics.median(times["on"])
    return {"off_us": off, "on_us": on, "ratio": on / off}


def consistency(path: Path, sensors: Any, seconds: float) -> dict[str, float]:
    """Mean normalised estimation error squared (NEES) of position, velocity and attitude
    over a flight: ``e^T P^-1 e`` with the filter's own covariance, 3 for a consistent filter.

    The sensors' latency is set to zero, so that the covariance (which lives at the last
    fused instant) is the covariance of the estimate now; sampled at every tick where it is.
    """
    import numpy as np

    from mjswarm.sim.simulation import Simulation
    from mjswarm.vehicle.sensors import quat_log, quat_mul

    raw = dict(sensors or {})
    raw["fix"] = {**dict(raw.get("fix") or {}), "latency": 0.0}
    sim = Simulation(_scene(path, "ideal", raw))
    assert sim.onboard is not None
    est = sim.onboard.estimator
    sums = np.zeros(3)
    count = 0
    for _ in range(int(round(seconds / sim.dt_control))):
        sim.step()
        if est.cov_step != est.step:
            continue
        e, t = sim.onboard.estimate(), sim.drone_state()
        conj = e.quat * [1.0, -1.0, -1.0, -1.0]
        errors = (e.pos - t.pos, e.vel - t.vel, quat_log(quat_mul(conj, t.quat)))
        for i, d in enumerate(errors):
            block = est.cov[:, 3 * i : 3 * i + 3, 3 * i : 3 * i + 3]
            sums[i] += float(np.einsum("ni,ni->", d, np.linalg.solve(block, d[..., None])[..., 0]))
        count += sim.n
    return dict(zip(("pos", "vel", "att"), (sums / max(count, 1)).tolist()))


def _num(v: Any) -> str:
    return "-" if v is None else f"{v:.3f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--missions", default="hexagon_dynamic")
    parser.add_argument("--physics", default="ideal,realistic")
    parser.add_argument("--sensors", default="{}", help="physics.sensors as JSON")
    parser.add_argument("--bench", type=float, default=2.0, help="seconds per cost run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", default="", help="also the tick's cost at these N (grid)")
    parser.add_argument(
        "--nees", type=float, default=0.0, help="seconds of a consistency check per mission"
    )
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()
    sensors = json.loads(args.sensors)
    rows = []
    for n in [int(v) for v in args.sizes.split(",") if v]:
        sys.path.insert(0, str(ROOT / "scripts"))
        cost = tick_cost(n, "ideal", sensors, args.bench, args.repeats)
        rows.append({"grid": n, "cost": cost})
        print(
            f"grid N = {n:<5} tick: off {cost['off_us']:.0f} us, on {cost['on_us']:.0f} us, "
            f"ratio {cost['ratio']:.2f}",
            flush=True,
        )
    if not args.missions:
        return 0
    print(
        f"{'mission':<16} {'physics':<10} {'sensors':<7} {'success':>7} {'slot rms':>9} "
        f"{'slot max':>9} {'min clear':>9} {'min pair':>9} {'est rms':>8} {'est max':>8}"
    )
    for mission in args.missions.split(","):
        path = ROOT / "scenes" / f"{mission}.xml"
        if args.nees > 0:
            nees = consistency(path, sensors, args.nees)
            rows.append({"mission": mission, "nees": nees})
            print(
                f"{mission:<16} mean NEES over {args.nees:g} s (3 if consistent): "
                + ", ".join(f"{k} {v:.2f}" for k, v in nees.items()),
                flush=True,
            )
        for physics in [p for p in args.physics.split(",") if p]:
            for label, raw in (("off", None), ("on", sensors)):
                row = {"mission": mission, "physics": physics, "sensors": label}
                row.update(fly(path, physics, raw))
                rows.append(row)
                if "error" in row:
                    print(f"{mission:<16} {physics:<10} {label:<7} diverged: {row['error']}")
                    continue
                print(
                    f"{mission:<16} {physics:<10} {label:<7} {str(row['success']):>7} "
                    f"{_num(row['slot_rms']):>9} {_num(row['slot_max']):>9} "
                    f"{_num(row['min_clearance']):>9} {_num(row['min_inter_agent']):>9} "
                    f"{_num(row.get('est_rms')):>8} {_num(row.get('est_max')):>8}",
                    flush=True,
                )
            cost = tick_cost(path, physics, sensors, args.bench, args.repeats)
            rows.append({"mission": mission, "physics": physics, "cost": cost})
            print(
                f"{mission:<16} {physics:<10} tick: off {cost['off_us']:.0f} us, on "
                f"{cost['on_us']:.0f} us, ratio {cost['ratio']:.2f}",
                flush=True,
            )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
