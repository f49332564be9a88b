#!/usr/bin/python3
"""Time-averaged particle speed profiles of a run of jobs/yue2020.json against the measurements
of Yue et al., Ind. Eng. Chem. Res. 59 (2020) 13810 (docs/validation/yue2020/).

From the particle snapshots (runs/<job>/snapshots/particles_*.h5) at t >= --from, for each height
H (a fraction of the static bed height H0 above the floor) and each x station (mm from the spout
axis; the stations of the data files): the particles whose centre lies within --band-mm/2 of H
and within the station's bin (from the midpoint to the previous station to the midpoint to the
next; the outer bins end at the walls), optionally only those within --front-mm of the front wall
(y = 0, where the PIV camera looks). Per bin the mean of |v_p| over every particle sample of every
snapshot (time- and bin-averaged), its standard deviation and the sample count. |v_p| is the
speed in 3D; with --in-plane it is sqrt(v_x^2 + v_z^2), the components a camera looking through
the front wall sees (--front-mm 2.5 --in-plane: the wall layer of beads as the PIV sees it).

Per height with measurements, a table row for the simulation and for the measurement:
  - axis speed: the profile interpolated linearly at x = 0;
  - peak and spout width at half the peak: the x where the profile falls below half its peak on
    either side of the peak (linear interpolation between stations), right minus left;
  - mean annulus speed: the mean of the profile over the stations with |x| >= --annulus-mm.
The axis speed and the annulus mean are linear in the bin means, L = sum_b c_b m_b (c_b: the
interpolation weights at x = 0, or 1/count over the annulus bins), so their standard errors come
from the linearised ratio estimator: per snapshot k, r_k = sum_b c_b (S_bk - m_b N_bk) / Nbar_b
(S_bk, N_bk: that snapshot's speed sum and sample count in bin b, m_b the time-averaged bin mean,
Nbar_b the mean count), and the standard error of the mean of r_k from its integrated
autocorrelation time (spoutdem_analysis.mean_standard_error, tools/spout_bed_report.py's too):
the bed's own fluctuation, to weigh a difference from the measurement against. The same metrics of each snapshot's own
profile are written as a time series.
Outputs in --out (default docs/validation/yue2020): yue2020_<closure>.csv (every 0.05 H0 from 0.05
to 1.0 H0 at the x stations of the first data file: H/H0, x_mm, speed mean, sd, samples), one PNG
per measured height (simulation ± sd over the measurement), yue2020_<closure>_series.csv (per
snapshot and plotted height: t, H/H0, axis speed, peak, width, annulus mean), report_<closure>.md
(the table, the settings, how many snapshots). The closure label defaults to the manifest's
gas.drag_model.

usage: tools/yue2020_profiles.py ROOT [--job yue2020] [--from 0.6] [--to T] [--heights 0.15 ...]
                                  [--band-mm 5] [--front-mm 0 (all depth)] [--in-plane]
                                  [--annulus-mm 40]
                                  [--h0 0.2] [--data DIR] [--out DIR] [--label NAME]
"""
import argparse
import csv
import glob
import os
import sys

import numpy as np

from spoutdem_analysis import RunFolder, datasets, mean_standard_error

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_data(folder):
    """{H/H0: (x_mm array, speed array)} of the measurement files particle_speed_HNNN.csv."""
    out = {}
    for f in sorted(glob.glob(os.path.join(folder, "particle_speed_H*.csv"))):
        tag = os.path.basename(f)[len("particle_speed_H"):-len(".csv")]
        h = int(tag) / 100.0
        x, v = [], []
        with open(f) as fh:
            for row in csv.DictReader(fh):
                x.append(float(row["x_mm"]))
                v.append(float(row["particle_speed_m_s"]))
        order = np.argsort(x)
        out[h] = (np.asarray(x)[order], np.asarray(v)[order])
    return out


def bin_edges(stations, half_width_mm):
    """Edges of the station bins: midpoints between stations, the walls at the ends."""
    s = np.asarray(stations, dtype=float)
    mid = 0.5 * (s[1:] + s[:-1])
    return np.concatenate(([-half_width_mm], mid, [half_width_mm]))


