#!/usr/bin/env python3
"""What the landslide phase is doing in the frames of a Lituya run.

    python3 validation/slide_state.py RUN_DIR [--phase N] [--every K]

For each frame of RUN_DIR/particles/ (every K-th; default 5) prints, at field scale (lengths
× 675, times and speeds × √675; the run's `report.json` gives the impact time): the time after impact, how many slide particles are fully saturated, the
median viscosity µ̃ of those (Pa·s, as the solver used it: the `viscosity` array), and the
median x and speed of the whole slide. docs/validation.md ("Saturation, the blend and the time
scale") quotes these. The slide is phase 0 in the Lituya cases. Numpy only (VTK used if installed).
"""

import argparse
import glob
import json
import math
import os

import numpy as np
from vtu_frames import frame_arrays

SCALE = 675.0


def frame_times(run_dir):
    """Computed time of every frame, from particles.pvd."""
    times = {}
    with open(os.path.join(run_dir, "particles.pvd")) as pvd:
        for line in pvd:
            if "timestep=" in line and "file=" in line:
                t = float(line.split('timestep="')[1].split('"')[0])
                f = line.split('file="')[1].split('"')[0]
                times[os.path.basename(f)] = t
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run_dir")
    parser.add_argument("--phase", type=int, default=0)
    parser.add_argument("--every", type=int, default=5)
    args = parser.parse_args()
    with open(os.path.join(args.run_dir, "report.json")) as f:
        impact = json.load(f)["impact"]["time_s"]
    times = frame_times(args.run_dir)
    frames = sorted(glob.glob(os.path.join(args.run_dir, "particles", "*.vtu")))
    print("t_after_impact_s  saturated  median_mu_saturated_Pa_s  median_x_m  median_speed_m_s")
    for path in frames[:: args.every]:
        a = frame_arrays(path, ("kind", "phase", "velocity", "viscosity", "saturation"))
        slide = (a["kind"] == 0) & (a["phase"] == args.phase)
        wet = slide & (a["saturation"] > 0.99)
        speed = np.linalg.norm(a["velocity"][slide][:, :2], axis=1) * math.sqrt(SCALE)
        mu = np.median(a["viscosity"][wet]) if wet.any() else float("nan")
        t = times[os.path.basename(path)] * math.sqrt(SCALE) - impact
        print(
            f"{t:16.2f}  {wet.sum():9d}  {mu:24.3g}  "
            f"{np.median(a['position'][slide, 0]) * SCALE:10.0f}  {np.median(speed):16.2f}"
        )


if __name__ == "__main__":
    main()
