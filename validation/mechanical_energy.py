#!/usr/bin/env python3
"""Mechanical energy of the water in every frame of a run, and its fastest particle.

    python3 validation/mechanical_energy.py RUN_DIR [--gravity G]

For each frame of RUN_DIR/particles/ prints the mean over the fluid particles of the kinetic
energy ½|u|² and the potential energy G z (z as the case measures it), their sum in J/kg, and
where the fastest fluid particle is and how fast; with --support R (the kernel support, 3.9 dx)
also how many fluid neighbours it has. Flows with free-slip walls and no inflow can only lose
this energy (docs/validation.md, dam break). Needs `pip install scipy` (VTK used if installed).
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
    parser.add_argument("--gravity", type=float, default=9.81)
    parser.add_argument("--support", type=float, default=None,
                        help="kernel support radius in m (3.9 dx); prints the fastest "
                             "particle's fluid neighbours when given")
    args = parser.parse_args()
    frames = sorted(glob.glob(os.path.join(args.run_dir, "particles", "frame_*.vtu")))
    if not frames:
        raise SystemExit(f"no frames under {args.run_dir}/particles")
    print("frame kinetic_J_kg potential_J_kg total_J_kg fastest_m_s fastest_x_m fastest_z_m"
          + (" fastest_fluid_neighbours" if args.support else ""))
    for path in frames:
        a = frame_arrays(path, ["kind", "velocity"])
        fluid = a["kind"] == 0
        xy = a["position"][fluid]
        speed = np.linalg.norm(a["velocity"][fluid][:, :2], axis=1)
        kinetic = 0.5 * (speed ** 2).mean()
        potential = args.gravity * xy[:, 1].mean()
        k = int(np.argmax(speed))
        line = (f"{os.path.basename(path)[6:-4]} {kinetic:.4f} {potential:.4f} "
                f"{kinetic + potential:.4f} {speed[k]:.2f} {xy[k, 0]:.4f} {xy[k, 1]:.4f}")
        if args.support:
            near = cKDTree(xy).query_ball_point(xy[k], args.support)
            line += f" {len(near) - 1}"
        print(line)


if __name__ == "__main__":
    main()
