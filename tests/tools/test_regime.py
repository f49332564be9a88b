#!/usr/bin/python3
"""tools/regime.py (issue 31, item 5) gives every answer it can give, each on a run folder built
here with known evidence, and names a regime for a short real run.

 1. The estimators on closed forms: the periodogram of a sine finds its frequency, its amplitude
    and a peak share near 1; the cycle count of a sine is its number of periods and of a single
    hump 1; the rule tree on evidence objects reaches each of its 9 leaves (8 with and without
    the jet cavity), a branch each.
 2. Synthetic run folders, laid out as a real one (ROOT/catalog.sqlite with the jobs and
    psd_samples tables of the catalogue's schema, ROOT/runs/<id>/manifest.json with the resolved
    manifest's keys, snapshots/particles_<k>.h5 with the datasets and attributes the program
    writes and particles.xdmf naming them; optionally gas_<k>.h5): a small flat bed 0.06 x 0.014
    x 0.3 m, 10 mm slot, ~3000 beads of 2.5 mm settled to 5 cm in the first snapshots, then the
    particles placed at random at prescribed solids fractions and velocities per region, and a
    prescribed Delta p trace. One folder per class -- fixed_bed, spouting, spout_fluidization,
    jet_in_fluidized_bed, bubbling, slugging -- each asserting the class and the key evidence
    against the values put in (W/A exactly from the masses, the Delta p mean and dominant
    frequency, the expansion, the channel shares, the column and annulus velocities); and
    not_enough_data twice: a window of 0.1 s, and a window holding one large eruption of Delta p
    (a transient). The slugging folder has its catalogue at 0.05 s (Nyquist 10 Hz, as the
    study's jobs) and gas snapshots at 0.02 s: the tool takes the finer trace and says which.
 3. Two short real runs of build/bin/spoutdem (jobs/bubbling-bed.json made small: 2 mm beads in
    a 0.03 x 0.015 m column without a spout slot): 1500 beads at 2.3 U_mf for 0.8 s, and 600 at
    0.3 U_mf for 0.45 s. The tool's regime.json has the shape the dashboard reads; its W/A,
    Delta p mean, bed height and snapshot count agree with numbers computed here from the
    catalogue (SQL), the checkpoint and the snapshots; the fluidized bed gets neither a spout
    class (no slot) nor fixed_bed (not_enough_data only by rule 2a: its window holds the decaying
    eruptions of the start-up), the bed at 0.3 U_mf fixed_bed; a 0.1 s window gives
    not_enough_data.

usage: test_regime.py SPOUTDEM_BINARY REPO_DIR"""
import json
import math
import os
import sqlite3
import subprocess
import sys
import tempfile

import h5py
import numpy as np

import tools_path  # beside this script

binary, repo = sys.argv[1], sys.argv[2]
tool = os.path.join(repo, "tools", "regime.py")
rg = tools_path.tools(repo, "regime")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


# ---------------------------------------------------------------------------------------------
# 1. Closed forms and the rule tree.

t = np.arange(0.0, 1.0, 0.01)
s = rg.spectrum(t, 100.0 + 7.0 * np.sin(2 * np.pi * 5.0 * t) + 3.0 * t)
check(abs(s["f_dom"] - 5.0) < 1e-9, f"sine: f_dom {s['f_dom']}")
check(abs(s["amplitude"] / 7.0 - 1) < 0.05, f"sine: amplitude {s['amplitude']}")
check(s["share"] > 0.95, f"sine: peak share {s['share']}")
check(rg.oscillation_cycles(np.sin(2 * np.pi * 5.0 * t)) in (4.5, 5.0), "sine: cycles")
check(rg.oscillation_cycles(np.exp(-((t - 0.5) / 0.1) ** 2)) == 1.0, "hump: cycles")

base = {"window_length_s": 1.0, "dp_samples": 100, "snapshots": 50, "full_width_void_share": 0.0,
        "dp_sd_over_mean": 0.02, "dp_dominant_frequency_Hz": 3.0, "dp_oscillation_cycles": 3,
        "annulus_vz_sd_m_s": 0.01, "annulus_solids_fraction_over_static": 1.0, "spout_channel_share": 0.0,
        "column_mean_vz_m_s": 0.0, "jet_or_spout_channel_share": 0.0, "solids_above_dense_bed_share": 0.0}
