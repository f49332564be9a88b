#!/usr/bin/python3
"""Granular statics without gas, for each TC rule (collisions.tc_rule) and the soft-sphere model: Janssen's slot.

usage: tools/statics.py janssen ROOT [--spoutdem BIN] [--counts N ...] [--rules R ...]
                                     [--from T_S] [--to T_S] [--threads K] [--out FILE.md]
       tools/statics.py repose RUN_DIR [RUN_DIR ...]

repose: the slope of the heap a collapsed block leaves (jobs/heap-collapse.json): from the last
snapshot, the surface height h(x) in bins one diameter wide (the highest bead top over the depth),
and the angle atan(-dh/dx) of a least-squares line through the bins of the flank between 20 % and
80 % of the heap's highest bin; the heap's runout (the farthest bead top above half a diameter)
beside it.

Runs jobs/janssen-slot.json (beads poured into a slot 14 mm deep between two walls, periodic in x)
once per bead count and rule, as job `janssen-<rule>-<count>` under ROOT (a run that is done is
read, not run again), and reads from the catalogue's contact_samples (one flow step's sums at the
psd cadence) the vertical load of the floor (site 14) and of the front and back walls (12, 13),
averaged over the samples with T_S <= t <= --to (default 0.4 s to the end), by tools/contacts.py
(the window share is its ratio of sums, Σ window collisions / Σ collisions).

Definitions:
  weight W      N m g of the beads (psd_samples.total_mass_kg g; no gas, so no buoyancy);
  floor share   the floor's mean vertical load / W; the walls' share likewise (their sum is 1 to
                the noise of the averages: the column is at rest, its momentum does not change);
  fill height H twice the mean height of the bead centres in the last snapshot (a column of
                uniform packing from the floor to H);
  Janssen       a column between two walls D apart (periodic in x) at rest, with a wall friction
                mu_w fully mobilised and a ratio K of horizontal to vertical stress, has the floor
                share  lambda / H (1 - exp(-H / lambda)),  lambda = D / (2 K mu_w)
                (Janssen 1895; Sperl 2006, Granular Matter 8:59, for the history). For spheres K
                lies between 0.4 and 1 (Jaky's 1 - sin(phi) for internal friction angles of
                20-35 deg gives 0.43-0.66; a fluid-like packing, 1): the band printed is that of
                K in [0.4, 1.0] with the manifest's wall friction.
Needs Debian's python3-h5py and python3-numpy."""
import argparse
import math
import os
import subprocess
import sys

import numpy as np

import contacts  # tools/contacts.py, beside this script
from spoutdem_analysis import RunFolder, datasets

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
RULES = ["smooth", "rough_walls", "rough", "rough_elastic"]
# The soft-sphere model (collisions.model soft_sphere, its defaults) beside the hard-sphere rules.
SOFT = "soft_sphere"


def janssen_share(h, lam):
    """Janssen's floor share of a column of height h with the length lambda."""
    return lam / h * (1.0 - math.exp(-h / lam))


def run_job(spoutdem, root, manifest, job_id, count, rule, threads):
    """Runs one slot (resuming a run that stopped; a done run is left as it is)."""
    if RunFolder.of(root, job_id).state() == "done":
        return
    model = "/collisions/model=soft_sphere" if rule == SOFT else f"/collisions/tc_rule={rule}"
    cmd = [spoutdem, "run", manifest, "--root", root, "--set", f"/id={job_id}",
           "--set", f"/particles/count={count}", "--set", model,
           "--set", f"/numerics/threads={threads}"]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def read_slot(root, job_id, t_from, t_to):
    """The slot's loads and fill height of one run (see the module's definitions); the per-site
    averages are contacts.py's."""
    run = RunFolder.of(root, job_id)
    manifest = run.manifest
    c = contacts.analyse(run.path, t_from, t_to)
    sites = c["sites"]
    z = run.read_one(run.particle_files()[-1], lambda f: np.asarray(f["position_m"][:, 2]),
                     require_time=False).value

    def share(name):
        # A wall without a collision in the window carried nothing.
        return sites.get(name, {}).get("vertical_load_over_weight", 0.0)

    out = {
        "job_id": job_id,
        "count": int(len(z)),
        "rule": (SOFT if manifest["collisions"].get("model") == SOFT
                 else manifest["collisions"].get("tc_rule", "smooth")),
        "samples": c["samples"],
        "weight_N": c["weight_N"],
        "fill_height_m": 2.0 * float(z.mean()),
        "floor_share": share("floor"),
        "walls_share": share("front_y0") + share("back_y1"),
        "depth_m": manifest["vessel"]["depth_m"],
        "wall_friction": manifest["collisions"]["wall"]["friction"],
    }
    for name, key in (("floor", "floor"), ("front_y0", "front")):
        out[f"{key}_window_share"] = sites.get(name, {}).get("window_share")
        out[f"{key}_friction_ratio"] = sites.get(name, {}).get("friction_ratio")
    status = run.status
    out["wall_s"] = status.get("wall_s")
    out["pair_collisions"] = status.get("counters", {}).get("pair_collisions")
    out["event_cap_hits"] = status.get("counters", {}).get("event_cap_hits")
    return out


