#!/usr/bin/env python3
"""Writes assets/meshes/torus.obj: a closed, watertight torus about the y axis (ring radius R, tube radius r),
N segments around the ring and M around the tube, vertices on the surface, planar quad faces wound outward.
Its volume is N sin(2 pi / N) M sin(2 pi / M) / (4 pi^2) of the torus's 2 pi^2 R r^2 (0.98578 for 48 x 24).

    scripts/make-torus-obj.py [OUT] [--R 0.2] [--r 0.07] [--N 48] [--M 24]
"""
import argparse
import math


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?", default="assets/meshes/torus.obj")
    ap.add_argument("--R", type=float, default=0.2)
    ap.add_argument("--r", type=float, default=0.07)
    ap.add_argument("--N", type=int, default=48)
    ap.add_argument("--M", type=int, default=24)
    a = ap.parse_args()
    lines = [f"# Torus about the y axis: R = {a.R:g} m, r = {a.r:g} m, {a.N} x {a.M} segments "
             f"(tools/make-torus-obj.py)"]
    for i in range(a.N):
        phi = 2.0 * math.pi * i / a.N
        for j in range(a.M):
            theta = 2.0 * math.pi * j / a.M
            rho = a.R + a.r * math.cos(theta)
            lines.append(f"v {rho * math.cos(phi):.6f} {a.r * math.sin(theta):.6f} {rho * math.sin(phi):.6f}")
    index = lambda i, j: (i % a.N) * a.M + (j % a.M) + 1
    # (i, j) -> (i, j + 1) -> (i + 1, j + 1) -> (i + 1, j): counter-clockwise seen from outside.
    for i in range(a.N):
        for j in range(a.M):
            lines.append(f"f {index(i, j)} {index(i, j + 1)} {index(i + 1, j + 1)} {index(i + 1, j)}")
    with open(a.out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
