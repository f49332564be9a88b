#!/usr/bin/python3
"""tools/contacts.py and tools/statics.py on a small real run: 300 glass beads poured into
jobs/janssen-slot.json's slot (about 2 cm of column) under the smooth TC rule, to rest by 0.25 s.

Checked against an independent computation on the catalogue's rows: the tool's collisions per
step and vertical loads equal the means computed here from contact_samples (a sample without a
row for a site carried nothing); and the physics the rows must show: at rest, the floor carries the
column's weight (its mean vertical load over 0.25-0.35 s within 5 % of N m g: the column's
momentum changes by at most a few m g dt per sample, and 50 one-step samples of a ~2 % spread give
a standard error under 1 %), the smooth rule's front and back walls carry none of it by friction
(below 2 % of it: only the collisions outside the window carry friction), and most of the pair
collisions of a bed at rest fall inside the window. statics.py's floor share equals contacts.py's.

usage: test_contacts.py SPOUTDEM_BINARY REPO_DIR"""
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile

import h5py
import numpy as np

import tools_path  # beside this script

binary, repo = sys.argv[1], sys.argv[2]


contacts, statics = tools_path.tools(repo, "contacts", "statics")
failures = []


def check(cond, what):
    print(("ok: " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)


root = tempfile.mkdtemp(prefix="spoutdem-contacts-")
try:
    job = "janssen-smooth-300"
    subprocess.run([binary, "run", os.path.join(repo, "jobs", "janssen-slot.json"), "--root", root,
                    "--set", f"/id={job}", "--set", "/particles/count=300",
                    "--set", "/run/end_time_s=0.35", "--set", "/collisions/tc_rule=smooth",
                    "--set", "/particles/insertion/region/max_m=[0.015,0.014,0.12]"],
                   check=True, stdout=subprocess.DEVNULL)
    run = os.path.join(root, "runs", job)
    t0, t1 = 0.25, 0.35
    r = contacts.analyse(run, t0, t1)
    con = sqlite3.connect(os.path.join(root, "catalog.sqlite"))
    samples = [s for (s,) in con.execute(
        "SELECT sample_index FROM psd_samples WHERE job_id = ? AND time_s >= ? AND time_s <= ?",
        (job, t0, t1))]
    mass = con.execute("SELECT total_mass_kg FROM psd_samples WHERE job_id = ? LIMIT 1",
                       (job,)).fetchone()[0]
    weight = mass * 9.81

    def site_mean(site, expr):
        got = dict(con.execute(
            f"SELECT sample_index, {expr} FROM contact_samples WHERE job_id = ? AND site = ? "
            "AND time_s >= ? AND time_s <= ?", (job, site, t0, t1)).fetchall())
        return sum(got.get(s, 0.0) for s in samples) / len(samples)

    check(r["samples"] == len(samples) and len(samples) >= 50, f"{r['samples']} samples in the window")
    floor = site_mean(14, "impulse_z_N_s / step_s") / weight
    front = site_mean(12, "impulse_z_N_s / step_s") / weight
    back = site_mean(13, "impulse_z_N_s / step_s") / weight
    pairs = site_mean(1, "collisions")
    check(abs(r["sites"]["floor"]["vertical_load_over_weight"] - floor) < 1e-12,
          f"floor load / weight {r['sites']['floor']['vertical_load_over_weight']:.6f} = SQL's {floor:.6f}")
    check(abs(r["sites"]["annulus"]["collisions_per_step"] - pairs) < 1e-9,
          f"annulus collisions per step {r['sites']['annulus']['collisions_per_step']:.3f} = SQL's {pairs:.3f}")
    check(abs(floor - 1.0) < 0.05, f"the floor carries the column's weight at rest: {floor:.4f}")
    check(abs(front) + abs(back) < 0.02, f"the smooth walls carry none of it: {front:.4f} + {back:.4f}")
    share = r["sites"]["annulus"]["window_share"]
    check(share > 0.5, f"most pair collisions of the bed at rest are inside the TC window: {share:.3f}")
    s = statics.read_slot(root, job, t0, t1)
    check(abs(s["floor_share"] - floor) < 1e-12, f"statics.py's floor share {s['floor_share']:.6f} = {floor:.6f}")
    check(0.01 < s["fill_height_m"] < 0.04, f"fill height {100 * s['fill_height_m']:.2f} cm (300 beads: ~2 cm)")
    con.close()
finally:
    shutil.rmtree(root, ignore_errors=True)

# statics.py repose on a synthetic heap: beads of 2.5 mm stacked in columns one diameter wide whose
# tops follow a plane falling at 20 deg from x = 0; the fitted flank angle is 20 deg to the
# bins' discreteness (under 1 deg).
heap = tempfile.mkdtemp(prefix="spoutdem-heap-")
try:
    os.makedirs(os.path.join(heap, "snapshots"))
    d = 0.0025
    xs, zs = [], []
    for k in range(40):
        x = (k + 0.5) * d
        top = max(0.06 - np.tan(np.radians(20.0)) * x, d)
        for j in range(int(top / d)):
            xs.append(x)
            zs.append((j + 0.5) * d)
        xs.append(x)
        zs.append(top - 0.5 * d)  # the bin's top bead ends exactly on the plane
    pos = np.zeros((len(xs), 3))
    pos[:, 0], pos[:, 2] = xs, zs
    with h5py.File(os.path.join(heap, "snapshots", "particles_000000.h5"), "w") as f:
        f["position_m"] = pos
        f["diameter_m"] = np.full(len(xs), d)
        f.attrs["time_s"] = 0.8
    q = statics.repose(heap)
    check(abs(q["angle_deg"] - 20.0) < 1.0, f"the synthetic heap's flank: {q['angle_deg']:.2f} deg (20)")
finally:
    shutil.rmtree(heap, ignore_errors=True)

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all checks passed")
