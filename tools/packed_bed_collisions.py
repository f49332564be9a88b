#!/usr/bin/python3
"""Collisions per bead per simulated second in the settling bed of jobs/yue2020.json, against the
flow step, the TC window and the bed depth (docs/validation/yue2020/README.md, "Why the packed bed
costs what it costs").

Each variant is a slice of the job: the full height and depth, --width-fraction of the width (and
of the bead count, so the static bed is as deep as the full bed's), the jet off (the run ends
before the job's gas start), no snapshots, a checkpoint every --checkpoint-interval. The
variant's own settings are JSON pointers applied on top ("/numerics/flow_dt_s=1e-4");
"/particles/count*=0.5" scales a number. The tool runs `spoutdem run` on each, then reads the
collision counters, the time and the bead velocities from the kept checkpoints at --from and --to
and prints, per variant: pair and wall collisions per bead per simulated second and per flow
step, the rms bead speed at --to, and the load-bearing estimate of the mean normal approach
speed v_n = n_layers g / ((1 + e) f), the speed at which impulses alone carry the bed's weight
at the measured pair collision rate f per bead (n_layers = static height / d; see the comment
at its computation).

usage: tools/packed_bed_collisions.py [--bin build/bin/spoutdem] [--root /var/tmp/packed-bed]
           [--width-fraction 0.1] [--from 0.2] [--to 0.3] [--checkpoint-interval 0.05]
           [--jobs 2] [--csv FILE] [--reuse]
           [NAME:POINTER=VALUE[,POINTER=VALUE...] ...]
With no variant: the job's settings, flow step 1e-4 s, t_c 3e-6, 3e-5 and 1e-4 s, half the beads.
"""
import argparse
import concurrent.futures
import csv
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np

from spoutdem_analysis import RunFolder

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

DEFAULT_VARIANTS = [
    "job:",
    "dt-1e-4:/numerics/flow_dt_s=1e-4",
    "tc-3e-6:/collisions/tc_s=3e-6",
    "tc-3e-5:/collisions/tc_s=3e-5",
    "tc-1e-4:/collisions/tc_s=1e-4",
    "half-depth:/particles/count*=0.5",
]


def set_pointer(doc, pointer, text):
    keys = pointer.strip("/").split("/")
    node = doc
    for k in keys[:-1]:
        node = node[k]
    last = keys[-1]
    if last.endswith("*"):
        last = last[:-1]
        node[last] = type(node[last])(node[last] * float(text))
    else:
        node[last] = json.loads(text)


def slice_manifest(job, fraction, t_end, checkpoint_interval=0.05):
    m = json.loads(json.dumps(job))
    m.pop("$schema", None)
    v = m["vessel"]
    v["width_m"] *= fraction
    v["spout"]["center_x_m"] = v["width_m"] / 2
    v["spout"]["width_m"] = min(v["spout"]["width_m"], v["width_m"] / 2)
    grid = m["gas"]["grid"]
    grid["nx"] = max(2, round(grid["nx"] * fraction))
    d = m["particles"]["size_distribution"]["diameter_m"]
    region = m["particles"]["insertion"]["region"]
    region["max_m"][0] = region["max_m"][0] * fraction
    # the lattice's capacity per layer sets how many beads fit; keep the full bed's depth
    m["particles"]["count"] = int(m["particles"]["count"] * fraction) // 100 * 100
    if m["gas"]["start_time_s"] <= t_end:
        sys.exit(f"--to {t_end} reaches the jet's start ({m['gas']['start_time_s']} s)")
    m["run"]["end_time_s"] = t_end
    out = m["output"]
    out["snapshot_interval_s"] = 0.0
    out["checkpoint_interval_s"] = checkpoint_interval
    out["keep_checkpoints"] = 100
    return m, d


def checkpoint_counters(h):
    """The counters, the time and the rms bead speed of one open checkpoint."""
    v = h["particles/velocity_m_s"][:]
    return {
        "t": float(h["sim/time_s"][()]),
        "step": int(h["sim/step"][()]),
        "pair": int(h["sim/pair_collisions"][()]),
        "wall": int(h["sim/wall_collisions"][()]),
        "rms": float(np.sqrt((v**2).sum(axis=1).mean())),
    }


def at_time(rows, t, tolerance):
    best = min(rows, key=lambda r: abs(r["t"] - t))
    if abs(best["t"] - t) > tolerance:
        sys.exit(f"no checkpoint near t = {t} s (have {[r['t'] for r in rows]})")
    return best


def parse():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("variants", nargs="*", default=DEFAULT_VARIANTS)
    ap.add_argument("--bin", default=os.path.join(REPO, "build/bin/spoutdem"))
    ap.add_argument("--job", default=os.path.join(REPO, "jobs/yue2020.json"))
    ap.add_argument("--root", default="/var/tmp/packed-bed")
    ap.add_argument("--width-fraction", type=float, default=0.1)
    ap.add_argument("--from", dest="t0", type=float, default=0.2)
    ap.add_argument("--to", dest="t1", type=float, default=0.3)
    ap.add_argument("--checkpoint-interval", type=float, default=0.05,
                    help="simulated time between checkpoints; --from and --to should be multiples")
    ap.add_argument("--jobs", type=int, default=2, help="variants run at once (one thread each)")
    ap.add_argument("--csv", help="also write the table as CSV")
    ap.add_argument("--reuse", action="store_true",
                    help="keep finished runs (the bin must be the same)")
    a = ap.parse_args()
    if not 0 < a.width_fraction <= 1:
        sys.exit("--width-fraction must be in (0, 1]")
    if not a.t1 > a.t0 > 0:
        sys.exit("need 0 < --from < --to")
    return a


