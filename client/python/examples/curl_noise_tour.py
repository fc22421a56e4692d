#!/usr/bin/env python3
"""A tour of eddy from Python, notebook style: one figure with three panels.

  1. the speed of 3D curl noise on the z = 0 slice, with the obstacle,
     sampled with its exact Jacobian (the printed divergence is ~1e-15);
  2. the same slice as a line integral convolution picture;
  3. particles of a live session advected around the obstacle (a watch).

    /usr/bin/python3 client/python/examples/curl_noise_tour.py \
        --server 127.0.0.1:50051 --out tour.png

Needs matplotlib (Debian: python3-matplotlib) besides the client's own
dependencies; run it from the repository root, or with the package installed.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

import eddy  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--out", default="tour.png")
    args = parser.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit("this example draws with matplotlib: apt-get install python3-matplotlib")

    obstacle = eddy.sphere((0, 0, 0), 0.6)
    field = eddy.curl_noise(octaves=4, frequency=0.5, obstacles=[obstacle])
    with eddy.Client(args.server) as c:
        # 1. Velocity, Jacobian and divergence on a 128 x 128 slice.
        v = c.sample_velocity(field, grid=((-2, 2, 128), (-2, 2, 128), (0, 0, 1)), jacobian=True)
        speed = np.linalg.norm(v.velocity[:, :, 0, :2], axis=-1)
        print("sampled %s: max |v| %.3f, max |div v| %.1e" %
              (v.velocity.shape, speed.max(), np.abs(v.divergence).max()))

        # 2. LIC of the same slice (row 0 is the top of the picture).
        lic = c.render_lic(field, width=256, height=256, bounds=((-2, -2), (2, 2)),
                           length=20, contrast=True)

        # 3. A session: 20k particles around the obstacle, as fast as it
        # goes, watched until step 100.
        s = c.create_session(particles=20000, field=field, integrator="rk4", dt=0.01,
                             run_state="as_fast_as_possible")
        try:
            for snap in s.watch():
                if snap.step >= 100:
                    break
            print("session %s: %r" % (s.id, snap))
        finally:
            s.delete()

    fig, ax = plt.subplots(1, 3, figsize=(13, 4.4))
    ax[0].imshow(speed.T, origin="lower", extent=(-2, 2, -2, 2), cmap="viridis")
    ax[0].set_title("|v| on z = 0 (exact curl)")
    ax[1].imshow(lic, extent=(-2, 2, -2, 2), cmap="gray")
    ax[1].set_title("LIC, z = 0")
    near = np.abs(snap.positions[:, 2]) < 0.2
    ax[2].scatter(snap.positions[near, 0], snap.positions[near, 1], s=0.5, c="k")
    ax[2].set_xlim(-2, 2)
    ax[2].set_ylim(-2, 2)
    ax[2].set_aspect("equal")
    ax[2].set_title("particles |z| < 0.2 after %d steps" % snap.step)
    for a in ax:
        a.add_patch(plt.Circle((0, 0), 0.6, fill=False, color="r"))
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
