#!/usr/bin/python3
"""Regime classifier of a spout-fluidized bed run (issue 31, item 5): from the bed-pressure trace
and the particle snapshots of a run folder, name the regime -- fixed_bed, spouting,
spout_fluidization, jet_in_fluidized_bed, bubbling, slugging, or not_enough_data -- with the
evidence that decided it.

usage: tools/regime.py RUN_DIR [--from T_S] [--to T_S] [--json OUT] [--plot PNG]
                       [--static-height-m H]

RUN_DIR is ROOT/runs/<job id>/ (README "Run folder"); the catalogue is ROOT/catalog.sqlite. The
result goes to RUN_DIR/regime.json (or --json OUT), strict JSON: {"regime", "evidence", "rules",
"window_s", "decision", "notes", "sources", "profiles", "run", "job_id"}; "evidence" holds the
measured numbers (units in the key names; true/false for flags; null where undefined), "rules"
the thresholds below, "window_s" [from, to], "decision" the branches of the rule tree taken,
"sources" where the trace, the weight and the static height came from and every trace's cadence,
"profiles" the column's and the annulus' solids fraction per band. Exit 0 whatever the regime (2
for a run folder it cannot read).

Classes, after the regime map of this very pseudo-2D bed (0.154 x 0.014 m, 2.5 mm glass) by
Link, Buist, Deen & Kuipers, Chem. Eng. Sci. 60 (2005) 3425, which names the regimes from the
bed pressure drop's spectrum and from what the bed looks like; the pressure-fluctuation
diagnostics follow Johnsson et al., Int. J. Multiphase Flow 26 (2000) 663 and van Ommen et al.,
Int. J. Multiphase Flow 37 (2011) 403; spouted beds Mathur & Epstein, "Spouted Beds" (1974);
slugs Stewart & Davidson, Powder Technol. 1 (1967) 61 and Kunii & Levenspiel, "Fluidization
Engineering" (1991):
  fixed_bed             no spout through the bed, the annulus neither agitated nor aerated (a
                        jet cavity over the slot included: the internal spout of a bed below
                        minimum spouting); Delta p below the buoyant weight per area W/A and
                        the bed height near the static one (evidence only);
  spouting              a persistent dilute channel over the slot through the whole bed with
                        particles rising in it, around a fixed annulus (a packed bed that slides
                        down slowly; in a narrow bed it stands above the static height by the
                        beads the spout displaced); Delta p steady and below W/A (a spouted bed's
                        annulus is partly carried by the walls and floor; Mathur & Epstein give
                        0.6-0.8 W/A for the spouting pressure drop; evidence);
  spout_fluidization    the same spout channel, the annulus fluidized (agitated or aerated by
                        the background gas); Delta p near W/A with small fluctuation (evidence);
  jet_in_fluidized_bed  a dilute jet over the slot that does not reach the bed surface, in a
                        fluidized bed around it (bubbles break through above the jet);
  bubbling              no channel over the slot, the bed fluidized: bubbles that do not span
                        the bed's width, a broad-band Delta p near W/A;
  slugging              voids that span the whole width of the bed (or lift it off the floor
                        as a plug) in a good share of the snapshots, with a large Delta p
                        fluctuation at a low dominant frequency (1-2 Hz in wide beds; about
                        7 Hz, period 0.14-0.16 s, in this narrow bed: docs/study/README.md);
  not_enough_data       the window is too short, or has too few pressure samples or snapshots.

Evidence (definitions; averages over the window --from <= t <= --to):
  window                default from the end of the gas ramp (gas.start_time_s +
                        gas.ramp_time_s) plus settle_after_ramp_s, to the last sample; the
                        window_s reported is the part of it the snapshots and samples cover;
  W/A                   sum m_p g (1 - rho_g / rho_p) / (L_x L_y): the masses from the
                        catalogue's psd_samples.total_mass_kg (per sample), else the newest
                        checkpoint's particles/mass_kg, else rho_p pi d^3 / 6 of a snapshot's
                        diameters; rho_g the manifest's constant density, or for an ideal gas
                        p_out M / (R T);
  Delta p               bed_pressure_drop_Pa (mean pressure of the bottom cell layer minus the
                        outlet pressure) less the gas column's head rho_g g (L_z - h_z / 2), as
                        in tools/spout_bed_report.py. Sources, the one with the most samples in
                        the window used (the catalogue on a tie): the catalogue's psd_samples
                        (every output.psd_sample_interval_s), the gas snapshots gas_<k>.h5
                        (the same quantity: pressure_Pa[0] mean minus the outlet_pressure_Pa
                        attribute, every output.snapshot_interval_s), the checkpoints (the same
                        from gas/p_Pa without its 2 ghost layers; only the last keep_checkpoints
                        are kept, so rarely a trace); status.json holds only the last step's
                        value and is never a trace. The evidence names the source, its interval
                        dt, the Nyquist frequency 1 / (2 dt) and the resolution 1 / T, and
                        whether the Nyquist frequency reaches slug_max_frequency_Hz (a note
                        says what a coarser trace cannot show);
  Delta p statistics    mean / (W/A), standard deviation over the mean and over W/A, the 5th and
                        95th percentiles / (W/A);
  spectrum              the trace (resampled onto a uniform grid at its median interval if
                        uneven) detrended linearly, Hann-windowed, periodogram by numpy's rfft,
                        normalised so that the bins above zero frequency sum to the detrended
                        variance; dominant frequency = the bin of most power above zero;
                        peak share = the power of that bin and its two neighbours over all;
                        peak amplitude = sqrt(2 x that power) / (W/A) (a sine's amplitude);
                        "resolved" when at least 2 periods fit in the window and the frequency
                        is below 0.8 x Nyquist; cycles = half the number of the trace's passages
                        between below -0.5 sd and above +0.5 sd about its mean (a hysteresis
                        noise does not cross; a single eruption of the bed is one cycle);
  bed height            per snapshot the 95th percentile of the annulus particles' z, annulus =
                        |x - x_spout| > 2 w_spout (tools/spout_bed_report.py); the whole bed
                        without a spout slot;
  static height         --static-height-m (source "option"); else the first snapshot before the
                        window in which the particles are at rest (95th percentile of the speed
                        below settled_speed_m_s): its bed height / 0.95 ("first settled
                        snapshot"); else the particles' volume in the first snapshot over
                        packing_fraction x L_x L_y ("packing estimate", also always reported);
  expansion ratio       mean bed height / (0.95 x static height) (the 95th percentile of a
                        uniform bed of height H is 0.95 H, so a bed at rest gives 1);
  dense bed             per snapshot, bands gap_band_diameters mean diameters high over the whole
                        cross-section L_x L_y; the dense bed runs from the floor (for a lifted
                        bed, from its lowest band) up to the first band whose solids fraction is
                        below gap_solids_ratio x the static one; its height, and the share of
                        the particles above it (a fountain, a lifted bed: the 95th percentile
                        "bed height" then lies in the cloud over the bed, as in the study's
                        runs); the channel and the annulus' body are measured up to the dense
                        bed's height (the bed height where no band is dense);
  channel over the slot per snapshot, channel_bands equal bands from the floor to the dense bed;
                        in each the solids fraction (particle volume with the centre in it over
                        its volume) of the column |x - x_spout| < w_spout / 2 (the whole depth)
                        and of the annulus; a band is dilute when the column's is below
                        dilute_ratio x the annulus'; penetration = the height of the dilute bands
                        contiguous from the floor over the dense bed's height; a snapshot has a spout
                        channel when penetration >= spanning_penetration, a jet when
                        jet_penetration <= penetration < spanning_penetration; "persistent" =
                        in at least persistent_share of the snapshots;
  column velocity       mean vertical velocity of the column's particles below the dense bed
                        (rising: >= rising_vz_m_s);
  annulus velocity      mean and standard deviation of the vertical velocity of the annulus'
                        particles below annulus_body_fraction x the dense bed (the body of the
                        annulus, not the surface the fountain rains on), pooled over the
                        snapshots: the mean is downward in a spouted bed, the spread small in a
                        packed (moving) annulus and large in a fluidized one;
  annulus dilation      the solids fraction of the same body of the annulus (its particles' volume
                        over the annulus' width x L_y x annulus_body_fraction x the dense bed),
                        averaged over the snapshots, over the static solids fraction (particle
                        volume / (L_x L_y H_static)): 1 for a packed annulus, lower when gas
                        aerates it or bubbles pass;
  full-width voids      in the same bands, from the floor to the 99th percentile of z, a void
                        spans the width when a band's solids fraction is below
                        gap_solids_ratio x the static one (particle volume / (L_x L_y H_static))
                        with at least gap_mass_above_share of the particles above it and a band
                        at plug_solids_ratio x the static fraction or more above it (a slug under
                        dense material, or a lifted plug; a bed dilute throughout has none);
                        "floor void" when it is the bottom band (the bed lifted off the floor);
                        the lowest particles' height = the 1st percentile of z.

Rule tree (thresholds in RULES, all reported in "rules"; every leaf is reached by a test in
tests/tools/test_regime.py):
  1. window shorter than min_window_s, or fewer than min_dp_samples pressure samples, or fewer
     than min_snapshots snapshots in it                                   -> not_enough_data
  2. Delta p sd / mean >= slug_dp_sd_over_mean (a large fluctuation):
     2a. fewer than slug_min_cycles cycles in the window: a transient (a single eruption of the
         bed, as after the start-up, or a drift) that cannot be told from slugging
                                                                          -> not_enough_data
     2b. full-width voids in >= slug_void_share of the snapshots, or >= slug_lifted_share of
         the solids above the dense bed (the bed lifted: plugs and shells thrown up across the
         width), and the dominant frequency <= slug_max_frequency_Hz      -> slugging
     (else on to 3)
  3. fluidized := annulus vertical velocity sd >= fluidized_vz_sd_m_s or annulus dilation <=
     fluidized_dilation (the expansion ratio is reported, not used: in a narrow bed the mass a
     channel displaces and the fountain's deposits raise the annulus without fluidizing it)
     spout    := spout channel in >= persistent_share of the snapshots and column velocity >=
                 rising_vz_m_s
     jet      := not spout, and a jet or a spout channel in >= persistent_share of the snapshots
  4. spout and fluidized                                                  -> spout_fluidization
  5. spout and not fluidized                                              -> spouting
  6. jet and fluidized                                                    -> jet_in_fluidized_bed
  7. fluidized (no channel)                                               -> bubbling
  8. not fluidized, no spout (a jet cavity in a fixed bed included: the internal spout of a
     bed below minimum spouting, Mathur & Epstein)                        -> fixed_bed
The thresholds are this tool's choices, not numbers from the papers (whose tables we could not
obtain): 0.3 s holds two periods of the 0.15 s oscillation of the narrow bed; a fluidized
annulus' particles move at 0.1-0.3 m/s against mm/s to cm/s in a moving packed bed, so 0.05 m/s
separates them; an annulus at 90 % of the static solids fraction or less is aerated beyond
what a packed bed dilates (a bed at minimum fluidization of Geldart D beads is within a few per
cent of its packing; bubbles take it further); a column at half the annulus' solids fraction is
a channel, not a fluctuation; a band at 30 % of the static solids fraction across the whole width
is a void at least about 2/3 of the width wide in an emulsion near the static packing; a quarter
of the solids above the dense bed is far more than a spouted bed's fountain holds (1-4 % in the
small runs of docs/regime.md) and what a bed at the study's width and flows throws up (38 %).
docs/regime.md gives the reasons at length and what the tool names for real runs.
Needs Debian's python3-h5py and python3-numpy (python3-matplotlib for --plot)."""
import argparse
import json
import math
import os
import sqlite3
import sys

