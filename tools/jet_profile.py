#!/usr/bin/python3
"""Centreline gas velocity of the flat-bed jet: the vertical velocity at the centre of the
spout slot, averaged over the gas snapshots (snapshots/gas_<k>.h5) from t = 0.1 s on, at a few
heights; plus the mass balance of the last step (from status.json). Reads a root where
jobs/flat-bed-gas.json ran.

The snapshots hold the velocity at the cell centres (each component the mean of the cell's two
staggered faces); the profile is the mean over the depth (y) of the column of cells that holds the
slot's centre, linearly interpolated between cell centres to each height.

usage: tools/jet_profile.py ROOT [JOB_ID]"""
import sys

import numpy as np

from spoutdem_analysis import RunFolder


def column_profile(centre, width):
    """A reader: the cell centres' x and z, the column i that holds the slot's centre, and the
    depth mean of u_z in it (per z) of one gas snapshot."""
    def read(h):
        nx = int(h.attrs["cells"][0])
        i = min(int(centre / (width / nx)), nx - 1)  # the column that holds the slot's centre
        x, z = h["x_m"][:], h["z_m"][:]
        w = h["velocity_m_s"][:, :, i, 2]  # (nz, ny): u_z of column i
        return x, z, i, w.mean(axis=1)
    return read


def main(argv):
    root = argv[1]
    job = argv[2] if len(argv) > 2 else "flat-bed-gas"
    run = RunFolder.of(root, job)
    manifest = run.manifest
    width = manifest["vessel"]["width_m"]
    centre = manifest["vessel"]["spout"].get("center_x_m", 0.5 * width)
    profiles = []
    for rec in run.read(run.gas_files(), column_profile(centre, width), keep=lambda t, path: not t < 0.1):
        x, z, i, w = rec.value
        profiles.append(w)
    if not profiles:
        sys.exit("no gas snapshot at t >= 0.1 s (the run needs /output/snapshot_interval_s > 0)")
    w = np.mean(profiles, axis=0)
    print(f"{job}: centreline w (m/s) averaged over {len(profiles)} gas snapshots, cell column at "
          f"x = {x[i]:.4f} m")
    for height in (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8):
        print(f"  z = {height:4.2f} m: {np.interp(height, z, w):7.2f}")
    gs = run.status.get("gas", {})
    print(f"last step: global mass imbalance {gs.get('global_imbalance_kg_s')} kg/s, max CFL "
          f"{gs.get('max_cfl')}, pressure iterations {gs.get('pressure_iterations')}, bed pressure "
          f"drop {gs.get('bed_pressure_drop_Pa')} Pa")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
