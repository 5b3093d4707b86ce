#!/usr/bin/env python3
"""Which fluid particles are fast in the frames of a run, and where: the ones that hold Δt.

    python3 validation/fast_particles.py RUN_DIR [SPEED] [--top N]

For every frame of RUN_DIR/particles/ with a fluid particle faster than SPEED (m/s, in the
run's own units; default 6) prints the frame's time, how many there are, and for the N fastest
(default 3): speed, position, phase, the free-surface flag, and the fluid and wall/dummy
neighbours within the kernel support 3h (h from RUN_DIR/case.json). A particle with no
neighbour at all is a droplet, whose step limit is `time.droplet_cfl`. docs/validation.md
("The tongue's tip and the Taylor limiter") quotes these. Numpy only (VTK used if installed).
"""

import argparse
import glob
import json
import os

import numpy as np
from slide_state import frame_times
from vtu_frames import frame_arrays


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run_dir")
    parser.add_argument("speed", type=float, nargs="?", default=6.0)
    parser.add_argument("--top", type=int, default=3)
    args = parser.parse_args()
    with open(os.path.join(args.run_dir, "case.json")) as f:
        particles = json.load(f)["particles"]
    support = 3.0 * particles["smoothing_ratio"] * particles["dx"]
    times = frame_times(args.run_dir)
    frames = sorted(glob.glob(os.path.join(args.run_dir, "particles", "*.vtu")))
    for path in frames:
        a = frame_arrays(path, ("kind", "phase", "velocity", "free_surface"))
        x, fluid = a["position"], a["kind"] == 0
        speed = np.linalg.norm(a["velocity"][:, :2], axis=1)
        fast = np.where(fluid & (speed > args.speed))[0]
        if len(fast) == 0:
            continue
        described = []
        for i in fast[np.argsort(-speed[fast])][: args.top]:
            distance = np.linalg.norm(x - x[i], axis=1)
            near = (distance < support) & (distance > 0.0)
            described.append(
                f"{speed[i]:.1f} m/s at ({x[i, 0]:.3f}, {x[i, 1]:.3f}) phase {a['phase'][i]}"
                f"{' surface' if a['free_surface'][i] else ''}, "
                f"{np.sum(near & fluid)} fluid + {np.sum(near & ~fluid)} wall neighbours"
            )
        t = times[os.path.basename(path)]
        print(f"t = {t:.3f} s: {len(fast)} faster than {args.speed} m/s; " + "; ".join(described))


if __name__ == "__main__":
    main()