import numpy as np

from spoutdem_analysis import RunError, RunFolder, datasets

REGIMES = ("fixed_bed", "spouting", "spout_fluidization", "jet_in_fluidized_bed", "bubbling",
           "slugging", "not_enough_data")

RULES = {
    "min_window_s": 0.3,
    "min_dp_samples": 16,
    "min_snapshots": 6,
    "settle_after_ramp_s": 0.1,
    "annulus_offset_spout_widths": 2.0,
    "annulus_body_fraction": 0.8,
    "channel_bands": 5,
    "dilute_ratio": 0.5,
    "spanning_penetration": 0.8,
    "jet_penetration": 0.2,
    "persistent_share": 0.5,
    "rising_vz_m_s": 0.1,
    "fluidized_vz_sd_m_s": 0.05,
    "fluidized_dilation": 0.90,
    "gap_band_diameters": 4.0,
    "gap_solids_ratio": 0.3,
    "gap_mass_above_share": 0.2,
    "plug_solids_ratio": 0.5,
    "slug_void_share": 0.2,
    "slug_lifted_share": 0.25,
    "slug_dp_sd_over_mean": 0.10,
    "slug_max_frequency_Hz": 10.0,
    "slug_min_cycles": 2.0,
    "packing_fraction": 0.60,
    "settled_speed_m_s": 0.02,
}