def janssen_band(r):
    """Janssen's floor share at r's fill height for K in [0.4, 1.0]."""
    shares = [janssen_share(r["fill_height_m"], r["depth_m"] / (2.0 * k * r["wall_friction"]))
              for k in (0.4, 1.0)]
    return min(shares), max(shares)


def fmt(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


def report(results):
    lines = ["| rule | beads | H (cm) | floor share | walls' share | Janssen's floor share (K 0.4-1) "
             "| front wall: window share, Σ\\|J_t\\|/Σ\\|J_n\\| | pair collisions | cap hits | wall time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        lo, hi = janssen_band(r)
        lines.append(
            f"| {r['rule']} | {r['count']} | {100 * r['fill_height_m']:.1f} | {r['floor_share']:.3f} | "
            f"{r['walls_share']:.3f} | {lo:.2f}-{hi:.2f} | {fmt(r['front_window_share'])}, "
            f"{fmt(r['front_friction_ratio'])} | {r['pair_collisions']} | {r['event_cap_hits']} | "
            f"{fmt(r['wall_s'], '.0f')} |")
    return "\n".join(lines)


def repose(run_dir):
    """The heap's surface angle (deg), height and runout of one run (the module's definitions)."""
    run = RunFolder(run_dir)
    last = run.read_one(run.particle_files()[-1], datasets("position_m", "diameter_m"), require_time=False)
    x = np.asarray(last.value["position_m"][:, 0])
    z = np.asarray(last.value["position_m"][:, 2])
    d = np.asarray(last.value["diameter_m"][:])
    t = last.time_s
    top = z + 0.5 * d
    width = float(d.max())
    bins = np.floor(x / width).astype(int)
    h = np.zeros(bins.max() + 1)
    np.maximum.at(h, bins, top)
    centres = (np.arange(len(h)) + 0.5) * width
    peak = int(np.argmax(h))
    flank = [k for k in range(peak, len(h)) if 0.2 * h[peak] <= h[k] <= 0.8 * h[peak]]
    angle = float("nan")
    if len(flank) >= 3:
        slope = np.polyfit(centres[flank], h[flank], 1)[0]
        angle = math.degrees(math.atan(-slope))
    runout = float(x[top > width / 2 + 0.5 * width].max()) if np.any(top > width) else 0.0
    return {"run": os.path.basename(os.path.abspath(run_dir)), "time_s": t, "angle_deg": angle,
            "height_m": float(h.max()), "runout_m": runout, "flank_bins": len(flank)}


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    j = sub.add_parser("janssen")
    j.add_argument("root")
    j.add_argument("--spoutdem", default=os.path.join(REPO, "build", "bin", "spoutdem"))
    j.add_argument("--manifest", default=os.path.join(REPO, "jobs", "janssen-slot.json"))
    j.add_argument("--counts", type=int, nargs="+", default=[770, 1540, 3080])
    j.add_argument("--rules", nargs="+", default=RULES, choices=RULES + [SOFT],
                   help=f"TC rules of the hard-sphere model, or {SOFT} (the soft-sphere model)")
    j.add_argument("--from", dest="t_from", type=float, default=0.4)
    j.add_argument("--to", dest="t_to", type=float, default=1e30)
    j.add_argument("--threads", type=int, default=1)
    j.add_argument("--out", help="also write the table (markdown) to this file")
    j.add_argument("--read-only", action="store_true", help="report the runs there, run nothing")
    r = sub.add_parser("repose")
    r.add_argument("runs", nargs="+")
    args = ap.parse_args(argv)
    if args.what == "repose":
        print("| run | t (s) | surface angle (deg) | heap height (cm) | runout (cm) | flank bins |")
        print("|---|---|---|---|---|---|")
        for run in args.runs:
            q = repose(run)
            print(f"| {q['run']} | {q['time_s']:.2f} | {q['angle_deg']:.1f} | {100 * q['height_m']:.2f} | "
                  f"{100 * q['runout_m']:.1f} | {q['flank_bins']} |")
        return 0
    results = []
    for rule in args.rules:
        for n in args.counts:
            job_id = f"janssen-{rule.replace('_', '-')}-{n}"
            if not args.read_only:
                run_job(args.spoutdem, args.root, args.manifest, job_id, n, rule, args.threads)
            run = RunFolder.of(args.root, job_id)
            if not os.path.exists(run.file("status.json")):
                continue
            if run.state() != "done":
                print(f"{job_id}: not done, left out", file=sys.stderr)
                continue
            results.append(read_slot(args.root, job_id, args.t_from, args.t_to))
    table = report(results)
    print(table)
    if args.out:
        with open(args.out, "w") as f:
            f.write(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
