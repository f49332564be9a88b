#!/usr/bin/python3
"""tools/packed_bed_collisions.py on two tiny slices of jobs/yue2020.json (2 % of the width, 3500
beads, 0.04 s): the slices validate and keep the full bed's depth, the variant's pointer lands in
the run's manifest, and every figure of the CSV equals an independent computation from the runs'
own checkpoints (counters and velocities read here with h5py, the load-bearing speed from its
formula written out again).

usage: test_packed_bed_collisions.py SPOUTDEM_BINARY REPO_DIR"""
import csv
import glob
import json
import math
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

binary, repo = sys.argv[1], sys.argv[2]
tool = os.path.join(repo, "tools", "packed_bed_collisions.py")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def close(a, b, rel=1e-9):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


with open(os.path.join(repo, "jobs", "yue2020.json")) as f:
    full = json.load(f)

with tempfile.TemporaryDirectory(prefix="spoutdem-pbc-") as root:
    out_csv = os.path.join(root, "out.csv")
    r = subprocess.run([sys.executable, tool, "--bin", binary, "--root", root,
                        "--width-fraction", "0.02", "--from", "0.02", "--to", "0.04",
                        "--checkpoint-interval", "0.01", "--csv", out_csv,
                        "job:", "dt:/numerics/flow_dt_s=1e-4"],
                       capture_output=True, text=True)
    check(r.returncode == 0, "tool failed: " + r.stdout[-2000:] + r.stderr[-2000:])
    check("| job | job | 3500 |" in r.stdout, "markdown table row of the job variant")
    with open(out_csv) as f:
        rows = {row["variant"]: row for row in csv.DictReader(f)}
    check(set(rows) == {"job", "dt"}, f"CSV variants {sorted(rows)}")

    for name, dt in (("job", full["numerics"]["flow_dt_s"]), ("dt", 1e-4)):
        run_dir = os.path.join(root, name, "runs", "packed-" + name)
        with open(os.path.join(run_dir, "manifest.json")) as f:
            m = json.load(f)
        # the manifest the run holds validates (spoutdem validate) and is the slice asked for
        v = subprocess.run([binary, "validate", os.path.join(root, name, "manifest.json")],
                           capture_output=True, text=True)
        check(v.returncode == 0, f"{name}: slice manifest does not validate: {v.stdout}{v.stderr}")
        check(close(m["numerics"]["flow_dt_s"], dt), f"{name}: flow step {m['numerics']}")
        check(m["gas"]["start_time_s"] > m["run"]["end_time_s"], f"{name}: jet not off")
        check(m["particles"]["count"] == 3500, f"{name}: count {m['particles']['count']}")
        # beads per floor area as in the full job (the depth of the static bed), within the
        # rounding of the count down to a hundred
        per_area_full = full["particles"]["count"] / (full["vessel"]["width_m"] *
                                                      full["vessel"]["depth_m"])
        per_area = m["particles"]["count"] / (m["vessel"]["width_m"] * m["vessel"]["depth_m"])
        check(abs(per_area / per_area_full - 1) < 0.03, f"{name}: beads per area {per_area}")

        # independent computation from the checkpoints at 0.02 and 0.04 s
        snaps = {}
        for path in glob.glob(os.path.join(run_dir, "checkpoints", "*.h5")):
            with h5py.File(path, "r") as h:
                t = float(h["sim/time_s"][()])
                snaps[round(t, 6)] = (t, int(h["sim/step"][()]), int(h["sim/pair_collisions"][()]),
                                      int(h["sim/wall_collisions"][()]),
                                      h["particles/velocity_m_s"][:])
        check(0.02 in snaps and 0.04 in snaps, f"{name}: checkpoints at {sorted(snaps)}")
        if not (0.02 in snaps and 0.04 in snaps):
            continue
        t0, s0, p0, w0, _ = snaps[0.02]
        t1, s1, p1, w1, v1 = snaps[0.04]
        n = 3500
        pair_rate = (p1 - p0) / (t1 - t0) / n
        check(p1 > p0, f"{name}: no pair collisions between 0.02 and 0.04 s")
        row = rows.get(name, {})
        check(close(float(row.get("pair_per_bead_per_s", "nan")), pair_rate, 1e-12),
              f"{name}: pair rate {row.get('pair_per_bead_per_s')} vs {pair_rate}")
        check(close(float(row.get("wall_per_bead_per_s", "nan")), (w1 - w0) / (t1 - t0) / n,
                    1e-12), f"{name}: wall rate")
        check(close(float(row.get("pair_per_bead_per_step", "nan")), (p1 - p0) / (s1 - s0) / n,
                    1e-12), f"{name}: per step")
        # the steps between the two checkpoints are the simulated span over the flow step
        check(abs((s1 - s0) - (t1 - t0) / dt) < 0.5, f"{name}: steps {s1 - s0}")
        rms = 1e3 * math.sqrt(float(np.mean(np.sum(v1 * v1, axis=1))))
        check(close(float(row.get("rms_speed_mm_s", "nan")), rms, 1e-9), f"{name}: rms speed")
        d = full["particles"]["size_distribution"]["diameter_m"]
        e = full["collisions"]["particle"]["restitution"]
        h = n * (math.pi / 6) * d**3 / 0.60 / (m["vessel"]["width_m"] * m["vessel"]["depth_m"])
        v_n = (h / d) * 9.81 / ((1 + e) * pair_rate)
        check(close(float(row.get("load_bearing_v_n_mm_s", "nan")), 1e3 * v_n, 1e-9),
              f"{name}: load-bearing speed")

    # a request the tool must refuse: --to at or past the jet's start
    r = subprocess.run([sys.executable, tool, "--bin", binary, "--root", root, "--to", "0.5",
                        "--from", "0.1", "job:"], capture_output=True, text=True)
    check(r.returncode != 0 and "jet" in r.stderr, f"--to past the jet: {r.returncode} {r.stderr}")

if failures:
    print(f"{len(failures)} failure(s)")
    sys.exit(1)
print("packed_bed_collisions: all checks passed")