G = 9.81
R_GAS = 8.314462618


# ---------------------------------------------------------------------------------------------
# Reading the run folder (spoutdem_analysis: each HDF5 file opened once).

def read_manifest(run):
    try:
        return run.manifest
    except (OSError, ValueError) as e:
        raise RunError(f"{run.file('manifest.json')}: {e}") from e


def geometry(m):
    v = m["vessel"]
    sp = v.get("spout") or {}
    gas = m.get("gas")
    geo = {
        "lx": float(v["width_m"]), "ly": float(v["depth_m"]), "lz": float(v["height_m"]),
        "ws": float(sp.get("width_m", 0.0)), "xc": float(sp.get("center_x_m", 0.5 * v["width_m"])),
        "rho_p": float(m["particles"].get("density_kg_m3", 2500.0)),
        "gas": gas is not None,
    }
    if gas:
        if gas.get("density_model", "constant") == "ideal_gas":
            rho_g = (gas.get("outlet_pressure_Pa", 101325.0) * gas.get("molar_mass_kg_mol", 0.028964)
                     / (R_GAS * gas.get("temperature_K", 293.15)))
        else:
            rho_g = gas.get("density_kg_m3", 1.2)
        grid = gas["grid"]
        geo.update(rho_g=float(rho_g), nx=int(grid["nx"]), ny=int(grid["ny"]), nz=int(grid["nz"]),
                   p_out=float(gas.get("outlet_pressure_Pa", 101325.0)),
                   ramp_end=float(gas.get("start_time_s", 0.0)) + float(gas.get("ramp_time_s", 0.0)))
        geo["dz"] = geo["lz"] / geo["nz"]
        geo["head"] = geo["rho_g"] * G * (geo["lz"] - 0.5 * geo["dz"])
    else:
        geo.update(rho_g=0.0, head=0.0, ramp_end=0.0)
    return geo


def catalogue_trace(run, job_id):
    """[(t, bed_pressure_drop_Pa, total_mass_kg)] from ROOT/catalog.sqlite, or []."""
    if not os.path.exists(run.catalogue_path):
        return [], None
    db = run.catalogue()
    try:
        rows = db.execute("SELECT time_s, bed_pressure_drop_Pa, total_mass_kg FROM psd_samples "
                          "WHERE job_id = ? AND bed_pressure_drop_Pa IS NOT NULL ORDER BY sample_index",
                          (job_id,)).fetchall()
    except sqlite3.OperationalError:  # no table, or a catalogue older than the column
        rows = []
    finally:
        db.close()
    return [(float(t), float(p), float(mk)) for t, p, mk in rows], run.catalogue_path


def gas_snapshot_trace(run):
    def bottom_dp(h):
        return float(np.mean(h["pressure_Pa"][0]) - float(h.attrs["outlet_pressure_Pa"]))
    return sorted((r.time_s, r.value) for r in run.read(run.gas_files(), bottom_dp, errors=(OSError, KeyError)))


def checkpoint_trace(run, geo):
    """[(t, dp, total_mass_kg)] from the checkpoints (bottom interior layer mean minus the outlet
    pressure), and the newest total mass."""
    def dp_and_mass(h):
        mass = float(np.sum(h["particles/mass_kg"][:]))
        dp = float("nan")
        if geo["gas"] and "gas/p_Pa" in h:
            pp = h["gas/p_Pa"][:]
            shape = (geo["nz"] + 4, geo["ny"] + 4, geo["nx"] + 4)
            if pp.size == shape[0] * shape[1] * shape[2]:
                pp = pp.reshape(shape)[2:-2, 2:-2, 2:-2]
                dp = float(pp[0].mean() - geo["p_out"])
        return dp, mass
    return sorted((r.time_s,) + r.value
                  for r in run.read(run.checkpoint_files(), dp_and_mass, errors=(OSError, KeyError)))


