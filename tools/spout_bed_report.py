#!/usr/bin/python3
"""Report on a spout-fluidized bed run: bed height, fountain height and bed
pressure drop over time, the mass balance, and with a spray the growth events' distribution and
the liquid balance from the catalogue.

usage: tools/spout_bed_report.py RUN_DIR [--from T_S] [--to T_S] [--plot FILE.png]

Definitions (stated so that numbers can be compared with other codes):
  annulus           particles with |x - x_spout| > 2 w_spout (away from the spout and fountain);
  bed height        the 95th percentile of the annulus particles' z (m);
  fountain top      the 99th percentile of z of the particles in the central column
                    |x - x_spout| < w_spout / 2 (m); fountain height = fountain top - bed height;
  pressure drop     from the catalogue where it has it (every psd sample): bed_pressure_drop_Pa
                    (mean pressure of the bottom cell layer minus the outlet pressure) less the gas
                    column's head rho_g g (L_z - h_z/2); else from the checkpoints: mean gas
                    pressure of the bottom cell row minus that of the top row, less the gas
                    hydrostatics rho_g g (z_top - z_bottom); either compared with the bed's
                    buoyant weight per area W/A = sum m_p g (1 - rho_g/rho_p) / (L_x L_y);
  growth near the   events whose particle centre lies within 3 cm of the centre of the spout
  spout mouth       mouth (x_spout, y_spout, 0), and within 3 cm of the nozzle.
Time averages are over snapshots/samples/checkpoints with T_S <= t <= --to (default 0.5 s to the
end). The +- after a mean is the spread (standard deviation) of the series; "standard error" is
that of the mean, sd sqrt(tau / n), with tau the series' integrated autocorrelation time in
samples, 1 + 2 sum rho(lag) summed up to the first negative rho (a slugging or spouting bed's
series are correlated over many snapshots, so sd / sqrt(n) would understate it).
Needs Debian's python3-h5py and python3-numpy (python3-matplotlib for --plot)."""
import argparse
import os
import re
import sqlite3
import sys

import numpy as np

from spoutdem_analysis import RunFolder, mean_standard_error


_WALL = re.compile(r"\bwall ([0-9.]+) (s|min|h)\b")
_SEGMENT = ("fresh start", "resuming from", "starting from")


def wall_over_processes(log_lines):
    """(total wall seconds, processes, simulated time of the first start) of a run from its log.txt:
    every process that ran it starts a segment with "fresh start", "resuming from" or "starting
    from", and its progress lines carry its own wall time since it started ("wall 5.2 s",
    "wall 6.4 min", "wall 2.79 h"); the total is the sum of each segment's last value (work redone
    after a resume counts again: it was spent).
    status.json's wall_s is the last process's only. The first start is at t = 0, or for a run
    started from another run's checkpoint at the "t = ... s" of its "starting from" line."""
    total, last, segments, t_first = 0.0, None, 0, None
    unit = {"s": 1.0, "min": 60.0, "h": 3600.0}
    for line in log_lines:
        if any(k in line for k in _SEGMENT):
            if t_first is None:
                m = re.search(r"\bt = ([0-9.eE+-]+) s\b", line)
                t_first = float(m.group(1)) if m and "starting from" in line else 0.0
            total += last or 0.0
            last, segments = 0.0, segments + 1
            continue
        m = _WALL.search(line)
        if m and last is not None:
            last = float(m.group(1)) * unit[m.group(2)]
    return total + (last or 0.0), segments, (t_first or 0.0)


def scene(m):
    """The vessel, spout and gas numbers of the manifest that the report uses."""
    v = m["vessel"]
    sp = v.get("spout", {})
    grid = m["gas"]["grid"]
    geo = {"lx": v["width_m"], "ly": v["depth_m"], "lz": v["height_m"], "ws": sp.get("width_m", 0.0),
           "rho_g": m["gas"]["density_kg_m3"], "rho_p": m["particles"]["density_kg_m3"],
           "nx": grid["nx"], "ny": grid["ny"], "nz": grid["nz"], "g": 9.81}
    geo.update(xc=sp.get("center_x_m", 0.5 * geo["lx"]), yc=0.5 * geo["ly"], dz=geo["lz"] / geo["nz"])
    return geo


def particle_rows(run, geo):
    """Per particle snapshot (each opened once): (t, bed height, fountain top, particles, all
    positions finite)."""
    xc, ws = geo["xc"], geo["ws"]

    def heights(h):
        x = h["position_m"][:]
        ann = x[np.abs(x[:, 0] - xc) > 2 * ws]
        col = x[np.abs(x[:, 0] - xc) < 0.5 * ws]
        bed = float(np.percentile(ann[:, 2], 95)) if len(ann) else float("nan")
        top = float(np.percentile(col[:, 2], 99)) if len(col) else float("nan")
        return bed, top, len(x), bool(np.isfinite(x).all())
    rows = [(r.time_s,) + r.value for r in run.read(run.particle_files(), heights)]
    return np.array(rows, dtype=float) if rows else np.zeros((0, 5))