class Accumulator:
    """Sums of |v|, |v|² and counts per (height, bin)."""

    def __init__(self, heights, edges):
        self.heights = heights
        self.edges = edges  # per height
        self.s1 = [np.zeros(len(e) - 1) for e in edges]
        self.s2 = [np.zeros(len(e) - 1) for e in edges]
        self.n = [np.zeros(len(e) - 1, dtype=np.int64) for e in edges]

    def add(self, x_mm, z_m, speed, h0, band_m):
        for k, h in enumerate(self.heights):
            sel = np.abs(z_m - h * h0) <= 0.5 * band_m
            if not sel.any():
                continue
            b = np.searchsorted(self.edges[k], x_mm[sel], side="right") - 1
            ok = (b >= 0) & (b < len(self.edges[k]) - 1)
            b, v = b[ok], speed[sel][ok]
            np.add.at(self.s1[k], b, v)
            np.add.at(self.s2[k], b, v * v)
            np.add.at(self.n[k], b, 1)

    def profile(self, k):
        n = self.n[k]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(n > 0, self.s1[k] / np.maximum(n, 1), np.nan)
            var = np.where(n > 1, (self.s2[k] - n * mean * mean) / np.maximum(n - 1, 1), np.nan)
        return mean, np.sqrt(np.maximum(var, 0.0)), n


def metrics(x, v, annulus_mm):
    """Axis speed, peak, width at half the peak (mm), mean annulus speed of a profile."""
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    good = np.isfinite(v)
    x, v = x[good], v[good]
    if len(x) == 0:
        nan = float("nan")
        return {"axis": nan, "peak": nan, "width_mm": nan, "annulus": nan}
    axis = float(np.interp(0.0, x, v))
    i = int(np.argmax(v))
    peak = float(v[i])
    half = 0.5 * peak
    left = x[0]
    for j in range(i, 0, -1):
        if v[j - 1] < half:
            left = x[j - 1] + (half - v[j - 1]) / (v[j] - v[j - 1]) * (x[j] - x[j - 1])
            break
    right = x[-1]
    for j in range(i, len(x) - 1):
        if v[j + 1] < half:
            right = x[j] + (v[j] - half) / (v[j] - v[j + 1]) * (x[j + 1] - x[j])
            break
    ann = np.abs(x) >= annulus_mm
    annulus = float(v[ann].mean()) if ann.any() else float("nan")
    return {"axis": axis, "peak": peak, "width_mm": float(right - left), "annulus": annulus}


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root")
    ap.add_argument("--job", default="yue2020")
    ap.add_argument("--from", dest="t_from", type=float, default=0.6)
    ap.add_argument("--to", dest="t_to", type=float, default=None)
    ap.add_argument("--heights", type=float, nargs="*", default=None,
                    help="H/H0 of the plots and the table (default: those of the data files)")
    ap.add_argument("--band-mm", type=float, default=5.0)
    ap.add_argument("--front-mm", type=float, default=0.0,
                    help="only particles within this distance of the front wall y = 0 (0: all)")
    ap.add_argument("--in-plane", action="store_true",
                    help="speed from v_x and v_z only (what a camera at the front wall sees)")
    ap.add_argument("--annulus-mm", type=float, default=40.0)
    ap.add_argument("--h0", type=float, default=0.2, help="static bed height H0 (m)")
    ap.add_argument("--data", default=os.path.join(REPO, "docs", "validation", "yue2020", "data"))
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "validation", "yue2020"))
    ap.add_argument("--label", default=None)
    return ap.parse_args(argv)


def station_sets(a, data):
    """{("plot" | "csv", H/H0): x stations}: the plot/table heights use their data file's
    stations (the first file's where none), the CSV's every 0.05 H0 the first file's."""
    measured = sorted(data)
    heights = a.heights if a.heights else measured
    first = data[measured[0]][0]
    sets = {}
    for h in heights:
        sets[("plot", h)] = data[h][0] if h in data else first
    for h in [round(0.05 * k, 2) for k in range(1, 21)]:
        sets[("csv", h)] = first
    return sets