def median_interval(times):
    t = np.asarray(times, dtype=float)
    return float(np.median(np.diff(t))) if len(t) >= 2 else float("nan")


# ---------------------------------------------------------------------------------------------
# Spectrum.

def spectrum(times, values):
    """Dominant frequency (Hz), its peak share of the power, the peak's sine amplitude (units of
    values), the sample interval, and (f, P) of the detrended Hann periodogram (the module's
    header states the estimator). Needs at least 4 values."""
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float)
    dt = median_interval(t)
    n = len(t)
    if n < 4 or not dt > 0:
        return None
    if np.max(np.abs(np.diff(t) - dt)) > 0.01 * dt:  # uneven: resample at the median interval
        n = int(math.floor((t[-1] - t[0]) / dt)) + 1
        tu = t[0] + dt * np.arange(n)
        y = np.interp(tu, t, y)
    k = np.arange(n)
    d = y - np.polyval(np.polyfit(k, y, 1), k)
    var = float(np.mean(d * d))
    f = np.fft.rfftfreq(n, dt)
    spec = np.abs(np.fft.rfft(d * np.hanning(n))) ** 2
    tot = float(np.sum(spec[1:]))
    if tot <= 0.0 or var <= 0.0:
        return {"f_dom": float("nan"), "share": 0.0, "amplitude": 0.0, "dt": dt, "n": n,
                "f": f, "p": np.zeros_like(f)}
    p = spec * (var / tot)
    p[0] = 0.0
    i = int(np.argmax(p[1:])) + 1
    peak = float(np.sum(p[max(1, i - 1):i + 2]))
    return {"f_dom": float(f[i]), "share": peak / var, "amplitude": math.sqrt(2.0 * peak),
            "dt": dt, "n": n, "f": f, "p": p}


def oscillation_cycles(values, band=0.25):
    """Cycles of a trace: half the number of its passages between below -band sd and above
    +band sd about its mean (a hysteresis that noise smaller than band sd does not cross; a
    single hump is 1 cycle, a sine of n periods n or n - 1/2)."""
    y = np.asarray(values, dtype=float)
    if len(y) < 3:
        return 0.0
    d = y - y.mean()
    s = float(d.std())
    if s == 0.0:
        return 0.0
    passages, state = 0, 0
    for a in d:
        now = 1 if a > band * s else (-1 if a < -band * s else 0)
        if now and now != state:
            passages += state != 0
            state = now
    return 0.5 * passages


# ---------------------------------------------------------------------------------------------
# Snapshot measures.

def annulus_mask(x, geo, rules):
    if geo["ws"] <= 0.0:
        return np.ones(len(x), dtype=bool)
    return np.abs(x[:, 0] - geo["xc"]) > rules["annulus_offset_spout_widths"] * geo["ws"]


def annulus_width(geo, rules):
    """Width (m) of {0 <= x <= L_x : |x - x_c| > offset w_s}."""
    if geo["ws"] <= 0.0:
        return geo["lx"]
    half = rules["annulus_offset_spout_widths"] * geo["ws"]
    lo, hi = max(0.0, geo["xc"] - half), min(geo["lx"], geo["xc"] + half)
    return geo["lx"] - max(0.0, hi - lo)


def bed_height(x, geo, rules):
    ann = annulus_mask(x, geo, rules)
    return float(np.percentile(x[ann, 2], 95)) if ann.any() else float("nan")


def snapshot_measures(x, v, d, geo, rules, phi_static):
    """One snapshot's bed heights, channel penetration, band solids fractions, velocities and
    full-width voids (definitions in the module's header)."""
    vol = np.pi / 6.0 * d ** 3
    ann = annulus_mask(x, geo, rules)
    h = bed_height(x, geo, rules)
    out = {"bed_height_m": h, "lowest_z_m": float(np.percentile(x[:, 2], 1))}
    # The whole cross-section in bands of hg: the dense bed and the full-width voids.
    hg = rules["gap_band_diameters"] * float(np.mean(d))
    top = float(np.percentile(x[:, 2], 99))
    ng = max(1, int(math.ceil(top / hg)))
    bg = np.clip(np.floor(x[:, 2] / hg).astype(int), 0, ng - 1)
    phi = np.bincount(bg, weights=vol, minlength=ng) / (geo["lx"] * geo["ly"] * hg)
    counts = np.bincount(bg, minlength=ng)
    above = len(x) - np.cumsum(counts)  # particles above each band's top
    thin = phi < rules["gap_solids_ratio"] * phi_static
    dense = phi >= rules["plug_solids_ratio"] * phi_static
    dense_above = np.concatenate([np.cumsum(dense[::-1])[::-1][1:], [0]]) > 0  # a dense band higher up
    void = thin & dense_above & (above >= rules["gap_mass_above_share"] * len(x))
    out["void"] = bool(void.any())
    out["floor_void"] = bool(void[0])
    # Dense bed: the bands from the floor up to the first thin one (a lifted bed: from its lowest
    # band that is not thin).
    k0 = int(np.argmax(~thin)) if (~thin).any() else 0
    k1 = k0
    while k1 < ng and not thin[k1]:
        k1 += 1
    hd = k1 * hg if (~thin).any() else 0.0
    out["dense_bed_height_m"] = hd
    out["above_dense_share"] = float(np.mean(x[:, 2] >= hd)) if hd > 0 else float("nan")
    hc = hd if hd > 0 else h  # the height the channel and the annulus' body are measured to
    out["channel_height_m"] = hc
    body = ann & (x[:, 2] < rules["annulus_body_fraction"] * hc)
    out["annulus_vz"] = v[body, 2]
    out["annulus_phi"] = float(vol[body].sum()) / (annulus_width(geo, rules) * geo["ly"]
                                                   * rules["annulus_body_fraction"] * hc) if hc > 0 else float("nan")
    nb = int(rules["channel_bands"])
    if geo["ws"] > 0.0 and hc > 0.0:
        col = np.abs(x[:, 0] - geo["xc"]) < 0.5 * geo["ws"]
        hb = hc / nb
        a_col = geo["ws"] * geo["ly"]
        a_ann = annulus_width(geo, rules) * geo["ly"]
        bc = np.clip(np.floor(x[:, 2] / hb).astype(int), -1, nb)
        phi_col = np.array([vol[col & (bc == b)].sum() for b in range(nb)]) / (a_col * hb)
        phi_ann = np.array([vol[ann & (bc == b)].sum() for b in range(nb)]) / (a_ann * hb)
        dilute = (phi_ann > 0) & (phi_col < rules["dilute_ratio"] * phi_ann)
        run = 0
        while run < nb and dilute[run]:
            run += 1
        out.update(phi_col=phi_col, phi_ann=phi_ann, penetration=run / nb,
                   column_vz=v[col & (x[:, 2] < hc), 2])
    else:
        out.update(phi_col=None, phi_ann=None, penetration=0.0, column_vz=np.zeros(0))
    return out