def prepare(a, job):
    """Per variant NAME[:SETS]: its manifest written to ROOT/NAME/manifest.json; (name, sets,
    manifest, bead diameter, root, manifest path, run folder)."""
    prepared = []
    for spec in a.variants:
        name, _, sets = spec.partition(":")
        m, d = slice_manifest(job, a.width_fraction, a.t1, a.checkpoint_interval)
        for s in filter(None, sets.split(",")):
            ptr, _, val = s.partition("=")
            set_pointer(m, ptr, val)
        m["id"] = "packed-" + name
        m["description"] = (f"{a.width_fraction} of the width of jobs/yue2020.json, jet off, "
                            f"settling to {a.t1} s; {sets or 'the job settings'}")
        root = os.path.join(a.root, name)
        os.makedirs(root, exist_ok=True)
        mpath = os.path.join(root, "manifest.json")
        with open(mpath, "w") as f:
            json.dump(m, f, indent=1)
        run_dir = os.path.join(root, "runs", m["id"])
        prepared.append((name, sets, m, d, root, mpath, run_dir))
    return prepared


def run_all(a, prepared):
    """Runs the variants, a.jobs at once (a finished run is kept with --reuse)."""
    def run_one(item):
        name, _, m, _, root, mpath, run_dir = item
        if a.reuse and RunFolder(run_dir).state() == "done":
            return
        shutil.rmtree(run_dir, ignore_errors=True)
        print(f"[{name}] running {m['particles']['count']} beads to {a.t1} s ...", flush=True)
        r = subprocess.run([a.bin, "run", mpath, "--root", root],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            sys.exit(f"[{name}] spoutdem exited {r.returncode}: {r.stderr[-2000:]}")

    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        list(pool.map(run_one, prepared))


def rates(a, name, sets, m, d, run_dir):
    """One variant's row of the table, from its kept checkpoints (each opened once)."""
    g = 9.81
    run = RunFolder(run_dir)
    kept = [r.value for r in run.read(run.checkpoint_files("*.h5"), checkpoint_counters)]
    tol = a.checkpoint_interval / 2
    c0, c1 = at_time(kept, a.t0, tol), at_time(kept, a.t1, tol)
    n = m["particles"]["count"]
    span = c1["t"] - c0["t"]
    steps = c1["step"] - c0["step"]
    f_pair = (c1["pair"] - c0["pair"]) / span / n
    f_wall = (c1["wall"] - c0["wall"]) / span / n
    # static height of a random close packing (0.60) of n beads over the slice's floor
    area = m["vessel"]["width_m"] * m["vessel"]["depth_m"]
    h = n * math.pi * d**3 / 6 / 0.60 / area
    e = m["collisions"]["particle"]["restitution"]
    # the bed's weight is carried by impulses: a bead n layers deep carries (n + 1) m g, on
    # average (n_layers / 2) m g; each pair collision pushes one bead up with (1 + e) m_ab v_n,
    # m_ab = m / 2, and every bead is the lower one of f_pair collisions per second on
    # average: f_pair (1 + e) (m / 2) v_n = (n_layers / 2) m g (the walls' friction, which
    # carries part of the weight in a deep narrow bed, and the contacts' slant are left out)
    v_n = (h / d) * g / ((1 + e) * f_pair)
    return {
        "variant": name,
        "settings": sets or "job",
        "beads": n,
        "static_height_m": round(h, 4),
        "pair_per_bead_per_s": f_pair,
        "wall_per_bead_per_s": f_wall,
        "pair_per_bead_per_step": (c1["pair"] - c0["pair"]) / steps / n,
        "rms_speed_mm_s": 1e3 * c1["rms"],
        "load_bearing_v_n_mm_s": 1e3 * v_n,
    }


def main():
    a = parse()
    with open(a.job) as f:
        job = json.load(f)
    prepared = prepare(a, job)
    run_all(a, prepared)
    rows = [rates(a, name, sets, m, d, run_dir) for name, sets, m, d, root, mpath, run_dir in prepared]
    job_name = os.path.relpath(a.job, REPO)
    print(f"\nt = {a.t0}-{a.t1} s, {a.width_fraction} of the width of {job_name}\n")
    print("| variant | settings | beads | static height (m) | pair coll. / bead / s"
          " | wall coll. / bead / s | pair coll. / bead / step | rms speed at end (mm/s)"
          " | load-bearing v_n (mm/s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['variant']} | {r['settings']} | {r['beads']} | {r['static_height_m']:.3f} | "
              f"{r['pair_per_bead_per_s']:.3g} | {r['wall_per_bead_per_s']:.3g} | "
              f"{r['pair_per_bead_per_step']:.2f} | {r['rms_speed_mm_s']:.2f} | "
              f"{r['load_bearing_v_n_mm_s']:.2f} |")
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
