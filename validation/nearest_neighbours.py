#!/usr/bin/env python3
"""Nearest-neighbour spacing of the fluid particles in every frame of a run.

    python3 validation/nearest_neighbours.py RUN_DIR DX [--every K] [--phase N]

For each frame of RUN_DIR/particles/ (every K-th; default all) prints the smallest, the 1st and
5th percentile and the median distance from a fluid particle to its nearest fluid neighbour, in
units of DX (the case's particles.dx), and how many particles are nearer than DX/2. Particles
that pair up show here before a run slows down (docs/validation.md, dam break). Needs
`pip install scipy` (VTK used if installed).
"""

import argparse
import glob
import os

import numpy as np
from scipy.spatial import cKDTree
from vtu_frames import frame_arrays


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("dx", type=float)
    parser.add_argument("--every", type=int, default=1)
    parser.add_argument("--phase", type=int, help="only fluid particles of this phase")
    args = parser.parse_args()

    frames = sorted(glob.glob(os.path.join(args.run_dir, "particles", "frame_*.vtu")))
    if not frames:
        raise SystemExit(f"no frames in {args.run_dir}/particles")
    print("frame, min, p1, p5, median (in dx), nearer than dx/2")
    for path in frames[:: args.every]:
        a = frame_arrays(path, ("kind", "phase"))
        points, kind, phase = a["position"], a["kind"], a["phase"]
        keep = kind == 0
        if args.phase is not None:
            keep &= phase == args.phase
        fluid = points[keep]
        if len(fluid) < 2:
            continue
        distance, _ = cKDTree(fluid).query(fluid, k=2)
        nearest = distance[:, 1] / args.dx
        print(
            f"{os.path.basename(path)}, {nearest.min():.3f}, {np.percentile(nearest, 1):.3f}, "
            f"{np.percentile(nearest, 5):.3f}, {np.median(nearest):.3f}, "
            f"{int((nearest < 0.5).sum())}"
        )


if __name__ == "__main__":
    main()