def settled_height(x, v, geo, rules):
    """The static height a settled snapshot gives (its bed height / 0.95), else None."""
    if len(x) and float(np.percentile(np.linalg.norm(v, axis=1), 95)) < rules["settled_speed_m_s"]:
        return bed_height(x, geo, rules) / 0.95
    return None


def particle_pass(run, snaps, geo, rules, t_from, inwin, option, need_last):
    """One pass over the particle snapshots in time order, each file opened once, those only
    that the analysis reads: the first (the solids volume), those before t_from while no settled
    one has been found (the static height: option, else the first settled snapshot's, else the
    packing estimate), those of the window (their measures), and the last where need_last (its
    diameters, for the weight). Returns (measures, (static height m, source, packing estimate
    m), static solids fraction, the last snapshot's diameters or None)."""
    first, last = snaps[0][1], snaps[-1][1]
    s = {"d0": None, "h0": None if option is None else (float(option), "option"), "d_last": None}
    pending, ms = [], []

    def searching(t):
        return s["h0"] is None and t < t_from

    def keep(t, path):
        return path == first or searching(t) or inwin(t) or (need_last and path == last)

    def packing():
        return float(np.sum(np.pi / 6.0 * s["d0"] ** 3)) / (rules["packing_fraction"] * geo["lx"] * geo["ly"])

    def phi_static():
        return float(np.sum(np.pi / 6.0 * s["d0"] ** 3)) / (geo["lx"] * geo["ly"] * s["h0"][0])

    reader = datasets("position_m", "velocity_m_s", "diameter_m")
    for rec in run.read([p for _, p in snaps], reader, keep, errors=(OSError, KeyError)):
        t, x, v, d = rec.time_s, rec.value["position_m"], rec.value["velocity_m_s"], rec.value["diameter_m"]
        if s["d0"] is None:
            s["d0"] = d
        if rec.path == last:
            s["d_last"] = d
        if searching(t):
            h = settled_height(x, v, geo, rules)
            if h is not None:
                s["h0"] = (h, f"first settled snapshot (t = {t:g} s)")
        elif s["h0"] is None:
            s["h0"] = (packing(), "packing estimate")
        if inwin(t) and len(x):
            pending.append((t, x, v, d))
        while pending and s["h0"] is not None:
            t_, x_, v_, d_ = pending.pop(0)
            ms.append(dict(snapshot_measures(x_, v_, d_, geo, rules, phi_static()), t=t_))
    if s["d0"] is None:
        raise RunError(f"{run.path}: no readable particle snapshot")
    if s["h0"] is None:
        s["h0"] = (packing(), "packing estimate")
    for t_, x_, v_, d_ in pending:
        ms.append(dict(snapshot_measures(x_, v_, d_, geo, rules, phi_static()), t=t_))
    return ms, s["h0"] + (packing(),), phi_static(), s["d_last"]


# ---------------------------------------------------------------------------------------------
# The rule tree.