def checkpoint_series(run, geo):
    """From the checkpoints (each opened once): [(t, dp, dp / (W/A))], [(t, mass, particles)],
    the newest W/A."""
    g, rho_g, nx, ny, nz = geo["g"], geo["rho_g"], geo["nx"], geo["ny"], geo["nz"]

    def dp_and_mass(h):
        mass = h["particles/mass_kg"][:]
        p = h["gas/p_Pa"][:].reshape(nz + 4, ny + 4, nx + 4)[2:-2, 2:-2, 2:-2]
        dp = p[0].mean() - p[-1].mean() - rho_g * g * (nz - 1) * geo["dz"]
        wpa = mass.sum() * g * (1 - rho_g / geo["rho_p"]) / (geo["lx"] * geo["ly"])
        return float(mass.sum()), len(mass), dp, wpa
    dps, masses, weight_per_area = [], [], None
    for r in run.read(run.checkpoint_files(), dp_and_mass):
        total, n, dp, weight_per_area = r.value
        masses.append((r.time_s, total, n))
        dps.append((r.time_s, dp, dp / weight_per_area))
    return np.array(dps), masses, weight_per_area


def catalogue_dp(cat, m, geo, weight_per_area):
    """[(t, dp, dp / (W/A))] from the catalogue's psd samples, less the gas column's head; [] for
    a catalogue older than the column."""
    try:
        series = cat.execute("SELECT time_s, bed_pressure_drop_Pa FROM psd_samples WHERE job_id=? "
                             "AND bed_pressure_drop_Pa IS NOT NULL ORDER BY sample_index",
                             (m["id"],)).fetchall()
    except sqlite3.OperationalError:  # a catalogue older than the column
        series = []
    head = geo["rho_g"] * geo["g"] * (geo["lz"] - 0.5 * geo["dz"])
    return [(t, p - head, (p - head) / weight_per_area) for t, p in series]


def print_heights(rows, a):
    sel = (rows[:, 0] >= a.t_from) & (rows[:, 0] <= a.t_to)
    if not sel.any():
        return
    bed, top = rows[sel, 1], rows[sel, 2]
    print(f"bed height (95th pct, annulus), t >= {a.t_from} s: {bed.mean()*100:.2f} +- {bed.std()*100:.2f} cm")
    print(f"fountain top (99th pct, spout column):    {top.mean()*100:.2f} +- {top.std()*100:.2f} cm "
          f"(max {top.max()*100:.2f} cm); fountain height above the bed {100*(top.mean()-bed.mean()):.2f} cm")
    se_bed, tau_bed = mean_standard_error(bed)
    se_top, tau_top = mean_standard_error(top)
    print(f"standard error of the means: bed height {se_bed*100:.2f} cm (tau {tau_bed:.1f} "
          f"snapshots), fountain top {se_top*100:.2f} cm (tau {tau_top:.1f}), {sel.sum()} snapshots")


def print_dp(dps, source, weight_per_area, a):
    if not len(dps):
        return
    s = (dps[:, 0] >= a.t_from) & (dps[:, 0] <= a.t_to)
    if s.any():
        print(f"bed pressure drop, {a.t_from} <= t <= {a.t_to} s: {dps[s,1].mean():.1f} +- "
              f"{dps[s,1].std():.1f} Pa = {dps[s,2].mean():.3f} W/A (W/A = {weight_per_area:.1f} Pa), "
              f"{s.sum()} values from the {source}")
    if source == "checkpoints":
        for t, dp, r in dps:
            print(f"  t = {t:6.3f} s  dp = {dp:8.1f} Pa  dp/(W/A) = {r:.3f}")


def print_status(run):
    st = run.status
    c = st.get("counters", {})
    print(f"overlaps detected {c.get('overlaps_detected')}, event-cap hits {c.get('event_cap_hits')}, "
          f"pair collisions {c.get('pair_collisions')}, state {st.get('state')}, t = {st.get('time_s')} s; "
          f"wall of the last process {st.get('wall_s', 0)/60:.1f} min")
    log = run.log_lines()
    if log is not None:
        wall, procs, t_first = wall_over_processes(log)
        span = (st.get("time_s") or 0.0) - t_first
        print(f"wall over all processes that ran it (log.txt): {wall/3600:.2f} h in {procs} "
              f"process(es) for t = {t_first:g}-{st.get('time_s')} s, "
              f"{wall/60/max(span, 1e-12):.1f} min per simulated second")
    tm = st.get("timing_s", {})
    tot = sum(tm.values()) or 1.0
    print("time shares: " + ", ".join(f"{k} {100*v/tot:.1f} %" for k, v in tm.items()))