def accumulate(run, a, sets, axis_m, half_mm):
    """One pass over the snapshots of the window (each file opened once): the time-averaged bins
    of every height, and per plotted height each snapshot's metrics and bin sums and counts."""
    keys = list(sets)
    acc = Accumulator([k[1] for k in keys], [bin_edges(sets[k], half_mm) for k in keys])
    plot_keys = [k for k in keys if k[0] == "plot"]
    series = {k[1]: [] for k in plot_keys}  # per plotted height: (t, metrics of that snapshot)
    per_snap = {k[1]: ([], []) for k in plot_keys}  # per plotted height: bin sums, bin counts
    times = []

    def in_window(t, path):
        return t >= a.t_from - 1e-12 and (a.t_to is None or t <= a.t_to + 1e-12)
    for rec in run.read(run.particle_files(), datasets("position_m", "velocity_m_s"), in_window):
        t, x, v = rec.time_s, rec.value["position_m"], rec.value["velocity_m_s"]
        times.append(t)
        if a.front_mm > 0.0:
            keep = x[:, 1] <= 1e-3 * a.front_mm
            x, v = x[keep], v[keep]
        speed = np.hypot(v[:, 0], v[:, 2]) if a.in_plane else np.linalg.norm(v, axis=1)
        args = (1e3 * (x[:, 0] - axis_m), x[:, 2], speed, a.h0,
                1e-3 * a.band_mm)
        acc.add(*args)
        one = Accumulator([k[1] for k in plot_keys], [bin_edges(sets[k], half_mm) for k in plot_keys])
        one.add(*args)
        for j, key in enumerate(plot_keys):
            series[key[1]].append((t, metrics(sets[key], one.profile(j)[0], a.annulus_mm)))
            per_snap[key[1]][0].append(one.s1[j].copy())
            per_snap[key[1]][1].append(one.n[j].copy())
    return acc, series, per_snap, times


def write_csvs(a, label, sets, acc, series):
    os.makedirs(a.out, exist_ok=True)
    csv_path = os.path.join(a.out, f"yue2020_{label}.csv")
    with open(csv_path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["H_over_H0", "x_mm", "speed_mean_m_s", "speed_sd_m_s", "samples"])
        for k, key in enumerate(sets):
            if key[0] != "csv":
                continue
            mean, sd, n = acc.profile(k)
            for xs, m_, s_, n_ in zip(sets[key], mean, sd, n):
                w.writerow([f"{key[1]:.2f}", f"{xs:.3f}", f"{m_:.6g}", f"{s_:.6g}", int(n_)])

    names = ["axis", "peak", "width_mm", "annulus"]
    series_path = os.path.join(a.out, f"yue2020_{label}_series.csv")
    with open(series_path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "H_over_H0", "axis_speed_m_s", "peak_speed_m_s", "width_mm",
                    "annulus_speed_m_s"])
        for h, ser in series.items():
            for t, m_ in ser:
                w.writerow([f"{t:.6g}", f"{h:.2f}"] + [f"{m_[n]:.6g}" for n in names])
    return csv_path, series_path


def standard_errors(snap_sums, xs, mean, annulus_mm):
    """Standard errors of the axis speed and the annulus mean of the time-averaged profile `mean`
    at stations xs (the header's linearised ratio estimator), from one height's per-snapshot bin
    sums and counts."""
    S, N = np.array(snap_sums[0]), np.array(snap_sums[1], dtype=float)
    xs = np.asarray(xs, dtype=float)
    good = np.isfinite(mean)
    out = {}
    c = np.zeros(len(xs))  # axis: np.interp's weights over the finite bins
    gx = xs[good]
    idx = np.flatnonzero(good)
    if len(gx) >= 1:
        if 0.0 <= gx[0] or len(gx) == 1:
            c[idx[0]] = 1.0
        elif 0.0 >= gx[-1]:
            c[idx[-1]] = 1.0
        else:
            j = int(np.searchsorted(gx, 0.0, side="right"))
            w = (0.0 - gx[j - 1]) / (gx[j] - gx[j - 1])
            c[idx[j - 1]] += 1.0 - w
            c[idx[j]] += w
    out["axis"] = c
    ann = good & (np.abs(xs) >= annulus_mm)
    out["annulus"] = np.where(ann, 1.0 / max(int(ann.sum()), 1), 0.0)
    nbar = N.mean(axis=0)
    m_ = np.where(good, mean, 0.0)
    res = {}
    for name, coef in out.items():
        use = coef != 0.0
        r = ((S[:, use] - m_[use] * N[:, use]) / nbar[use]) @ coef[use]
        res[name] = mean_standard_error(r)[0] if use.any() else float("nan")
    return res