def classify(ev, rules=RULES):
    """(regime, decision path) from the evidence (the module's header states the tree)."""
    path = []
    short = []
    if not ev.get("window_length_s", 0.0) >= rules["min_window_s"]:
        short.append(f"window {ev.get('window_length_s', 0.0):.3g} s < min_window_s {rules['min_window_s']} s")
    if not ev.get("dp_samples", 0) >= rules["min_dp_samples"]:
        short.append(f"{ev.get('dp_samples', 0)} pressure samples < min_dp_samples {rules['min_dp_samples']}")
    if not ev.get("snapshots", 0) >= rules["min_snapshots"]:
        short.append(f"{ev.get('snapshots', 0)} snapshots < min_snapshots {rules['min_snapshots']}")
    if short:
        return "not_enough_data", ["1: " + "; ".join(short)]
    path.append("1: enough data")
    void, sd, f = ev["full_width_void_share"], ev["dp_sd_over_mean"], ev["dp_dominant_frequency_Hz"]
    cycles = ev["dp_oscillation_cycles"]
    if sd >= rules["slug_dp_sd_over_mean"]:
        if not cycles >= rules["slug_min_cycles"]:
            return "not_enough_data", path + [
                f"2a: dp sd/mean {sd:.3f} >= {rules['slug_dp_sd_over_mean']} with only {cycles:g} cycle(s) in the "
                f"{ev['window_length_s']:.3g} s window (< slug_min_cycles {rules['slug_min_cycles']}): a transient "
                "(an eruption of the bed, a drift) or slugs too slow for the window; a longer window decides"]
        lifted = ev.get("solids_above_dense_bed_share") or 0.0
        if (void >= rules["slug_void_share"] or lifted >= rules["slug_lifted_share"]) and \
                f <= rules["slug_max_frequency_Hz"]:
            return "slugging", path + [
                f"2b: dp sd/mean {sd:.3f} >= {rules['slug_dp_sd_over_mean']} over {cycles:g} cycles, full-width "
                f"voids in {void:.2f} (>= {rules['slug_void_share']}?) of the snapshots, {lifted:.2f} of the solids "
                f"above the dense bed (>= {rules['slug_lifted_share']}?), f {f:.3g} Hz <= "
                f"{rules['slug_max_frequency_Hz']} Hz"]
    path.append(f"2: not slugging (voids {void:.2f}, lifted {ev.get('solids_above_dense_bed_share') or 0.0:.2f}, "
                f"dp sd/mean {sd:.3f}, f {f:.3g} Hz)")
    vsd, e = ev["annulus_vz_sd_m_s"], ev["annulus_solids_fraction_over_static"]
    fluid = vsd >= rules["fluidized_vz_sd_m_s"] or e <= rules["fluidized_dilation"]
    spout = (ev["spout_channel_share"] >= rules["persistent_share"]
             and ev["column_mean_vz_m_s"] >= rules["rising_vz_m_s"])
    jet = not spout and ev["jet_or_spout_channel_share"] >= rules["persistent_share"]
    path.append(f"3: fluidized {fluid} (annulus vz sd {vsd:.3g} m/s, solids fraction {e:.3f} of static); "
                f"spout {spout} "
                f"(channel share {ev['spout_channel_share']:.2f}, column vz {ev['column_mean_vz_m_s']:.3g} m/s); "
                f"jet {jet} (jet or channel share {ev['jet_or_spout_channel_share']:.2f})")
    if spout:
        return ("spout_fluidization", path + ["4: spout, fluidized annulus"]) if fluid else \
            ("spouting", path + ["5: spout, fixed annulus"])
    if jet and fluid:
        return "jet_in_fluidized_bed", path + ["6: jet below the surface, fluidized bed"]
    if fluid:
        return "bubbling", path + ["7: fluidized, no channel over the slot"]
    cavity = (f" (a jet cavity over the slot: an internal spout; the annulus moves at "
              f"{ev.get('annulus_mean_vz_m_s', 0.0):.3g} m/s)") if jet else ""
    return "fixed_bed", path + ["8: not fluidized, no spout" + cavity]


# ---------------------------------------------------------------------------------------------
# The analysis.

def finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def data_window(snaps, cat, gsn, geo, rules, t_from, t_to):
    """The window reported: the part of [from, to] that the run's data cover (from: the end of the
    gas ramp plus settle_after_ramp_s, 0 without gas; to: the last datum)."""
    t_first = min([snaps[0][0]] + [r[0] for r in cat] + [r[0] for r in gsn])
    t_last = max([snaps[-1][0]] + [r[0] for r in cat] + [r[0] for r in gsn])
    if t_from is None:
        t_from = geo["ramp_end"] + rules["settle_after_ramp_s"] if geo["gas"] else 0.0
    if t_to is None:
        t_to = t_last
    return round(max(t_from, t_first), 9), round(min(t_to, t_last), 9)


def weight_evidence(ev, cat, ck, d_last, geo, inwin):
    """W/A, the bed's buoyant weight per area: from the catalogue's total mass over the window,
    else the newest checkpoint's, else the last snapshot's diameters x rho_p."""
    sw = [r for r in cat if inwin(r[0])]
    if sw:
        mass, wsrc = float(np.mean([r[2] for r in sw])), "catalogue psd_samples.total_mass_kg"
    elif ck:
        mass, wsrc = ck[-1][2], "newest checkpoint particles/mass_kg"
    else:
        mass, wsrc = float(np.sum(geo["rho_p"] * np.pi / 6.0 * d_last ** 3)), "snapshot diameters x rho_p"
    wa = mass * G * (1.0 - geo["rho_g"] / geo["rho_p"]) / (geo["lx"] * geo["ly"])
    ev.update(buoyant_weight_per_area_Pa=wa, weight_source=wsrc, gas_head_Pa=geo["head"])
    return wa


def dp_trace(ev, cat, gsn, ck, geo, inwin):
    """The Delta p trace over the window, less the gas head: the source with the most samples in
    the window (and each source's cadence, in ev)."""
    sources = [("catalogue psd_samples", [(r[0], r[1]) for r in cat]),
               ("gas snapshots", gsn),
               ("checkpoints", [(r[0], r[1]) for r in ck if math.isfinite(r[1])])]
    cadence = {}
    for name, tr in sources:
        tw = [t for t, _ in tr if inwin(t)]
        cadence[name.replace(" ", "_").replace(".", "_") + "_interval_s"] = finite(median_interval(tw)) \
            if len(tw) >= 2 else None
        cadence[name.replace(" ", "_").replace(".", "_") + "_samples"] = len(tw)
    best = max(sources, key=lambda s: len([1 for t, _ in s[1] if inwin(t)]))
    trace = [(t, p - geo["head"]) for t, p in best[1] if inwin(t)]
    ev.update(dp_source=best[0] if trace else None, dp_samples=len(trace))
    ev["dp_cadence_by_source"] = dict(cadence, status_json="the last step's value only, not a trace")
    coarse = [n for n, tr in sources if n != best[0] and
              0 < len([1 for t, _ in tr if inwin(t)]) < len(trace)]
    return trace, best[0], coarse