leaves = [
    ("not_enough_data", "1:", {"window_length_s": 0.2}),
    ("not_enough_data", "1:", {"dp_samples": 10}),
    ("not_enough_data", "1:", {"snapshots": 3}),
    ("not_enough_data", "2a:", {"dp_sd_over_mean": 0.3, "dp_oscillation_cycles": 1}),
    ("slugging", "2b:", {"dp_sd_over_mean": 0.3, "full_width_void_share": 0.5}),
    ("slugging", "2b:", {"dp_sd_over_mean": 0.3, "solids_above_dense_bed_share": 0.4}),     # a lifted bed
    ("bubbling", "7:", {"dp_sd_over_mean": 0.3, "full_width_void_share": 0.5,       # too fast for a slug
                        "dp_dominant_frequency_Hz": 20.0, "annulus_vz_sd_m_s": 0.2}),
    ("spout_fluidization", "4:", {"spout_channel_share": 0.9, "column_mean_vz_m_s": 1.0,
                                  "jet_or_spout_channel_share": 0.9, "annulus_vz_sd_m_s": 0.2}),
    ("spout_fluidization", "4:", {"spout_channel_share": 0.9, "column_mean_vz_m_s": 1.0,
                                  "jet_or_spout_channel_share": 0.9, "annulus_solids_fraction_over_static": 0.8}),
    ("spouting", "5:", {"spout_channel_share": 0.9, "column_mean_vz_m_s": 1.0, "jet_or_spout_channel_share": 0.9}),
    ("jet_in_fluidized_bed", "6:", {"jet_or_spout_channel_share": 0.9, "annulus_vz_sd_m_s": 0.2}),
    ("jet_in_fluidized_bed", "6:", {"spout_channel_share": 0.9, "column_mean_vz_m_s": 0.0,  # not rising
                                    "jet_or_spout_channel_share": 0.9, "annulus_vz_sd_m_s": 0.2}),
    ("bubbling", "7:", {"annulus_vz_sd_m_s": 0.2}),
    ("fixed_bed", "8:", {}),
    ("fixed_bed", "8:", {"jet_or_spout_channel_share": 0.9}),
]
for want, branch, change in leaves:
    got, path = rg.classify(dict(base, **change))
    check(got == want and path[-1].startswith(branch), f"classify {change}: {got} {path}")
    if want == "fixed_bed" and change:
        check("jet cavity" in path[-1], f"jet cavity not named: {path}")
check(set(w for w, _, _ in leaves) == set(rg.REGIMES), "the leaves cover every regime")

# ---------------------------------------------------------------------------------------------
# 2. Synthetic run folders.

LX, LY, LZ, WS, XC = 0.06, 0.014, 0.3, 0.01, 0.03
D, RHO_P, RHO_G, H0, PHI0 = 0.0025, 2500.0, 1.2, 0.05, 0.6
VP = math.pi / 6 * D ** 3
N = int(round(PHI0 * LX * LY * H0 / VP))
MASS = N * RHO_P * VP
WA = MASS * 9.81 * (1 - RHO_G / RHO_P) / (LX * LY)
NX, NY, NZ = 12, 3, 60
HEAD = RHO_G * 9.81 * (LZ - 0.5 * LZ / NZ)
T_END, SNAP_DT, PSD_DT = 1.0, 0.02, 0.01
SPOUT = (XC - 0.6 * WS, XC + 0.6 * WS)     # the synthetic spout, a little wider than the slot
LEFT, RIGHT = (0.0, SPOUT[0]), (SPOUT[1], LX)


def manifest(job):
    """The keys of a resolved manifest (a real run's manifest.json), at the synthetic bed."""
    return {
        "id": job, "description": "synthetic run folder of tests/tools/test_regime.py",
        "run": {"end_time_s": T_END, "seed": 1, "wall_time_limit_s": 0.0},
        "vessel": {"width_m": LX, "depth_m": LY, "height_m": LZ,
                   "periodic": {"x": False, "y": False, "z": False},
                   "spout": {"width_m": WS, "depth_m": WS, "center_x_m": XC}},
        "gravity_m_s2": [0.0, 0.0, -9.81],
        "gas": {"density_model": "constant", "density_kg_m3": RHO_G, "viscosity_Pa_s": 1.8e-5,
                "background_velocity_m_s": 1.0, "spout_velocity_m_s": 20.0, "start_time_s": 0.0,
                "ramp_time_s": 0.1, "drag_model": "koch_hill", "mapping_kernel": "trilinear",
                "outlet_pressure_Pa": 101325.0, "temperature_K": 293.15, "molar_mass_kg_mol": 0.028964,
                "grid": {"nx": NX, "ny": NY, "nz": NZ}},
        "particles": {"count": N, "density_kg_m3": RHO_P,
                      "size_distribution": {"kind": "mono", "diameter_m": D},
                      "insertion": {"region": {"min_m": [0, 0, 0], "max_m": [LX, LY, 0.1]},
                                    "velocity_sd_m_s": 0.05}},
        "numerics": {"flow_dt_s": 5e-5, "threads": 1},
        "output": {"checkpoint_interval_s": 0.05, "keep_checkpoints": 3, "psd_sample_interval_s": PSD_DT,
                   "snapshot_interval_s": SNAP_DT, "progress_interval_wall_s": 5.0},
    }


