#!/usr/bin/python3
"""Verification of the coupled gas-particle step on jobs/packed-bed.json, too long for CI
(about 15 minutes on 2 cores): the gas velocity is ramped from 0 to 3 m/s over 1.5 s through a
bed of 6000 glass beads of 2 mm.

  1. below U_mf the measured pressure drop (between the centres of the bottom and top cell rows,
     gas hydrostatics removed) equals the drag law's prediction integrated over the same span
     from the mapped eps_f of every face, -dp/dz = beta(eps_f, U/eps_f) U/eps_f^2 (Koch-Hill), within 3 %;
  2. the bed fluidizes (pressure drop first reaches its buoyant weight per area) within 5 % of the
     closed-form U_mf of the packed bed's mean eps_f (Koch-Hill);
  3. above 1.3 U_mf the time-averaged pressure drop equals the buoyant weight per area within 2 %.

usage: tools/verify_packed_bed.py [BUILD_DIR]   (runs build/bin/spoutdem into a temporary root)
       tools/verify_packed_bed.py --analyse ROOT   (a root where packed-bed already ran with
       --set /output/keep_checkpoints=40 --set /output/checkpoint_interval_s=0.05)
Prints the table and PASS/FAIL per criterion; exit 0 if all pass."""
import os
import subprocess
import sys
import tempfile

import numpy as np

import work_precision as wp  # tools/work_precision.py, beside this script (the independent closure formulas)
from spoutdem_analysis import RunFolder

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MU, RHO, RHO_P, G, D = 1.8e-5, 1.2, 2500.0, 9.81, 0.002
NX, NY, NZ, H, A = 8, 3, 60, 0.3, 0.04 * 0.015
U_MAX, RAMP = 3.0, 1.5


def koch_hill_beta(eps_f, slip):
    """Koch-Hill's beta for this bed's beads and air (the formula of tools/work_precision.py)."""
    return wp.koch_hill_beta(eps_f, slip, D, MU, RHO)


def u_mf(eps_f):
    return wp.u_mf_koch_hill(eps_f, D, MU, RHO, RHO_P)


def interior(ds, shape):
    return ds[:].reshape(shape[2] + 4, shape[1] + 4, shape[0] + 4)[2:-2, 2:-2, 2:-2]


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--analyse":
        return analyse(sys.argv[2])
    build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build")
    exe = os.path.join(build, "bin", "spoutdem")
    with tempfile.TemporaryDirectory() as root:
        subprocess.run([exe, "run", os.path.join(ROOT, "jobs", "packed-bed.json"), "--root", root,
                        "--set", "/output/keep_checkpoints=40", "--set",
                        "/output/checkpoint_interval_s=0.05", "--set",
                        "/output/snapshot_interval_s=0"], check=True)
        return analyse(root)


def sample(h):
    """(t, U, measured dp, drag law's dp, W/A, the packed bed's eps_f) of one open checkpoint."""
    t = float(h.attrs["time_s"])
    u = U_MAX * min(t / RAMP, 1.0)
    eps = interior(h["gas/eps_f_prev"], (NX, NY, NZ))
    p = interior(h["gas/p_Pa"], (NX, NY, NZ)).mean(axis=(1, 2))
    hz = H / NZ
    measured = p[0] - p[-1] - RHO * G * (H - hz)
    faces = np.minimum(0.5 * (eps[1:] + eps[:-1]), 1 - 1e-12)
    predicted = sum(np.mean(koch_hill_beta(e, u / e) * u / e ** 2) * hz for e in faces)
    weight = h["particles/mass_kg"][:].sum() * G * (1 - RHO / RHO_P) / A
    bed = eps[:3].mean()  # the packed bed's lower rows
    return t, u, measured, predicted, weight, bed


def analyse(root):
    run = RunFolder.of(root, "packed-bed")
    rows = [r.value for r in run.read(run.checkpoint_files("*.h5")[1:], sample)]
    print(" t [s]  U [m/s]  dp [Pa]  drag law [Pa]  ratio   dp/W")
    for t, u, m, pr, w, _ in rows:
        print(f" {t:5.2f}  {u:6.2f}  {m:8.1f}  {pr:12.1f}  {m / pr:6.4f}  {m / w:6.3f}")
    eps_packed = np.mean([r[5] for r in rows if 0.2 <= r[0] <= 0.4])
    umf = u_mf(eps_packed)
    below = [abs(m / pr - 1) for t, u, m, pr, w, _ in rows if 0.3 * umf <= u <= 0.9 * umf]
    c1 = bool(below) and max(below) < 0.03
    first = next((u for t, u, m, pr, w, _ in rows if m >= w), None)
    c2 = first is not None and abs(first / umf - 1) < 0.05
    above = [m / w for t, u, m, pr, w, _ in rows if u >= 1.3 * umf]
    c3 = len(above) > 3 and abs(np.mean(above) - 1) < 0.02
    print(f"packed eps_f {eps_packed:.3f}, closed-form U_mf {umf:.3f} m/s")
    print(f"1. below U_mf: worst |dp/drag law - 1| = {max(below) if below else float('nan'):.4f}"
          f" (< 0.03): {'PASS' if c1 else 'FAIL'}")
    print(f"2. fluidizes at U = {first} m/s vs U_mf {umf:.3f} (within 5 %; the samples are "
          f"{U_MAX * 0.05 / RAMP:.2f} m/s apart): {'PASS' if c2 else 'FAIL'}")
    print(f"3. above 1.3 U_mf: mean dp/W = {np.mean(above) if above else float('nan'):.4f} over "
          f"{len(above)} samples (within 2 %): {'PASS' if c3 else 'FAIL'}")
    return 0 if (c1 and c2 and c3) else 1


if __name__ == "__main__":
    sys.exit(main())