def plot_heights(a, label, data, sets, acc, per_snap, times):
    """One PNG per plotted height; returns the table rows (H/H0, simulated metrics, measured
    metrics or None, samples, standard errors)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    for k, key in enumerate(sets):
        if key[0] != "plot":
            continue
        h = key[1]
        mean, sd, n = acc.profile(k)
        xs = sets[key]
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        ax.fill_between(xs, mean - sd, mean + sd, color="C0", alpha=0.2, lw=0)
        ax.plot(xs, mean, "C0-", label=f"spoutdem ({label}), mean ± sd")
        if h in data:
            ax.plot(data[h][0], data[h][1], "ko", ms=3, label="Yue et al. 2020 (PIV)")
        ax.set_xlabel("x from the spout axis (mm)")
        ax.set_ylabel("|v_p| (m/s)")
        ax.set_title(f"H = {h:.2f} H0 = {1e3 * h * a.h0:.0f} mm; t = {times[0]:.2f}–"
                     f"{times[-1]:.2f} s, {len(times)} snapshots")
        ax.legend(fontsize=8)
        fig.tight_layout()
        png = os.path.join(a.out, f"yue2020_{label}_H{int(round(100 * h)):03d}.png")
        fig.savefig(png, dpi=120)
        plt.close(fig)
        sim = metrics(xs, mean, a.annulus_mm)
        exp = metrics(data[h][0], data[h][1], a.annulus_mm) if h in data else None
        rows.append((h, sim, exp, int(n.sum()), standard_errors(per_snap[h], xs, mean, a.annulus_mm)))
    return rows


def report(a, argv, run, label, times, rows):
    # an absolute path in the command line is shown by its last part (no path of the machine in docs/)
    shown_args = " ".join(os.path.basename(os.path.normpath(x)) if os.path.isabs(x) else x for x in argv)
    md = ["<!-- generated by tools/yue2020_profiles.py from the run's snapshots and data/; do not edit -->",
          f"# Yue et al. (2020) spouted bed: spoutdem with {label}", "",
          f"Run `{os.path.join(*os.path.normpath(run.path).split(os.sep)[-3:])}`; "
          f"{len(times)} particle snapshots, t = {times[0]:.3f}–{times[-1]:.3f} "
          f"s; band ±{0.5 * a.band_mm:g} mm around each height; "
          + (f"particles within {a.front_mm:g} mm of the front wall" if a.front_mm > 0 else
             "particles over the full depth")
          + ("; in-plane speed sqrt(v_x² + v_z²)" if a.in_plane else "; speed |v_p| in 3D")
          + f"; annulus: |x| ≥ {a.annulus_mm:g} mm; H0 = {a.h0:g} m. Produced by "
          f"`tools/yue2020_profiles.py {shown_args}`.", "",
          f"Simulated: the metrics of the time-averaged profile over {len(times)} snapshots; axis "
          "speed and annulus mean ± their standard errors (the tool's header: the linearised ratio "
          "estimator with the integrated autocorrelation time), the bed's own fluctuation to weigh "
          "a difference from the measurement against.",
          "",
          "| H/H0 | | axis speed (m/s) | peak (m/s) | width at half peak (mm) | annulus mean (m/s) "
          "| samples |", "|---|---|---|---|---|---|---|"]
    for h, sim, exp, n, se in rows:
        md.append(f"| {h:.2f} | simulated | {sim['axis']:.3f} ± {se['axis']:.3f} | "
                  f"{sim['peak']:.3f} | {sim['width_mm']:.1f} | "
                  f"{sim['annulus']:.4f} ± {se['annulus']:.4f} | {n} |")
        if exp:
            md.append(f"| | measured | {exp['axis']:.3f} | {exp['peak']:.3f} | "
                      f"{exp['width_mm']:.1f} | {exp['annulus']:.4f} | |")
    return md


def main(argv):
    a = parse(argv)
    run = RunFolder.of(a.root, a.job)
    try:
        manifest = run.manifest
    except OSError as e:
        sys.exit(f"yue2020_profiles: {os.path.join(a.root, 'runs', a.job)}: no run folder with a manifest "
                 f"({e.strerror})")
    label = a.label or manifest.get("gas", {}).get("drag_model", "koch_hill")
    width_m = manifest["vessel"]["width_m"]
    axis_m = manifest["vessel"].get("spout", {}).get("center_x_m", 0.5 * width_m)
    data = read_data(a.data)
    if not data:
        sys.exit(f"yue2020_profiles: no particle_speed_H*.csv in {a.data}")
    sets = station_sets(a, data)
    acc, series, per_snap, times = accumulate(run, a, sets, axis_m, 500.0 * width_m)
    if not times:
        sys.exit(f"yue2020_profiles: no particle snapshot at t >= {a.t_from} s in "
                 f"{os.path.join(a.root, 'runs', a.job)}/snapshots")
    csv_path, series_path = write_csvs(a, label, sets, acc, series)
    rows = plot_heights(a, label, data, sets, acc, per_snap, times)
    md = report(a, argv, run, label, times, rows)
    md_path = os.path.join(a.out, f"report_{label}.md")
    with open(md_path, "w") as fh:
        fh.write("\n".join(md) + "\n")
    print("\n".join(md))
    print(f"wrote {csv_path}, {series_path}, {md_path} and {len(rows)} plots")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