def fill(regions, rng):
    """N particles in boxes ((x0, x1), (z0, z1), phi, vz mean, vz sd), the count of each box in
    proportion to phi x volume (the largest box takes the rounding)."""
    w = np.array([(x1 - x0) * (z1 - z0) * LY * phi for (x0, x1), (z0, z1), phi, _, _ in regions])
    n = np.floor(N * w / w.sum()).astype(int)
    n[int(np.argmax(w))] += N - n.sum()
    pos, vel = [], []
    for k, ((x0, x1), (z0, z1), _, vm, vs) in enumerate(regions):
        p = np.column_stack([rng.uniform(x0, x1, n[k]), rng.uniform(0, LY, n[k]), rng.uniform(z0, z1, n[k])])
        v = rng.normal(0.0, max(vs, 1e-9), (n[k], 3))
        v[:, 2] += vm
        pos.append(p)
        vel.append(v)
    return np.concatenate(pos), np.concatenate(vel)


def settled(rng):
    return fill([((0, LX), (0, H0), PHI0, 0.0, 1e-4)], rng)


XDMF_HEAD = ('<?xml version="1.0" encoding="utf-8"?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n'
             '<Xdmf xmlns:xi="http://www.w3.org/2001/XInclude" Version="3.0">\n  <Domain>\n'
             '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n')


def xdmf_grid(k, t, n):
    """One time step of particles.xdmf, as the program writes it."""
    def item(name, dims, kind):
        return (f'          <DataItem Dimensions="{dims}" NumberType="{kind}" Precision="8" '
                f'Format="HDF">particles_{k:06d}.h5:/{name}</DataItem>\n')

    def attr(name, typ, dims, kind):
        return (f'        <Attribute Name="{name}" AttributeType="{typ}" Center="Node">\n'
                + item(name, dims, kind) + '        </Attribute>\n')
    return (f'      <Grid Name="particles_{k:06d}" GridType="Uniform">\n        <Time Value="{t:g}"/>\n'
            f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>\n'
            '        <Geometry GeometryType="XYZ">\n' + item("position_m", f"{n} 3", "Float")
            + '        </Geometry>\n' + attr("id", "Scalar", n, "UInt")
            + attr("velocity_m_s", "Vector", f"{n} 3", "Float") + attr("diameter_m", "Scalar", n, "Float")
            + '      </Grid>\n')


def write_run(root, job, layout, dp_rel, psd_dt=PSD_DT, gas_dt=None, seed=1):
    """A run folder ROOT/runs/<job>/ and ROOT/catalog.sqlite. layout(t, rng) gives the boxes of
    fill() after the settled start (t < 0.1 s); dp_rel(t, rng) the Delta p over W/A."""
    rng = np.random.default_rng(seed)
    run = os.path.join(root, "runs", job)
    os.makedirs(os.path.join(run, "snapshots"))
    m = manifest(job)
    m["output"]["psd_sample_interval_s"] = psd_dt
    with open(os.path.join(run, "manifest.json"), "w") as fh:
        json.dump(m, fh, indent=2)
    times = np.round(np.arange(0.0, T_END + 1e-9, SNAP_DT), 9)
    xdmf = [XDMF_HEAD]
    for k, tk in enumerate(times):
        x, v = settled(rng) if tk < 0.1 else fill(layout(tk, rng), rng)
        with h5py.File(os.path.join(run, "snapshots", f"particles_{k:06d}.h5"), "w") as h:
            h.attrs["index"] = k
            h.attrs["time_s"] = float(tk)
            h["diameter_m"] = np.full(N, D)
            h["id"] = np.arange(N, dtype=np.uint64)
            h["position_m"] = x
            h["velocity_m_s"] = v
        xdmf.append(xdmf_grid(k, tk, N))
    xdmf.append("    </Grid>\n  </Domain>\n</Xdmf>\n")
    with open(os.path.join(run, "snapshots", "particles.xdmf"), "w") as fh:
        fh.write("".join(xdmf))
    if gas_dt:
        for k, tk in enumerate(np.round(np.arange(0.0, T_END + 1e-9, gas_dt), 9)):
            with h5py.File(os.path.join(run, "snapshots", f"gas_{k:06d}.h5"), "w") as h:
                h.attrs["time_s"] = float(tk)
                h.attrs["outlet_pressure_Pa"] = 101325.0
                p = np.full((NZ, NY, NX), 101325.0)
                p[0] += HEAD + WA * dp_rel(tk, rng)
                h["pressure_Pa"] = p
    with open(os.path.join(run, "status.json"), "w") as fh:
        json.dump({"job_id": job, "state": "done", "time_s": T_END,
                   "gas": {"bed_pressure_drop_Pa": HEAD + WA * dp_rel(T_END, rng)}}, fh)
    db = sqlite3.connect(os.path.join(root, "catalog.sqlite"))
    db.executescript("""
        CREATE TABLE IF NOT EXISTS jobs(job_id TEXT PRIMARY KEY NOT NULL, manifest_json TEXT NOT NULL,
          manifest_sha256 TEXT NOT NULL, state TEXT NOT NULL, submitted_at TEXT NOT NULL,
          updated_at TEXT NOT NULL, started_at TEXT, finished_at TEXT, time_s REAL NOT NULL DEFAULT 0,
          end_time_s REAL NOT NULL, step INTEGER NOT NULL DEFAULT 0, worker TEXT, message TEXT);
        CREATE TABLE IF NOT EXISTS psd_samples(job_id TEXT NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
          sample_index INTEGER NOT NULL, time_s REAL NOT NULL, particle_count INTEGER NOT NULL,
          mean_diameter_m REAL NOT NULL, sd_diameter_m REAL NOT NULL, d10_m REAL NOT NULL, d50_m REAL NOT NULL,
          d90_m REAL NOT NULL, total_mass_kg REAL NOT NULL, bed_pressure_drop_Pa REAL,
          PRIMARY KEY(job_id, sample_index)) WITHOUT ROWID;""")
    db.execute("INSERT INTO jobs VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)",
               (job, json.dumps(m), "0" * 64, "done", "t", "t", "t", "t", T_END, T_END, 1, "test", None))
    for i, ti in enumerate(np.round(np.arange(0.0, T_END + 1e-9, psd_dt), 9)):
        db.execute("INSERT INTO psd_samples VALUES (?,?,?,?,?,?,?,?,?,?,?)",
                   (job, i, float(ti), N, D, 0.0, D, D, D, MASS, HEAD + WA * dp_rel(ti, rng)))
    db.commit()
    db.close()
    return run


