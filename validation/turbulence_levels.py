#!/usr/bin/env python3
"""The turbulence of one phase in every frame of a run: k, its velocity scale and ν_T.

    python3 validation/turbulence_levels.py RUN_DIR [--every K] [--phase N] [--scale S]

For each frame of RUN_DIR/particles/ (every K-th; default all) prints the median, the 99th
percentile and the largest turbulent kinetic energy k, the velocity scale u' = √(2k/3) and
the eddy viscosity ν_T of the fluid particles of phase N (default 1, the water of the Lituya
cases), and the fastest of those particles. With --scale S (the case's `output.froude_scale`,
675 for the Lituya experiment) the values are also given at field scale: k × S, u' and |u| ×
√S, ν_T × S^1.5. Whether k-ε's eddy viscosity is of the flow's size, or far above it, shows
here (docs/validation.md, Lituya Bay). Numpy only (VTK used if installed).
"""

import argparse
import glob
import os

import numpy as np
from vtu_frames import frame_arrays


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("--every", type=int, default=1)
    parser.add_argument("--phase", type=int, default=1)
    parser.add_argument("--scale", type=float, default=1.0)
    args = parser.parse_args()

    frames = sorted(glob.glob(os.path.join(args.run_dir, "particles", "frame_*.vtu")))
    if not frames:
        raise SystemExit(f"no frames in {args.run_dir}/particles")
    s = args.scale
    print(
        "frame, k median / p99 / max (m²/s²), u' p99 / max (m/s), "
        "nu_T median / p99 / max (m²/s), fastest |u| (m/s)"
        + (f"; field scale ×{s:g}: u' max, nu_T p99 / max, |u| max" if s != 1.0 else "")
    )
    names = ("kind", "phase", "turbulent_energy", "eddy_viscosity", "velocity")
    for path in frames[:: args.every]:
        a = frame_arrays(path, names)
        keep = (a["kind"] == 0) & (a["phase"] == args.phase)
        k = a["turbulent_energy"][keep]
        nu = a["eddy_viscosity"][keep]
        speed = np.linalg.norm(a["velocity"][keep], axis=1)
        if k.size == 0:
            print(f"{os.path.basename(path)}, no particles of phase {args.phase}")
            continue
        u_prime = np.sqrt(2.0 * np.maximum(k, 0.0) / 3.0)
        k50, k99 = np.percentile(k, [50, 99])
        n50, n99 = np.percentile(nu, [50, 99])
        line = (
            f"{os.path.basename(path)}, {k50:.3g} / {k99:.3g} / {k.max():.3g}, "
            f"{np.percentile(u_prime, 99):.3g} / {u_prime.max():.3g}, "
            f"{n50:.3g} / {n99:.3g} / {nu.max():.3g}, {speed.max():.3g}"
        )
        if s != 1.0:
            line += (
                f"; {u_prime.max() * s**0.5:.3g}, {n99 * s**1.5:.3g} / "
                f"{nu.max() * s**1.5:.3g}, {speed.max() * s**0.5:.3g}"
            )
        print(line)


if __name__ == "__main__":
    main()
