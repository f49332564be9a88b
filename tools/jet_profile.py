#!/usr/bin/python3
"""Centreline gas velocity of the flat-bed jet (issue 4): the vertical velocity at the centre of the
spout slot, averaged over the checkpoints from t = 0.1 s on, at a few heights; plus the mass
balance of the last step (from status.json). Reads a root where jobs/flat-bed-gas.json ran.

usage: tools/jet_profile.py ROOT [JOB_ID]"""
import glob
import json
import os
import sys

import h5py
import numpy as np

root = sys.argv[1]
job = sys.argv[2] if len(sys.argv) > 2 else "flat-bed-gas"
run = os.path.join(root, "runs", job)
manifest = json.load(open(os.path.join(run, "manifest.json")))
g = manifest["gas"]["grid"]
nx, ny, nz = g["nx"], g["ny"], g["nz"]
height = manifest["vessel"]["height_m"]
width = manifest["vessel"]["width_m"]
centre = manifest["vessel"]["spout"].get("center_x_m", 0.5 * width)
i = min(int(centre / (width / nx)), nx - 1)
profiles = []
for f in sorted(glob.glob(os.path.join(run, "checkpoints", "*.h5"))):
    with h5py.File(f) as h:
        if float(h.attrs["time_s"]) < 0.1:
            continue
        w = h["gas/u_z_m_s"][:].reshape(nz + 1 + 4, ny + 4, nx + 4)[2:nz + 3, 2:ny + 2, 2:nx + 2]
        profiles.append(w[:, :, i].mean(axis=1))
if not profiles:
    sys.exit("no checkpoint at t >= 0.1 s")
w = np.mean(profiles, axis=0)
dz = height / nz
print(f"{job}: centreline w (m/s) averaged over {len(profiles)} checkpoints, column {i} of {nx}")
for z in (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8):
    k = int(round(z / dz))
    print(f"  z = {z:4.2f} m: {w[k]:7.2f}")
status = json.load(open(os.path.join(run, "status.json")))
gs = status.get("gas", {})
print(f"last step: global mass imbalance {gs.get('global_imbalance_kg_s')} kg/s, max CFL "
      f"{gs.get('max_cfl')}, pressure iterations {gs.get('pressure_iterations')}")