def white(mean, sd):
    return lambda t, rng: mean + sd * rng.standard_normal()


def sine(mean, amp, f):
    return lambda t, rng: mean + amp * math.sin(2 * math.pi * f * t) + 0.01 * rng.standard_normal()


def fixed(t, rng):
    return [((0, LX), (0, H0), PHI0, 0.0, 1e-3)]


def spout_height(phi_annulus, phi_spout=0.05):
    """The height of a bed of the N beads with an annulus at phi_annulus and a spout column at
    phi_spout (the fountain's few beads left out): the spout's displaced beads raise the annulus."""
    ws = SPOUT[1] - SPOUT[0]
    return N * VP / (LY * (phi_annulus * (LX - ws) + phi_spout * ws))


H_SPOUTING, H_SPOUT_FLUID = spout_height(PHI0), spout_height(0.5)


def spouting(t, rng):
    # a packed annulus sliding down, raised ~20 % above the static bed by the beads the spout displaced
    h = H_SPOUTING
    return [(LEFT, (0, h), PHI0, -0.01, 0.004), (RIGHT, (0, h), PHI0, -0.01, 0.004),
            (SPOUT, (0, h), 0.05, 1.5, 0.3), (SPOUT, (h, h + 0.03), 0.03, 0.5, 0.5)]


def spout_fluid(t, rng):
    # an aerated annulus (5/6 of the static solids fraction) with little agitation: fluidized
    # by the dilation rule alone
    h = H_SPOUT_FLUID
    return [(LEFT, (0, h), 0.5, -0.02, 0.03), (RIGHT, (0, h), 0.5, -0.02, 0.03),
            (SPOUT, (0, h), 0.05, 1.5, 0.3), (SPOUT, (h, h + 0.03), 0.03, 0.5, 0.5)]


def jet_fluid(t, rng):
    h = 1.25 * H0
    zj = 0.4 * h
    return [(LEFT, (0, h), 0.48, 0.0, 0.2), (RIGHT, (0, h), 0.48, 0.0, 0.2),
            (SPOUT, (0, zj), 0.05, 1.0, 0.3), (SPOUT, (zj, h), 0.48, 0.0, 0.2)]


def bubbling(t, rng):
    h = 1.25 * H0
    xb, zb = rng.uniform(0.0, LX - 0.02), rng.uniform(0.005, h - 0.015)   # a bubble 1/3 of the width
    regions = [((0, xb), (0, h), 0.48, 0.0, 0.2), ((xb + 0.02, LX), (0, h), 0.48, 0.0, 0.2),
               ((xb, xb + 0.02), (0, zb), 0.48, 0.0, 0.2), ((xb, xb + 0.02), (zb + 0.01, h), 0.48, 0.0, 0.2),
               ((xb, xb + 0.02), (zb, zb + 0.01), 0.02, 0.3, 0.2)]
    return [r for r in regions if r[0][1] > r[0][0]]