def dp_evidence(ev, notes, trace, source, wa, rules):
    """The trace's mean, spread, percentiles and spectrum (over W/A), with the notes on what its
    cadence resolves; returns the spectrum (None without one)."""
    if len(trace) < 2:
        return None
    tt = np.array([r[0] for r in trace])
    dp = np.array([r[1] for r in trace])
    dt = median_interval(tt)
    length = float(tt[-1] - tt[0]) + dt
    ev.update(dp_sample_interval_s=dt, dp_nyquist_Hz=0.5 / dt, dp_frequency_resolution_Hz=1.0 / length,
              dp_mean_Pa=float(dp.mean()), dp_mean_over_weight=float(dp.mean()) / wa,
              dp_sd_Pa=float(dp.std()),
              dp_sd_over_mean=float(dp.std() / abs(dp.mean())) if dp.mean() else float("inf"),
              dp_sd_over_weight=float(dp.std()) / wa,
              dp_p05_over_weight=float(np.percentile(dp, 5)) / wa,
              dp_p95_over_weight=float(np.percentile(dp, 95)) / wa)
    spec = spectrum(tt, dp)
    if spec is not None:
        resolved = bool(spec["f_dom"] * length >= 2.0 - 1e-9 and spec["f_dom"] <= 0.8 * 0.5 / dt)
        ev.update(dp_oscillation_cycles=oscillation_cycles(dp), dp_dominant_frequency_Hz=spec["f_dom"],
                  dp_peak_power_share=spec["share"],
                  dp_peak_amplitude_over_weight=spec["amplitude"] / wa,
                  dp_dominant_frequency_resolved=resolved)
        if not resolved:
            notes.append(f"the dominant frequency {spec['f_dom']:.3g} Hz is not resolved: fewer than 2 "
                         f"periods in {length:.3g} s, or above 0.8 x the Nyquist frequency "
                         f"{0.5 / dt:.3g} Hz of the {source} (every {dt:.3g} s)")
    covers = 0.5 / dt >= rules["slug_max_frequency_Hz"] * (1 - 1e-6)
    ev["dp_nyquist_covers_slug_band"] = bool(covers)
    if not covers:
        notes.append(f"the {source} trace (every {dt:.3g} s) allows frequencies up to its Nyquist "
                     f"{0.5 / dt:.3g} Hz only, below the slug limit {rules['slug_max_frequency_Hz']} Hz: "
                     "a faster oscillation shows aliased; a finer output.psd_sample_interval_s or "
                     "snapshot_interval_s gives a finer trace")
    return spec


def snapshot_evidence(ev, notes, ms, phi_static, h0, rules):
    """The time means of the window's snapshot measures."""
    hb = np.array([r["bed_height_m"] for r in ms])
    pen = np.array([r["penetration"] for r in ms])
    avz = np.concatenate([r["annulus_vz"] for r in ms])
    cvz = np.concatenate([r["column_vz"] for r in ms])
    ev.update(bed_height_m=float(np.nanmean(hb)), bed_height_sd_m=float(np.nanstd(hb)),
              expansion_ratio=float(np.nanmean(hb)) / (0.95 * h0),
              dense_bed_height_m=float(np.mean([r["dense_bed_height_m"] for r in ms])),
              solids_above_dense_bed_share=float(np.nanmean([r["above_dense_share"] for r in ms]))
              if any(r["dense_bed_height_m"] > 0 for r in ms) else None,
              annulus_solids_fraction_over_static=float(np.nanmean([r["annulus_phi"] for r in ms])) / phi_static,
              spout_channel_share=float(np.mean(pen >= rules["spanning_penetration"] - 1e-9)),
              jet_or_spout_channel_share=float(np.mean(pen >= rules["jet_penetration"] - 1e-9)),
              channel_penetration_mean=float(pen.mean()),
              column_mean_vz_m_s=float(cvz.mean()) if len(cvz) else 0.0,
              annulus_mean_vz_m_s=float(avz.mean()) if len(avz) else 0.0,
              annulus_vz_sd_m_s=float(avz.std()) if len(avz) else 0.0,
              full_width_void_share=float(np.mean([r["void"] for r in ms])),
              floor_void_share=float(np.mean([r["floor_void"] for r in ms])),
              lowest_particles_height_m=float(np.mean([r["lowest_z_m"] for r in ms])))
    if ms[0]["phi_col"] is not None:
        ev["column_solids_fraction_by_band"] = [float(a) for a in np.mean([r["phi_col"] for r in ms], axis=0)]
        ev["annulus_solids_fraction_by_band"] = [float(a) for a in np.mean([r["phi_ann"] for r in ms], axis=0)]
    else:
        notes.append("no spout slot: no channel over the slot to look for")


def result_of(run, m, ev, regime, path, notes, rules, window):
    """The answer: "evidence" holds numbers (and true/false) only; where they came from, and the
    band profiles, go beside it."""
    renamed = (("dp_source", "dp"), ("weight_source", "weight"), ("static_height_source", "static_height"),
               ("dp_cadence_by_source", "dp_cadence"))
    sources = {new: ev.pop(old) for old, new in renamed if old in ev}
    profiles = {}
    if "column_solids_fraction_by_band" in ev:
        nb = int(rules["channel_bands"])
        profiles = {"band_tops_over_bed_height": [(b + 1) / nb for b in range(nb)],
                    "column_solids_fraction": ev.pop("column_solids_fraction_by_band"),
                    "annulus_solids_fraction": ev.pop("annulus_solids_fraction_by_band")}
    return {"regime": regime, "evidence": ev, "rules": dict(rules), "window_s": list(window),
            "decision": path, "notes": notes, "sources": sources, "profiles": profiles,
            "run": run.path, "job_id": m.get("id")}


