#!/usr/bin/python3
"""tools/yue2020_profiles.py on a small finished run of jobs/yue2020.json (3000 beads, 10 ms, the
jet on from t = 0): its CSV profiles equal an independent computation from the snapshots (a plain
loop over the particle samples, bins from the stations written out by hand), and its profile
metrics equal closed-form values on synthetic profiles.

usage: test_yue2020_profiles.py SPOUTDEM_BINARY REPO_DIR"""
import csv
import glob
import importlib.util
import math
import os
import subprocess
import sys
import tempfile

import h5py

binary, repo = sys.argv[1], sys.argv[2]
spec = importlib.util.spec_from_file_location("yp", os.path.join(repo, "tools", "yue2020_profiles.py"))
yp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(yp)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


# 1. Metrics on synthetic profiles: a tent of peak 2 at x = 0 falling to 0 at ±20 mm (stations
# every 5 mm): half the peak at ±10 mm, width 20 mm; annulus (|x| >= 30) all 0.1.
xs = [-50.0 + 5.0 * k for k in range(21)]
tent = [max(0.1, 2.0 * (1.0 - abs(x) / 20.0)) for x in xs]
m = yp.metrics(xs, tent, 30.0)
check(abs(m["axis"] - 2.0) < 1e-12, f"tent axis {m['axis']}")
check(abs(m["peak"] - 2.0) < 1e-12, f"tent peak {m['peak']}")
check(abs(m["width_mm"] - 20.0) < 1e-9, f"tent width {m['width_mm']}")
check(abs(m["annulus"] - 0.1) < 1e-12, f"tent annulus {m['annulus']}")
# Off-axis peak (a deflected spout): axis value interpolated between the stations at ±2.5 mm.
xs2 = [-7.5, -2.5, 2.5, 7.5, 12.5]
v2 = [0.0, 1.0, 3.0, 4.0, 0.0]
m2 = yp.metrics(xs2, v2, 10.0)
check(abs(m2["axis"] - 2.0) < 1e-12, f"deflected axis {m2['axis']}")
# Half peak 2: left crossing on the segment (-2.5, 1) - (2.5, 3) at x = 0; right on (7.5, 4) -
# (12.5, 0) at x = 7.5 + 2 * 5 / 4 = 10: width 10.
check(abs(m2["width_mm"] - 10.0) < 1e-9, f"deflected width {m2['width_mm']}")

# 2. A small finished run.
with tempfile.TemporaryDirectory(prefix="spoutdem-yue-") as root:
    r = subprocess.run([binary, "run", os.path.join(repo, "jobs", "yue2020.json"), "--root", root,
                        "--set", "/run/end_time_s=0.01", "--set", "/particles/count=3000",
                        "--set", "/gas/start_time_s=0", "--set", "/gas/ramp_time_s=0.002",
                        "--set", "/output/snapshot_interval_s=0.0025"],
                       capture_output=True, text=True)
    check(r.returncode == 0, "run failed: " + r.stdout[-2000:] + r.stderr[-2000:])
    out = os.path.join(root, "profiles")
    r = subprocess.run([sys.executable, os.path.join(repo, "tools", "yue2020_profiles.py"), root,
                        "--from", "0.0025", "--out", out, "--h0", "0.01", "--band-mm", "4"],
                       capture_output=True, text=True)
    check(r.returncode == 0, "tool failed: " + r.stdout[-2000:] + r.stderr[-2000:])
    rows = list(csv.DictReader(open(os.path.join(out, "yue2020_koch_hill.csv"))))
    check(len(rows) == 20 * 40, f"{len(rows)} CSV rows, expected 20 heights x 40 stations")
    check(len(glob.glob(os.path.join(out, "yue2020_koch_hill_H*.png"))) == 4, "four plots")
    # Independent: every particle sample of the snapshots at t >= 0.0025 s, binned by a loop.
    stations = [float(row["x_mm"]) for row in
                csv.DictReader(open(os.path.join(repo, "docs/validation/yue2020/data/"
                                                 "particle_speed_H015.csv")))]
    stations.sort()
    edges = [-140.0] + [0.5 * (a + b) for a, b in zip(stations, stations[1:])] + [140.0]
    samples = {}
    snaps = 0
    for f in sorted(glob.glob(os.path.join(root, "runs/yue2020/snapshots/particles_*.h5"))):
        with h5py.File(f, "r") as h:
            if float(h.attrs["time_s"]) < 0.0025 - 1e-12:
                continue
            snaps += 1
            for (x, y, z), (u, v, w) in zip(h["position_m"][:], h["velocity_m_s"][:]):
                xm = 1e3 * (x - 0.14)
                for hk in range(1, 21):
                    if abs(z - 0.05 * hk * 0.01) <= 0.002:
                        b = max(i for i in range(40) if edges[i] <= xm)
                        samples.setdefault((hk, b), []).append(math.sqrt(u * u + v * v + w * w))
    check(snaps == 4, f"{snaps} snapshots at t >= 2.5 ms, expected 4")
    compared = 0
    for row in rows:
        hk = round(float(row["H_over_H0"]) / 0.05)
        b = stations.index(float(row["x_mm"])) if float(row["x_mm"]) in stations else \
            min(range(40), key=lambda i: abs(stations[i] - float(row["x_mm"])))
        s = samples.get((hk, b), [])
        check(int(row["samples"]) == len(s), f"samples at H {hk} bin {b}: {row['samples']} vs {len(s)}")
        if s:
            mean = sum(s) / len(s)
            check(abs(float(row["speed_mean_m_s"]) - mean) <= 1e-5 * mean + 1e-12,
                  f"mean at H {hk} bin {b}: {row['speed_mean_m_s']} vs {mean}")
            compared += 1
    check(compared > 200, f"only {compared} bins with samples")

if failures:
    print(f"{len(failures)} failure(s)")
    sys.exit(1)
print("yue2020_profiles: all checks passed")