def slugging(t, rng):
    h = 1.25 * H0
    if int(round(t / SNAP_DT)) % 2:     # a slug spanning the width in every other snapshot
        return [((0, LX), (0, 0.02), 0.48, 0.0, 0.2), ((0, LX), (0.02, 0.035), 0.02, 0.5, 0.2),
                ((0, LX), (0.035, h + 0.015), 0.48, 0.3, 0.2)]
    return [((0, LX), (0, h), 0.48, 0.0, 0.2)]


H_LIFTED = 0.65 * N * VP / (0.55 * LX * LY)     # 65 % of the beads in a dense bed at 0.55


def lifted(t, rng):
    # a dense bed with 35 % of the beads thrown up over it in a cloud across the width (the
    # study's lifted beds): no void under dense material, but the bed lifted
    phi_c = 0.35 / 0.65 * 0.55 * H_LIFTED / (0.25 - H_LIFTED)
    return [((0, LX), (0, H_LIFTED), 0.55, 0.0, 0.2), ((0, LX), (H_LIFTED, 0.25), phi_c, 0.5, 1.0)]


def eruption(t, rng):
    return [((0, LX), (0, 1.25 * H0), 0.48, 0.0, 0.2)]


def run_tool(run, *args):
    r = subprocess.run([sys.executable, tool, run, *args], capture_output=True, text=True)
    check(r.returncode == 0, f"{run}: exit {r.returncode}: {r.stdout[-1500:]} {r.stderr[-1500:]}")
    out = args[args.index("--json") + 1] if "--json" in args else os.path.join(run, "regime.json")
    try:
        with open(out) as fh:
            # strict JSON, as a browser's JSON.parse reads it: no NaN or Infinity
            return json.load(fh, parse_constant=lambda c: failures.append(f"{out}: {c}")), r.stdout
    except (OSError, ValueError) as e:
        check(False, f"{run}: no regime.json ({e})")
        return {"regime": None, "evidence": {}}, r.stdout


def near(a, b, tol):
    return a is not None and abs(a - b) <= tol