def analyse(run, t_from=None, t_to=None, static_height_m=None, rules=RULES):
    run = RunFolder(run)
    m = read_manifest(run)
    geo = geometry(m)
    snaps = run.particle_index()
    if not snaps:
        raise RunError(f"{run.path}: no particle snapshots")
    cat, cat_path = catalogue_trace(run, m.get("id"))
    gsn = gas_snapshot_trace(run)
    ck = checkpoint_trace(run, geo)
    t_from, t_to = data_window(snaps, cat, gsn, geo, rules, t_from, t_to)
    notes = []

    def inwin(t):
        return t_from - 1e-12 <= t <= t_to + 1e-12

    need_last = not any(inwin(r[0]) for r in cat) and not ck
    ms, (h0, h0src, hpack), phi_static, d_last = particle_pass(run, snaps, geo, rules, t_from, inwin,
                                                               static_height_m, need_last)
    ev = {}
    wa = weight_evidence(ev, cat, ck, d_last, geo, inwin)
    trace, source, coarse = dp_trace(ev, cat, gsn, ck, geo, inwin)
    if not geo["gas"]:
        notes.append("the scene has no gas: no bed pressure drop")
    spec = dp_evidence(ev, notes, trace, source, wa, rules)
    if coarse:
        notes.append("coarser traces not used: " + ", ".join(coarse) + "; status.json holds one value")
    ev.update(snapshots=len(ms), static_height_m=h0, static_height_source=h0src,
              static_height_packing_estimate_m=hpack, static_solids_fraction=phi_static)
    ev["window_length_s"] = ev.get("dp_frequency_resolution_Hz", float("inf")) ** -1 if len(trace) >= 2 else 0.0
    if ms:
        snapshot_evidence(ev, notes, ms, phi_static, h0, rules)
    regime, path = classify(ev, rules)
    if regime in ("fixed_bed", "spouting") and ev.get("expansion_ratio", 1.0) >= 1.10:
        notes.append(f"the bed stands {ev['expansion_ratio']:.3g} x its static height with its annulus at "
                     f"{ev['annulus_solids_fraction_over_static']:.3g} of the static solids fraction: beads "
                     "displaced by the channel and the fountain's deposits, not fluidization")
    result = result_of(run, m, ev, regime, path, notes, rules, (t_from, t_to))
    return result, {"trace": trace, "spec": spec, "ms": ms}


def jsonable(o):
    if isinstance(o, dict):
        return {k: jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, (np.floating, float)):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def plot(result, extra, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ev = result["evidence"]
    wa = ev["buoyant_weight_per_area_Pa"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8))
    tr = extra["trace"]
    if tr:
        ax[0].plot([r[0] for r in tr], [r[1] / wa for r in tr], ".-", lw=0.8)
    ax[0].axhline(1.0, color="k", lw=0.5)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("dp / (W/A)")
    ax[0].set_title(f"{result['job_id']}: {result['regime']}  ({result['sources'].get('dp')})")
    sp = extra["spec"]
    if sp is not None:
        ax[1].plot(sp["f"][1:], sp["p"][1:] / wa ** 2, ".-")
        ax[1].axvline(sp["f_dom"], color="r", lw=0.5)
    ax[1].set_xlabel("f (Hz)")
    ax[1].set_ylabel("power / (W/A)^2 per bin")
    ms = extra["ms"]
    if ms:
        t = [r["t"] for r in ms]
        ax[2].plot(t, [100 * r["bed_height_m"] for r in ms], label="bed height (cm)")
        ax[2].plot(t, [100 * r["penetration"] * r["bed_height_m"] for r in ms], label="channel from floor (cm)")
        ax[2].axhline(100 * 0.95 * ev["static_height_m"], color="k", lw=0.5, label="0.95 static height")
        ax[2].legend(fontsize=8)
    ax[2].set_xlabel("t (s)")
    ax[2].set_ylabel("height (cm)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(fmt(a) for a in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {fmt(a)}" for k, a in v.items()) + "}"
    return str(v)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--from", dest="t_from", type=float)
    ap.add_argument("--to", dest="t_to", type=float)
    ap.add_argument("--json", dest="json_out")
    ap.add_argument("--plot")
    ap.add_argument("--static-height-m", type=float)
    a = ap.parse_args(argv)
    try:
        result, extra = analyse(a.run_dir, a.t_from, a.t_to, a.static_height_m)
    except (RunError, KeyError, OSError) as e:
        print(f"regime: {e}", file=sys.stderr)
        return 2
    out = a.json_out or os.path.join(a.run_dir, "regime.json")
    with open(out, "w") as fh:
        json.dump(jsonable(result), fh, indent=1, allow_nan=False)
    print(f"{result['job_id']}: {result['regime']}  (window {result['window_s'][0]:g}-{result['window_s'][1]:g} s)")
    for k, v in result["evidence"].items():
        print(f"  {k}: {fmt(v)}")
    print("sources: " + fmt(result["sources"]))
    if result["profiles"]:
        print("profiles (time means per band, floor to bed height): " + fmt(result["profiles"]))
    print("decision:")
    for s in result["decision"]:
        print("  " + s)
    for s in result["notes"]:
        print("note: " + s)
    if a.plot:
        plot(result, extra, a.plot)
        print(f"plot: {a.plot}")
    print(f"written: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
