#!/usr/bin/python3
"""Where the TC window acts and what the walls carry, over a window of a run (contact_samples).

usage: tools/contacts.py RUN_DIR [--from T_S] [--to T_S] [--json OUT]

Reads the catalogue's contact_samples (ROOT/catalog.sqlite, ROOT = RUN_DIR/../..): at each psd
sample, the event engine's sums over the last flow step per site (docs/model.md section 3.4):
  regions   spout_column (pair collisions whose contact point lies over the slot, below the bed
            surface), annulus (the rest below it), freeboard (above it: fountain and freeboard);
            the bed surface is the 95th percentile of the centres' heights of the spheres farther
            than two slot widths from the slot's centre, at the start of the step;
  walls     side_x0/side_x1 (x = 0, L_x), front_y0/back_y1 (y = 0, L_y), floor, top.
Per site, over the samples with T_S <= t <= --to:
  collisions per step     the mean count of collisions in a sampled step;
  window share            Σ window collisions / Σ collisions, and the same for the normal impulse;
  friction ratio          Σ|J_t| / Σ|J_n| (at most the friction coefficient; 0 for smooth contacts);
  vertical load / weight  walls: the mean of Σ J_z / step over the samples (a sample without a
                          collision at a site carried 0), over the beads' weight N m g from
                          psd_samples.total_mass_kg (the buoyant weight is 0.9995 of it in air).
Each sample is one flow step: the means are over samples, so they are unbiased but noisy; the
printed +- is the standard error of the mean over samples (correlated samples: take it as a lower
bound).
Needs Debian's python3 (sqlite3); no plotting."""
import argparse
import json
import math
import sys

from spoutdem_analysis import Catalogue, RunFolder, mean_se

G = 9.81
SITES = {0: "spout_column", 1: "annulus", 2: "freeboard", 10: "side_x0", 11: "side_x1",
         12: "front_y0", 13: "back_y1", 14: "floor", 15: "top"}


def analyse(run_dir, t_from, t_to):
    run = RunFolder(run_dir)
    job_id = run.folder_name
    con = Catalogue(run.root)
    samples = [r[0] for r in con.execute(
        "SELECT sample_index FROM psd_samples WHERE job_id = ? AND time_s >= ? AND time_s <= ? "
        "ORDER BY sample_index", (job_id, t_from, t_to))]
    mass = con.execute(
        "SELECT avg(total_mass_kg) FROM psd_samples WHERE job_id = ? AND time_s >= ? AND time_s <= ?",
        (job_id, t_from, t_to)).fetchone()[0]
    rows = con.execute(
        "SELECT sample_index, site, collisions, window_collisions, normal_impulse_N_s, "
        "window_normal_impulse_N_s, tangential_impulse_N_s, impulse_z_N_s / step_s, bed_surface_m "
        "FROM contact_samples WHERE job_id = ? AND time_s >= ? AND time_s <= ?",
        (job_id, t_from, t_to)).fetchall()
    con.close()
    n = len(samples)
    out = {"job_id": job_id, "window_s": [t_from, t_to], "samples": n,
           "weight_N": None if mass is None else mass * G, "sites": {}}
    if n == 0:
        return out
    surface = {}
    for site, name in SITES.items():
        mine = {r[0]: r for r in rows if r[1] == site}
        for r in mine.values():
            surface[r[0]] = r[8]
        if not mine:
            continue
        coll = [mine[s][2] if s in mine else 0 for s in samples]
        load = [mine[s][7] if s in mine else 0.0 for s in samples]
        sums = [sum(r[k] for r in mine.values()) for k in (2, 3, 4, 5, 6)]
        c_mean, c_se = mean_se(coll)
        entry = {
            "collisions_per_step": c_mean, "collisions_per_step_se": c_se,
            "window_share": sums[1] / sums[0] if sums[0] else None,
            "window_share_of_normal_impulse": sums[3] / sums[2] if sums[2] else None,
            "friction_ratio": sums[4] / sums[2] if sums[2] else None,
        }
        if site >= 10 and out["weight_N"]:
            l_mean, l_se = mean_se(load)
            entry["vertical_load_over_weight"] = l_mean / out["weight_N"]
            entry["vertical_load_over_weight_se"] = l_se / out["weight_N"]
        out["sites"][name] = entry
    out["bed_surface_m"] = mean_se(list(surface.values()))[0] if surface else None
    return out


def fmt(x, spec=".3f"):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--from", dest="t_from", type=float, default=0.0)
    ap.add_argument("--to", dest="t_to", type=float, default=1e30)
    ap.add_argument("--json", help="write the numbers to this file")
    args = ap.parse_args(argv)
    r = analyse(args.run_dir, args.t_from, args.t_to)
    print(f"{r['job_id']}: {r['samples']} samples in [{args.t_from}, {args.t_to}] s, "
          f"weight {fmt(r['weight_N'], '.4g')} N, bed surface {fmt(r.get('bed_surface_m'), '.4f')} m")
    print("| site | collisions per step | window share (count, normal impulse) | Σ\\|J_t\\|/Σ\\|J_n\\| "
          "| vertical load / weight |")
    print("|---|---|---|---|---|")
    for name, e in r["sites"].items():
        load = ("-" if "vertical_load_over_weight" not in e else
                f"{e['vertical_load_over_weight']:.3f} ± {e['vertical_load_over_weight_se']:.3f}")
        print(f"| {name} | {e['collisions_per_step']:.1f} ± {fmt(e['collisions_per_step_se'], '.1f')} | "
              f"{fmt(e['window_share'])}, {fmt(e['window_share_of_normal_impulse'])} | "
              f"{fmt(e['friction_ratio'])} | {load} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(r, f, indent=1, allow_nan=False, default=lambda x: None)
    return 0 if r["samples"] else 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