with tempfile.TemporaryDirectory(prefix="spoutdem-regime-") as tmp:
    cases = {
        "fixed": (fixed, white(0.6, 0.005), {}),
        "spouting": (spouting, white(0.75, 0.01), {}),
        "spout-fluid": (spout_fluid, white(0.97, 0.03), {}),
        "jet": (jet_fluid, white(1.0, 0.05), {}),
        "bubbling": (bubbling, white(1.0, 0.06), {}),
        "slugging": (slugging, sine(0.9, 0.25, 4.0), {"psd_dt": 0.05, "gas_dt": 0.02}),
        "lifted": (lifted, sine(0.9, 0.2, 6.0), {}),
        "eruption": (eruption, lambda t, rng: 0.8 + 0.8 * math.exp(-((t - 0.6) / 0.1) ** 2), {}),
    }
    res = {}
    for i, (job, (layout, dp, kw)) in enumerate(cases.items()):
        root = os.path.join(tmp, job)
        run = write_run(root, job, layout, dp, seed=i + 1, **kw)
        res[job], out = run_tool(run, "--plot", os.path.join(tmp, job + ".png"))
        print(f"{job}: {res[job]['regime']}  " + (res[job].get("decision") or [""])[-1])
    ev = {k: r["evidence"] for k, r in res.items()}

    # The shape the dashboard reads, and the numbers every case shares.
    for job, r in res.items():
        check(set(("regime", "evidence", "rules", "window_s")) <= set(r), f"{job}: keys {sorted(r)}")
        check(r["regime"] in rg.REGIMES, f"{job}: regime {r['regime']}")
        check(near(r["window_s"][0], 0.2, 1e-9) and near(r["window_s"][1], T_END, 1e-9),
              f"{job}: window {r['window_s']}")
        check(r["rules"] == rg.RULES, f"{job}: rules")
        check(all(v is None or isinstance(v, (int, float)) for v in r["evidence"].values()),
              f"{job}: evidence not all numbers: {r['evidence']}")
        e = r["evidence"]
        check(near(e["buoyant_weight_per_area_Pa"], WA, 1e-9 * WA),
              f"{job}: W/A {e['buoyant_weight_per_area_Pa']} != {WA}")
        check(r["sources"]["static_height"].startswith("first settled snapshot"),
              f"{job}: {r['sources']['static_height']}")
        check(near(e["static_height_m"], H0, 0.002), f"{job}: static height {e['static_height_m']}")
        check(e["snapshots"] == 41, f"{job}: {e['snapshots']} snapshots")
        check(os.path.exists(os.path.join(tmp, job + ".png")), f"{job}: no plot")

    want = {"fixed": "fixed_bed", "spouting": "spouting", "spout-fluid": "spout_fluidization",
            "jet": "jet_in_fluidized_bed", "bubbling": "bubbling", "slugging": "slugging", "lifted": "slugging",
            "eruption": "not_enough_data"}
    for job, w in want.items():
        check(res[job]["regime"] == w, f"{job}: {res[job]['regime']}, want {w}: {res[job].get('decision')}")

    e = ev["fixed"]
    check(near(e["dp_mean_over_weight"], 0.6, 0.005) and e["dp_sd_over_mean"] < 0.02,
          f"fixed: dp {e['dp_mean_over_weight']}")
    check(near(e["expansion_ratio"], 1.0, 0.03) and e["annulus_vz_sd_m_s"] < 0.005, f"fixed: {e['expansion_ratio']}")
    check(e["spout_channel_share"] == 0.0 and e["full_width_void_share"] == 0.0, "fixed: channel or voids")
    check(res["fixed"]["sources"]["dp"] == "catalogue psd_samples" and e["dp_samples"] == 81,
          f"fixed: {res['fixed']['sources']} {e['dp_samples']}")
    check(near(e["dp_nyquist_Hz"], 50.0, 1e-6), f"fixed: Nyquist {e['dp_nyquist_Hz']}")
    e = ev["spouting"]
    check(e["spout_channel_share"] == 1.0 and near(e["column_mean_vz_m_s"], 1.5, 0.05),
          f"spouting: {e['column_mean_vz_m_s']}")
    check(near(e["annulus_mean_vz_m_s"], -0.01, 0.002) and e["annulus_vz_sd_m_s"] < 0.01, "spouting: annulus velocity")
    check(near(e["expansion_ratio"], H_SPOUTING / H0, 0.04) and e["expansion_ratio"] > 1.1
          and near(e["dp_mean_over_weight"], 0.75, 0.01), f"spouting: expansion {e['expansion_ratio']}, dp")
    prof = res["spouting"]["profiles"]
    check(all(c < 0.5 * a for c, a in zip(prof["column_solids_fraction"], prof["annulus_solids_fraction"])),
          "spouting: bands")
    e = ev["spout-fluid"]
    check(e["spout_channel_share"] == 1.0 and near(e["expansion_ratio"], H_SPOUT_FLUID / H0, 0.05),
          f"spout-fluid: {e['expansion_ratio']}")
    check(near(e["annulus_vz_sd_m_s"], 0.03, 0.005) and near(e["dp_mean_over_weight"], 0.97, 0.02),
          "spout-fluid: annulus")
    check(near(e["annulus_solids_fraction_over_static"], 0.5 / 0.6, 0.02), "spout-fluid: dilation")
    for job in ("fixed", "spouting"):
        check(near(ev[job]["annulus_solids_fraction_over_static"], 1.0, 0.03), f"{job}: dilation")
    for job in ("jet", "bubbling"):
        check(ev[job]["annulus_solids_fraction_over_static"] < 0.85, f"{job}: dilation")
    e = ev["jet"]
    check(e["spout_channel_share"] == 0.0 and e["jet_or_spout_channel_share"] == 1.0,
          f"jet: {e['spout_channel_share']}")
    check(near(e["channel_penetration_mean"], 0.4, 1e-9), f"jet: penetration {e['channel_penetration_mean']}")
    e = ev["bubbling"]
    check(e["jet_or_spout_channel_share"] < 0.5 and e["full_width_void_share"] == 0.0, "bubbling: channel or voids")
    check(near(e["expansion_ratio"], 1.25, 0.04) and e["annulus_vz_sd_m_s"] > 0.15, "bubbling: expansion, agitation")
    e = ev["slugging"]
    cad = res["slugging"]["sources"]["dp_cadence"]
    check(res["slugging"]["sources"]["dp"] == "gas snapshots" and near(e["dp_sample_interval_s"], 0.02, 1e-9),
          f"slugging: {res['slugging']['sources']}")
    check(near(cad["catalogue_psd_samples_interval_s"], 0.05, 1e-9) and cad["catalogue_psd_samples_samples"] == 17
          and cad["gas_snapshots_samples"] == 41, f"slugging: {cad}")
    check(near(e["dp_nyquist_Hz"], 25.0, 1e-6) and near(e["dp_dominant_frequency_Hz"], 4.0, 0.7), "slugging: frequency")
    check(near(e["dp_peak_amplitude_over_weight"], 0.25, 0.05) and e["dp_oscillation_cycles"] >= 3,
          "slugging: amplitude")
    check(near(e["full_width_void_share"], 0.5, 0.03), f"slugging: voids {e['full_width_void_share']}")
    e = ev["lifted"]
    check(e["full_width_void_share"] == 0.0 and near(e["solids_above_dense_bed_share"], 0.35, 0.05),
          f"lifted: voids {e['full_width_void_share']}, above {e['solids_above_dense_bed_share']}")
    check(near(e["dense_bed_height_m"], H_LIFTED, 0.011) and e["bed_height_m"] > 0.15,
          f"lifted: dense bed {e['dense_bed_height_m']}, 95th percentile {e['bed_height_m']}")
    for job in ("fixed", "spouting", "spout-fluid", "jet", "bubbling"):
        check(ev[job]["solids_above_dense_bed_share"] < 0.1, f"{job}: above the dense bed")
    e = ev["eruption"]
    check(e["dp_oscillation_cycles"] == 1 and res["eruption"]["decision"][-1].startswith("2a:"), "eruption: 2a")

    # not_enough_data for a short window, on the fixed bed's folder (--json elsewhere).
    r, _ = run_tool(os.path.join(tmp, "fixed", "runs", "fixed"), "--from", "0.9", "--to", "1.0",
                    "--json", os.path.join(tmp, "short.json"))
    check(r["regime"] == "not_enough_data" and r["decision"][-1].startswith("1:"), f"short window: {r.get('decision')}")
    check(r["window_s"] == [0.9, 1.0] and r["evidence"]["snapshots"] == 6, f"short window: {r['window_s']}")
    # --static-height-m is taken as given.
    r, _ = run_tool(os.path.join(tmp, "spouting", "runs", "spouting"), "--static-height-m", "0.04",
                    "--json", os.path.join(tmp, "h.json"))
    check(r["sources"]["static_height"] == "option"
          and near(r["evidence"]["expansion_ratio"], H_SPOUTING / 0.04, 0.05),
          f"option: {r['evidence']['expansion_ratio']}")
    # The slugging case sampled at the catalogue's 0.05 s only (no gas snapshots): Nyquist 10 Hz.
    run = os.path.join(tmp, "slugging", "runs", "slugging")
    for f in os.listdir(os.path.join(run, "snapshots")):
        if f.startswith("gas_"):
            os.remove(os.path.join(run, "snapshots", f))
    r, _ = run_tool(run, "--json", os.path.join(tmp, "coarse.json"))
    e = r["evidence"]
    check(r["sources"]["dp"] == "catalogue psd_samples" and near(e["dp_nyquist_Hz"], 10.0, 1e-6),
          f"coarse: {r['sources']}")
    check(near(e["dp_dominant_frequency_Hz"], 4.0, 0.7) and r["regime"] == "slugging", f"coarse: {r['regime']}")
    check(e["dp_nyquist_covers_slug_band"] and ev["fixed"]["dp_nyquist_covers_slug_band"], "coarse: slug band")
    # At 0.1 s (Nyquist 5 Hz) the evidence and a note say the trace cannot show the slug band.
    r, _ = run_tool(write_run(os.path.join(tmp, "coarser"), "coarser", fixed, white(0.6, 0.005), psd_dt=0.1),
                    "--from", "0.0", "--json", os.path.join(tmp, "coarser.json"))
    check(r["evidence"]["dp_nyquist_covers_slug_band"] is False and near(r["evidence"]["dp_nyquist_Hz"], 5.0, 1e-6)
          and any("Nyquist" in n for n in r["notes"]), f"coarser: {r['evidence'].get('dp_nyquist_Hz')} {r['notes']}")

    # -----------------------------------------------------------------------------------------
    # 3. Two short real runs of jobs/bubbling-bed.json made small (a 0.03 x 0.015 x 0.2 m column
    # of 2 mm beads, no spout slot): at its 2.5 m/s (2.3 U_mf), and at 0.3 m/s (0.3 U_mf).
    def real_run(name, sets):
        root = os.path.join(tmp, name)
        cmd = [binary, "run", os.path.join(repo, "jobs", "bubbling-bed.json"), "--root", root]
        for s_ in ["/vessel/width_m=0.03", "/gas/grid/nx=6", "/vessel/height_m=0.2", "/gas/grid/nz=40",
                   "/gas/ramp_time_s=0.05", "/output/psd_sample_interval_s=0.01",
                   "/output/snapshot_interval_s=0.01", "/numerics/threads=1"] + sets:
            cmd += ["--set", s_]
        r = subprocess.run(cmd, capture_output=True, text=True)
        check(r.returncode == 0, f"{name} run failed: " + r.stdout[-2000:] + r.stderr[-2000:])
        run = os.path.join(root, "runs", "bubbling-bed")
        res_real, out = run_tool(run)
        print(f"real run {name}:\n" + out)
        e = res_real["evidence"]
        check(set(("regime", "evidence", "rules", "window_s")) <= set(res_real), f"{name}: keys")
        m = json.load(open(os.path.join(run, "manifest.json")))
        t0, t1 = res_real["window_s"]
        check(near(t0, m["gas"]["start_time_s"] + m["gas"]["ramp_time_s"] + 0.1, 1e-9), f"{name}: window {t0}")
        # Independent numbers: Delta p and W/A by SQL, the mass from the checkpoint, the bed
        # height (no slot: the 95th percentile of every particle's z) from the snapshots.
        db = sqlite3.connect(os.path.join(root, "catalog.sqlite"))
        rho_g = m["gas"]["density_kg_m3"]
        head = rho_g * 9.81 * (m["vessel"]["height_m"] - 0.5 * m["vessel"]["height_m"] / m["gas"]["grid"]["nz"])
        n, dp, mass = db.execute("SELECT count(*), avg(bed_pressure_drop_Pa), avg(total_mass_kg) FROM psd_samples "
                                 "WHERE job_id = 'bubbling-bed' AND time_s BETWEEN ? AND ?",
                                 (t0 - 1e-9, t1 + 1e-9)).fetchone()
        db.close()
        wa = mass * 9.81 * (1 - rho_g / m["particles"]["density_kg_m3"]) / (0.03 * 0.015)
        check(e["dp_samples"] == n and near(e["dp_mean_Pa"], dp - head, 1e-6 * dp),
              f"{name}: dp {e['dp_mean_Pa']} {dp - head}")
        check(near(e["buoyant_weight_per_area_Pa"], wa, 1e-9 * wa),
              f"{name}: W/A {e['buoyant_weight_per_area_Pa']} {wa}")
        ck = sorted(os.listdir(os.path.join(run, "checkpoints")))[-1]
        with h5py.File(os.path.join(run, "checkpoints", ck), "r") as h:
            ck_mass = float(h["particles/mass_kg"][:].sum())
        check(near(ck_mass, mass, 1e-9 * mass), f"{name}: checkpoint mass {ck_mass} {mass}")
        hs = []
        for k in range(1000):
            f = os.path.join(run, "snapshots", f"particles_{k:06d}.h5")
            if not os.path.exists(f):
                break
            with h5py.File(f, "r") as h:
                if t0 - 1e-9 <= h.attrs["time_s"] <= t1 + 1e-9:
                    hs.append(np.percentile(h["position_m"][:, 2], 95))
        check(len(hs) == e["snapshots"] and near(e["bed_height_m"], float(np.mean(hs)), 1e-12),
              f"{name}: bed height {e['bed_height_m']} {np.mean(hs) if hs else None}, {len(hs)} snapshots")
        r, _ = run_tool(run, "--from", "0.25", "--to", "0.35", "--json", os.path.join(tmp, name + "-short.json"))
        check(r["regime"] == "not_enough_data", f"{name}, 0.1 s window: {r['regime']}")
        return res_real

    if not os.path.exists(binary):
        check(False, f"no binary {binary}")
    else:
        # 2.3 U_mf: fluidized; the start-up throws the bed up as a plug and the window holds a few
        # decaying eruptions, so not_enough_data by 2a or a fluidized class, never a spout class
        # (there is no slot) nor fixed_bed.
        r = real_run("fluidized", ["/run/end_time_s=0.8", "/particles/count=1500",
                                   "/particles/insertion/region/max_m=[0.03,0.015,0.1]",
                                   "/output/checkpoint_interval_s=0.4"])
        check(r["regime"] in ("bubbling", "slugging", "not_enough_data"), f"fluidized: {r['regime']}")
        if r["regime"] == "not_enough_data":
            check(r["decision"][-1].startswith("2a:"), f"fluidized: {r['decision']}")
        e = r["evidence"]
        check(e["expansion_ratio"] > 1.1 and e["annulus_vz_sd_m_s"] > 0.05, f"fluidized: not fluidized, {e}")
        check(e["annulus_solids_fraction_over_static"] < 0.9, f"fluidized: not dilated, {e}")
        # 0.3 U_mf: the bed settles and stays: fixed_bed, Delta p below W/A, no expansion.
        r = real_run("fixed", ["/run/end_time_s=0.45", "/particles/count=600", "/gas/background_velocity_m_s=0.3",
                               "/particles/insertion/region/max_m=[0.03,0.015,0.04]",
                               "/output/checkpoint_interval_s=0.45"])
        e = r["evidence"]
        check(r["regime"] == "fixed_bed", f"fixed: {r['regime']} {r['decision']}")
        check(e["dp_mean_over_weight"] < 0.9 and abs(e["expansion_ratio"] - 1) < 0.05
              and r["sources"]["static_height"].startswith("first settled snapshot"), f"fixed: {e}")

if failures:
    print(f"{len(failures)} failure(s)")
    sys.exit(1)
print("regime: all checks passed")
