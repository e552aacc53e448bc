"""Reading a recording: arrays with the drone axis second, SI units, world frame z up.

Make one with the command line (or ``mjswarm.Recorder`` in Python)::

    mjswarm sim scenes/square_static.xml --duration 20 --out run.npz
    python examples/read_recording.py run.npz

Prints, for each drone, the distance it flew, its top speed and its largest tilt, and the
closest any two drones came, all computed here from the recorded arrays.
"""

from __future__ import annotations

import argparse

import numpy as np

import mjswarm
from mjswarm.rotations import quat_to_mat


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("recording", help="a .npz written by `mjswarm sim --out`")
    args = parser.parse_args()

    rec = mjswarm.load_recording(args.recording)
    t = rec["time"]  # (T,) [s]
    pos = rec["pos"]  # (T, N, 3) [m]
    vel = rec["vel"]  # (T, N, 3) [m/s], world frame
    quat = rec["quat"]  # (T, N, 4) wxyz
    names = rec.meta["drone_names"]
    print(f"{rec.meta['mission']}: {rec.n} drones, {t[-1] - t[0]:.2f} s, {len(t)} samples")

    flown = np.linalg.norm(np.diff(pos, axis=0), axis=2).sum(axis=0)  # (N,) [m]
    top_speed = np.linalg.norm(vel, axis=2).max(axis=0)  # (N,) [m/s]
    body_z = quat_to_mat(quat)[..., :, 2]  # (T, N, 3): each body's z axis in the world
    tilt = np.degrees(np.arccos(np.clip(body_z[..., 2], -1.0, 1.0))).max(axis=0)  # (N,)
    for i, name in enumerate(names):
        print(
            f"{name}: flew {flown[i]:.3f} m, top speed {top_speed[i]:.3f} m/s, "
            f"max tilt {tilt[i]:.2f} deg"
        )

    if rec.n > 1:
        gaps = np.linalg.norm(pos[:, :, None] - pos[:, None, :], axis=3)  # (T, N, N) [m]
        gaps[:, np.arange(rec.n), np.arange(rec.n)] = np.inf  # not a drone to itself
        k, a, b = np.unravel_index(np.argmin(gaps), gaps.shape)  # sample, drone, drone
        print(f"closest pair: {names[a]} and {names[b]}, {gaps[k, a, b]:.3f} m at t = {t[k]:.2f} s")


if __name__ == "__main__":
    main()