def print_spray(cat, m, geo):
    """The growth events and the liquid balance from the catalogue; returns the mass merged."""
    job = m["id"]
    xc, yc = geo["xc"], geo["yc"]
    n = cat.execute("SELECT count(*), count(distinct particle_id), coalesce(sum(droplet_mass_kg),0) "
                    "FROM growth_events WHERE job_id=?", (job,)).fetchone()
    noz = m["spray"]["nozzles"][0]["position_m"]
    near = cat.execute(
        "SELECT avg((x_m-?)*(x_m-?)+(y_m-?)*(y_m-?)+z_m*z_m < 0.03*0.03), "
        "avg((x_m-?)*(x_m-?)+(y_m-?)*(y_m-?)+(z_m-?)*(z_m-?) < 0.03*0.03), avg(z_m) "
        "FROM growth_events WHERE job_id=?",
        (xc, xc, yc, yc, noz[0], noz[0], noz[1], noz[1], noz[2], noz[2], job)).fetchone()
    print(f"growth events {n[0]} on {n[1]} particles, {n[2]:.4g} kg merged; within 3 cm of the spout "
          f"mouth {100*(near[0] or 0):.1f} %, of the nozzle {100*(near[1] or 0):.1f} %; mean height "
          f"{100*(near[2] or 0):.2f} cm")
    hist = cat.execute("SELECT CAST(z_m/0.02 AS INTEGER), count(*) FROM growth_events WHERE job_id=? "
                       "GROUP BY 1 ORDER BY 1", (job,)).fetchall()
    print("  events by height: " + ", ".join(f"{2*k}-{2*k+2} cm: {c}" for k, c in hist[:12]))
    lb = cat.execute("SELECT time_s, droplets_injected, droplets_merged, droplets_airborne, "
                     "droplets_lost_outlet, droplets_lost_wall FROM liquid_balance WHERE job_id=? "
                     "ORDER BY sample_index DESC LIMIT 1", (job,)).fetchone()
    if lb:
        closes = lb[1] == lb[2] + lb[3] + lb[4] + lb[5]
        print(f"liquid balance at t = {lb[0]:.3f} s: injected {lb[1]} = merged {lb[2]} + airborne {lb[3]} "
              f"+ outlet {lb[4]} + wall {lb[5]}: {'closes' if closes else 'DOES NOT CLOSE'}")
    return n[2]


def plot(path, m, rows, dps, source):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(rows[:, 0], 100 * rows[:, 1], label="bed height")
    ax[0].plot(rows[:, 0], 100 * rows[:, 2], label="fountain top")
    ax[0].set_ylabel("height (cm)")
    ax[0].legend()
    if len(dps):
        ax[1].plot(dps[:, 0], dps[:, 2], "-" if source != "checkpoints" else "o-")
    ax[1].axhline(1.0, color="k", lw=0.5)
    ax[1].set_ylabel("dp / (W/A)")
    ax[0].set_title(f"{m['id']}: background {m['gas'].get('background_velocity_m_s', 0)} m/s, "
                    f"spout {m['gas'].get('spout_velocity_m_s', 0)} m/s")
    ax[1].set_xlabel("t (s)")
    fig.savefig(path, dpi=120)
    print(f"plot: {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--from", dest="t_from", type=float, default=0.5)
    ap.add_argument("--to", dest="t_to", type=float, default=float("inf"))
    ap.add_argument("--plot")
    a = ap.parse_args()
    run = RunFolder(a.run_dir.rstrip("/"))
    m = run.manifest
    geo = scene(m)
    rows = particle_rows(run, geo)
    dps, masses, weight_per_area = checkpoint_series(run, geo)
    cat = run.catalogue()
    source = "checkpoints"
    if cat is not None and weight_per_area:
        series = catalogue_dp(cat, m, geo, weight_per_area)
        if series:
            dps, source = np.array(series), "catalogue psd samples"

    # the run as ROOT_NAME/runs/ID, not the machine's path to it (the text goes into docs/)
    shown = os.path.join(*os.path.normpath(run.path).split(os.sep)[-3:])
    print(f"run {shown}: {m['id']}, {masses[-1][2] if masses else 0} particles, "
          f"{len(rows)} snapshots, {len(masses)} checkpoints, t_end {rows[-1, 0] if len(rows) else 0:.3f} s")
    print_heights(rows, a)
    print_dp(dps, source, weight_per_area, a)
    print(f"all particle positions finite in every snapshot: {bool(rows[:, 4].all()) if len(rows) else 'n/a'}")
    print_status(run)
    merged_kg = print_spray(cat, m, geo) if "spray" in m and cat is not None else 0.0
    if len(masses) >= 2:
        d = masses[-1][1] - masses[0][1]
        print(f"particle mass: {masses[0][1]:.9g} kg at t = {masses[0][0]:.3f} s -> {masses[-1][1]:.9g} kg "
              f"at t = {masses[-1][0]:.3f} s; change {d:.4g} kg (merged liquid in the catalogue {merged_kg:.4g} kg)")
    if cat is not None:
        cat.close()
    if a.plot:
        plot(a.plot, m, rows, dps, source)
    return 0


if __name__ == "__main__":
    sys.exit(main())
