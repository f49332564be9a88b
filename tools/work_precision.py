#!/usr/bin/python3
"""Work-precision study: the error of each scene's key observable against the wall time
it costs, as the numerical settings are swept one at a time from a base setting.

usage: tools/work_precision.py [--build DIR] [--root DIR] [--out DIR] [--scenes a,b,...] [--quick]
                               [--analyse-only]

  --root  where the runs go (default /var/tmp/spoutdem-wp); a run that finished is not run again,
          so the study can be interrupted and started again and goes on where it stopped (a run
          left unfinished is started afresh, so that its wall time is the time of one clean run);
  --out   where the report goes: README.md (the tables), results.json (every run: its settings,
          observables, errors and wall time) and one PNG per scene (error against wall time,
          log-log, one line per swept setting; default docs/work-precision);
  --analyse-only  report on the runs that finished, run nothing;
  --quick a reduced sweep (the settling sphere's flow step, three values, and the TC threshold of
          the cooling gas) for the test suite.

Each scene has a known answer, or, where none exists (the capture rate in a bed, the spout bed),
a reference run at settings finer than every swept value; the error is |observable / answer - 1|.
Where the method has an order (the flow step, the run length of a statistical average) the
observed order is the least-squares slope of log error against log setting over the points above
the error floor; where it has not (the grid of a CFD-DEM coupling, whose cells must stay larger
than the particles; the kernel), the table says so. The scenes, their answers and their
definitions are in docs/work-precision.md.
Needs Debian's python3-h5py and python3-numpy (python3-matplotlib for the plots)."""
import argparse
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

from spoutdem_analysis import Catalogue, RunFolder

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
G = 9.81

# ---------------------------------------------------------------------------------------------
# Independent answers (nothing here calls or copies src/: each formula from its paper).


def koch_hill_beta(eps_f, slip, d, mu, rho):
    """Koch & Hill (2001) as written by Beetstra et al. (2007) eq. 8-10: the interphase momentum
    transfer coefficient beta (kg m^-3 s^-1) of monodisperse spheres of diameter d."""
    eps_f = np.asarray(eps_f, dtype=float)
    p = 1.0 - eps_f
    re = eps_f * rho * np.abs(slip) * d / mu
    pl = np.maximum(p, 1e-300)
    dilute = (1 + 3 * np.sqrt(p / 2) + (135 / 64) * p * np.log(pl) + 16.14 * p) / (
        1 + 0.681 * p - 8.48 * p ** 2 + 8.16 * p ** 3)
    f0 = np.where(p < 0.4, dilute, 10 * p / eps_f ** 3)
    f3 = 0.0673 + 0.212 * p + 0.0232 / eps_f ** 5
    return 18 * mu * eps_f ** 2 * p / d ** 2 * (f0 + 0.5 * f3 * re)


def settling_reference(t_end, d=0.0025, rho_p=2505.0, rho_f=1.2, mu=1.8e-5):
    """A sphere released at rest in still air: m dv/dt = -(rho_p - rho_f) V g - 3 pi mu d F v,
    F = 1 + Re F3(0)/2 (Koch-Hill's dilute limit, Re = rho_f |v| d / mu), RK4 at 1e-5 s."""
    vol = math.pi / 6 * d ** 3
    m = rho_p * vol

    def a(v):
        re = rho_f * abs(v) * d / mu
        return -(rho_p - rho_f) * vol * G / m - 3 * math.pi * mu * d * (1 + 0.5 * (0.0673 + 0.0232) * re) * v / m

    v, h = 0.0, 1e-5
    for _ in range(int(round(t_end / h))):
        k1 = a(v)
        k2 = a(v + 0.5 * h * k1)
        k3 = a(v + 0.5 * h * k2)
        k4 = a(v + h * k3)
        v += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return v


def carnahan_starling(phi):
    return (1 + phi + phi ** 2 - phi ** 3) / (1 - phi) ** 3


def u_mf_koch_hill(eps_f, d, mu, rho, rho_p):
    """Superficial velocity at which the Koch-Hill drag of a packed bed of voidage eps_f carries
    its buoyant weight: beta U / eps_f^2 = (1 - eps_f)(rho_p - rho) g, by bisection."""
    weight = (1 - eps_f) * (rho_p - rho) * G
    lo, hi = 0.0, 50.0
    for _ in range(200):
        u = 0.5 * (lo + hi)
        if koch_hill_beta(eps_f, u / eps_f, d, mu, rho) * u / eps_f ** 2 > weight:
            hi = u
        else:
            lo = u
    return 0.5 * (lo + hi)


def slab_solid_volume(z, r, edges):
    """Exact solid volume of spheres (centres z, radii r) in each slab [edges[k], edges[k+1]]:
    the integral of pi (r^2 - (s - z)^2) over the part of the slab the sphere spans."""
    out = np.zeros(len(edges) - 1)
    for zc, rc in zip(z, r):
        lo = np.clip(edges[:-1], zc - rc, zc + rc) - zc
        hi = np.clip(edges[1:], zc - rc, zc + rc) - zc
        out += math.pi * (rc * rc * (hi - lo) - (hi ** 3 - lo ** 3) / 3)
    return out


# ---------------------------------------------------------------------------------------------
# Reading a run.


def checkpoints(run):
    return RunFolder(run).checkpoint_files()


def sim_scalar(h, name):
    if "sim" in h and name in h["sim"]:
        return h["sim"][name][()]
    return h.attrs[name]


def psd_rows(root, run_id):
    with Catalogue(root) as c:
        return c.execute(
            "SELECT time_s, bed_pressure_drop_Pa, total_mass_kg FROM psd_samples WHERE job_id = ? "
            "ORDER BY sample_index", (run_id,)).fetchall()


def liquid_rows(root, run_id):
    with Catalogue(root) as c:
        return c.execute(
            "SELECT time_s, droplets_injected, droplets_merged, merged_kg FROM liquid_balance "
            "WHERE job_id = ? ORDER BY sample_index", (run_id,)).fetchall()


def manifest_of(run):
    return json.load(open(os.path.join(run, "manifest.json")))


def buoyant_weight_per_area(m, total_mass):
    return total_mass * G * (1 - m["gas"]["density_kg_m3"] / m["particles"]["density_kg_m3"]) / (
        m["vessel"]["width_m"] * m["vessel"]["depth_m"])


def gas_head(m):
    lz, nz = m["vessel"]["height_m"], m["gas"]["grid"]["nz"]
    return m["gas"]["density_kg_m3"] * G * (lz - 0.5 * lz / nz)


def block_mean(x, blocks=5):
    """Mean and its standard error from the spread of `blocks` consecutive block means (the
    samples of a fluidized bed are correlated; blocks longer than the correlation time are not)."""
    x = np.asarray(x, dtype=float)
    if len(x) < blocks:
        return float(x.mean()), float("nan")
    b = np.array([c.mean() for c in np.array_split(x, blocks)])
    return float(x.mean()), float(b.std(ddof=1) / math.sqrt(blocks))


# ---------------------------------------------------------------------------------------------
# Observables of each scene: f(root, run_id, run_dir) -> {name: value}.


def obs_settling(root, rid, run):
    with h5py.File(checkpoints(run)[-1], "r") as h:
        return {"v_end": float(h["particles/velocity_m_s"][0][2])}


def buoyant_weight_above(m, h, z0):
    """Buoyant weight per floor area of the solids above z0 (exact spherical caps): what the
    catalogue's bed pressure drop, taken at the bottom cell layer's centres z0 = h_z/2, carries."""
    z, d = h["particles/position_m"][:, 2], h["particles/diameter_m"][:]
    rho_p = h["particles/mass_kg"][:] / (math.pi / 6 * d ** 3)
    frac = np.array([slab_solid_volume([zc], [0.5 * dc], np.array([z0, zc + dc]))[0] for zc, dc in zip(z, d)])
    frac /= math.pi / 6 * d ** 3
    w = (frac * h["particles/mass_kg"][:] * (1 - m["gas"]["density_kg_m3"] / rho_p)).sum() * G
    return float(w / (m["vessel"]["width_m"] * m["vessel"]["depth_m"]))


def obs_fluidized(root, rid, run):
    """Time-averaged bed pressure drop over the window FLUID_FROM to the end, against the buoyant
    weight per area of the solids above the bottom cell centres (the span the catalogue's
    pressure drop covers; averaged over the window's checkpoints) plus the rate of change of the
    solids' vertical momentum per area over the window (a shallow bed's slow oscillation leaves
    it nonzero over a finite window: dp A = W + dP/dt, up to the floor's contact impulses)."""
    m = manifest_of(run)
    rows = [r for r in psd_rows(root, rid) if r[0] >= FLUID_FROM - 1e-12]
    hz = m["vessel"]["height_m"] / m["gas"]["grid"]["nz"]
    area = m["vessel"]["width_m"] * m["vessel"]["depth_m"]
    ws, mom = [], []
    for f in checkpoints(run):
        with h5py.File(f, "r") as h:
            t = float(sim_scalar(h, "time_s"))
            if t >= FLUID_FROM - 1e-12:
                ws.append(buoyant_weight_above(m, h, 0.5 * hz))
                mom.append((t, float((h["particles/mass_kg"][:] * h["particles/velocity_m_s"][:, 2]).sum())))
    w = float(np.mean(ws))
    rate = (mom[-1][1] - mom[0][1]) / (mom[-1][0] - mom[0][0]) / area
    dp = [r[1] - gas_head(m) for r in rows]
    mean, se = block_mean(dp)
    return {"dp_over_weight_and_inertia": mean / (w + rate), "dp_over_weight": mean / w,
            "dp_se_over_weight": se / w, "inertia_over_weight": rate / w,
            "weight_above_over_total": w / buoyant_weight_per_area(m, rows[-1][2])}


FLUID_FROM = 0.2


def obs_fixed_bed(root, rid, run):
    """Pressure gradient inside a bed at rest against the drag law at the bed's solid fraction.
    Inside: the cell centres between 2 d above the floor and 2 d below the bed top (the 95th
    percentile of the particle centres), away from the wall layering of the floor and the loose
    surface, where the drag law of a homogeneous bed holds; measured: the least-squares slope of
    the cross-section mean pressure at those centres, less the gas's hydrostatic rho_g g; answer:
    Koch-Hill at the solid fraction of the same span, computed exactly from the particles (the
    solid volume between the first and the last centre used, spherical caps included)."""
    m = manifest_of(run)
    gas, gr = m["gas"], m["gas"]["grid"]
    lz = m["vessel"]["height_m"]
    hz = lz / gr["nz"]
    with h5py.File(checkpoints(run)[-1], "r") as h:
        z = h["particles/position_m"][:, 2]
        d = h["particles/diameter_m"][:]
        speed = float(np.sqrt((h["particles/velocity_m_s"][:] ** 2).sum(axis=1)).max())
        p = h["gas/p_Pa"][:].reshape(gr["nz"] + 4, gr["ny"] + 4, gr["nx"] + 4)[2:-2, 2:-2, 2:-2].mean(axis=(1, 2))
    dm = float(d.mean())
    top = float(np.percentile(z, 95))
    zc = (np.arange(gr["nz"]) + 0.5) * hz
    inside = np.nonzero((zc >= 2 * dm) & (zc <= top - 2 * dm))[0]
    if len(inside) < 2:
        return {"dp_over_drag_law": float("nan"), "centres_inside": int(len(inside)), "max_speed_m_s": speed}
    slope = np.polyfit(zc[inside], p[inside], 1)[0]
    measured = -slope - gas["density_kg_m3"] * G
    z0, z1 = zc[inside[0]], zc[inside[-1]]
    area = m["vessel"]["width_m"] * m["vessel"]["depth_m"]
    eps = 1 - slab_solid_volume(z, 0.5 * d, np.array([z0, z1]))[0] / (area * (z1 - z0))
    u = gas["background_velocity_m_s"]
    predicted = float(koch_hill_beta(eps, u / eps, dm, gas["viscosity_Pa_s"], gas["density_kg_m3"]) * u / eps ** 2)
    return {"dp_over_drag_law": measured / predicted, "gradient_Pa_m": float(measured),
            "drag_law_Pa_m": predicted, "eps_f": float(eps), "centres_inside": int(len(inside)),
            "max_speed_m_s": speed}


def obs_umf(root, rid, run):
    """U at which the pressure drop first reaches the buoyant weight per area of the solids above
    the bottom cell centres (linear
    interpolation between samples) against the closed form for the packed bed's voidage (mean
    mapped eps_f of the cell rows fully inside the bed, read at U ~ 0.3 of the final velocity)."""
    m = manifest_of(run)
    gas = m["gas"]
    umax, ramp, t0 = gas["background_velocity_m_s"], gas["ramp_time_s"], gas["start_time_s"]
    rows = psd_rows(root, rid)
    gr = gas["grid"]
    ck = min(checkpoints(run), key=lambda f: abs(sim_time(f) - (t0 + 0.3 * ramp)))
    with h5py.File(ck, "r") as h:
        w = buoyant_weight_above(m, h, 0.5 * m["vessel"]["height_m"] / gr["nz"])
        e = h["gas/eps_f_prev"][:].reshape(gr["nz"] + 4, gr["ny"] + 4, gr["nx"] + 4)[2:-2, 2:-2, 2:-2]

    def u_of(t):
        return umax * min(max(t - t0, 0.0) / ramp, 1.0)
    ratio = [((r[1] - gas_head(m)) / w, u_of(r[0])) for r in rows if r[0] > t0]
    u_cross = float("nan")
    for (r0, u0), (r1, u1) in zip(ratio, ratio[1:]):
        if r0 < 1.0 <= r1:
            u_cross = u0 + (1.0 - r0) / (r1 - r0) * (u1 - u0)
            break
    rows_eps = e.mean(axis=(1, 2))
    top = int(np.argmax(rows_eps > 0.9)) if (rows_eps > 0.9).any() else len(rows_eps)
    eps_bed = float(rows_eps[1:max(2, top - 2)].mean())
    d = m["particles"]["size_distribution"]["diameter_m"]
    mu, rho = gas["viscosity_Pa_s"], gas["density_kg_m3"]
    umf = u_mf_koch_hill(eps_bed, d, mu, rho, m["particles"]["density_kg_m3"])
    # The layered bed: the U at which the drag law over the packed bed's own voidage profile
    # (each span between cell centres at the mean of its two cells' eps_f, from the bottom cell
    # centre up) carries the buoyant weight above the bottom cell centre.
    hz = m["vessel"]["height_m"] / gr["nz"]
    faces = np.minimum(0.5 * (rows_eps[1:] + rows_eps[:-1]), 1 - 1e-12)
    lo, hi = 0.0, 50.0
    for _ in range(200):
        u = 0.5 * (lo + hi)
        if float((koch_hill_beta(faces, u / faces, d, mu, rho) * u / faces ** 2 * hz).sum()) > w:
            hi = u
        else:
            lo = u
    layered = 0.5 * (lo + hi)
    return {"umf_over_layered": u_cross / layered, "umf_over_uniform": u_cross / umf,
            "umf_m_s": u_cross, "layered_m_s": layered, "uniform_m_s": umf, "eps_bed": eps_bed}


def sim_time(f):
    with h5py.File(f, "r") as h:
        return float(sim_scalar(h, "time_s"))


def obs_capture(root, rid, run):
    """Where the liquid lands: the mean height of the captures (growth events) and the fraction of
    the injected droplets captured, from the catalogue."""
    rows = liquid_rows(root, rid)
    t, inj, merged, _ = rows[-1]
    with Catalogue(root) as c:
        zmean, n, wetted = c.execute("SELECT avg(z_m), count(*), count(DISTINCT particle_id) FROM "
                                     "growth_events WHERE job_id = ?", (rid,)).fetchone()
    return {"capture_height_m": zmean, "captured_fraction": merged / inj, "droplets_injected": inj,
            "particles_wetted": wetted}


def temperature(h):
    v = h["particles/velocity_m_s"][:]
    m = h["particles/mass_kg"][:]
    v = v - (m[:, None] * v).sum(axis=0) / m.sum()
    return float((m * (v ** 2).sum(axis=1)).sum() / (3 * len(m)))  # kT per sphere (J)


def obs_haff(root, rid, run):
    """Cooling per collision: the slope k of ln T against c = 2 (pair collisions) / N, which Haff's
    analysis of smooth spheres gives as (1 - e^2)/3 (docs/verification.md section 2)."""
    cs, lt = [], []
    for f in checkpoints(run):
        with h5py.File(f, "r") as h:
            n = len(h["particles/mass_kg"])
            cs.append(2.0 * float(sim_scalar(h, "pair_collisions")) / n)
            lt.append(math.log(temperature(h)))
    k = -np.polyfit(cs, lt, 1)[0]
    return {"cooling_per_collision": float(k), "collisions_per_sphere": cs[-1]}


def obs_pressure(root, rid, run):
    """Compressibility of the elastic gas from its collision rate: Z = 1 + (sigma N_c / (3 N t))
    sqrt(pi m / kT), the collision virial with the flux-weighted mean normal speed sqrt(pi kT/m)
    of colliding pairs; counted after a melt-in (the first checkpoint)."""
    cks = checkpoints(run)
    with h5py.File(cks[0], "r") as h:
        t0, c0 = float(sim_scalar(h, "time_s")), float(sim_scalar(h, "pair_collisions"))
    with h5py.File(cks[-1], "r") as h:
        t1, c1 = float(sim_scalar(h, "time_s")), float(sim_scalar(h, "pair_collisions"))
        kt = temperature(h)
        mass = float(h["particles/mass_kg"][0])
        sigma = float(h["particles/diameter_m"][0])
        n = len(h["particles/mass_kg"])
    z = 1 + sigma * (c1 - c0) / (3 * n * (t1 - t0)) * math.sqrt(math.pi * mass / kt)
    return {"Z": z, "collisions": c1 - c0}


def obs_spout(root, rid, run):
    """Bed height (95th percentile of z of the annulus, |x - x_s| > 2 w_s), fountain height (99th
    percentile of z in the central column |x - x_s| < w_s/2, less the bed height), both averaged
    over the snapshots of the window, and the growth per projected area (liquid merged in the
    window over the particles' mean projected area) - the definitions of tools/spout_bed_report.py."""
    m = manifest_of(run)
    v = m["vessel"]
    ws, xc = v["spout"]["width_m"], v["spout"].get("center_x_m", 0.5 * v["width_m"])
    t_from = m["run"]["end_time_s"] - SPOUT_WINDOW
    beds, fountains = [], []
    for f in RunFolder(run).particle_files():
        with h5py.File(f, "r") as h:
            if float(h.attrs["time_s"]) < t_from - 1e-9:
                continue
            x, z = h["position_m"][:, 0], h["position_m"][:, 2]
        bed = np.percentile(z[np.abs(x - xc) > 2 * ws], 95)
        beds.append(bed)
        fountains.append(np.percentile(z[np.abs(x - xc) < 0.5 * ws], 99) - bed)
    rows = liquid_rows(root, rid)
    merged0 = max((r for r in rows if r[0] <= t_from + 1e-9), key=lambda r: r[0])[3]
    with h5py.File(checkpoints(run)[-1], "r") as h:
        d = h["particles/diameter_m"][:]
    area = float((math.pi / 4 * d ** 2).sum())
    return {"bed_height_m": float(np.mean(beds)), "fountain_height_m": float(np.mean(fountains)),
            "growth_per_area_kg_m2": (rows[-1][3] - merged0) / area}


SPOUT_WINDOW = 0.1

# ---------------------------------------------------------------------------------------------
# The scenes. base: a manifest of the repository; sets: the overrides that make the scene;
# observable: the key quantity and its answer (a number, or None: the reference run's value);
# sweeps: (name, pointer(s), values, order?) swept one at a time from the base setting.

HAFF = {
    "id": "haff", "description": "Work-precision scene: homogeneous cooling of 4096 smooth inelastic "
    "spheres (e = 0.9, 2.5 mm) in a periodic cube at solid fraction 0.1, no gravity, no gas.",
    "run": {"end_time_s": 0.05, "seed": 11}, "gravity_m_s2": [0.0, 0.0, 0.0],
    "vessel": {"width_m": 0.0699, "depth_m": 0.0699, "height_m": 0.0699,
               "periodic": {"x": True, "y": True, "z": True}},
    "particles": {"count": 4096, "density_kg_m3": 2500.0,
                  "size_distribution": {"kind": "mono", "diameter_m": 0.0025},
                  "insertion": {"region": {"min_m": [0, 0, 0], "max_m": [0.0699, 0.0699, 0.0699]},
                                "gap_fraction": 0.74, "velocity_sd_m_s": 1.0}},
    "collisions": {"particle_particle": True,
                   "particle": {"restitution": 0.9, "tangential_restitution": -1.0, "friction": 0.0}},
    "numerics": {"flow_dt_s": 1e-3},
    "output": {"checkpoint_interval_s": 0.003, "keep_checkpoints": 100},
}

SPOUT_SETS = {
    "/run/end_time_s": 0.45, "/particles/count": 6000,
    "/particles/insertion/region/max_m": [0.154, 0.014, 0.12],
    "/gas/ramp_time_s": 0.2, "/spray/nozzles/0/start_time_s": 0.25,
    "/spray/nozzles/0/mass_rate_kg_s": 0.01,
    "/output/snapshot_interval_s": 0.01, "/output/psd_sample_interval_s": 0.01,
    "/output/checkpoint_interval_s": 0.45,
}

SCENES = [
    {
        "name": "settling", "title": "Settling sphere (2.5 mm glass in still air, v at 0.4 s)",
        "base": "jobs/settling.json", "sets": {}, "observe": obs_settling, "key": "v_end",
        "answer": lambda: settling_reference(0.4), "answer_text": "RK4 of the drag law (Koch-Hill dilute limit)",
        "sweeps": [
            ("flow step", ["/numerics/flow_dt_s"], [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4], "richardson"),
            ("cells across (5 mm ... 25 mm)", ["/gas/grid/nx", "/gas/grid/ny", "/gas/grid/nz"],
             [[2, 2, 40], [5, 5, 100], [10, 10, 200]], None),
            ("mapping kernel", ["/gas/mapping_kernel"], ["trilinear", "cube", "smooth"], None),
            ("smooth kernel width (cells)", ["/gas/mapping_width_cells"], [2.0, 3.0, 5.0], None),
        ],
        "quick": [("flow step", ["/numerics/flow_dt_s"], [2e-3, 1e-3, 5e-4, 2.5e-4], "richardson")],
    },
    {
        "name": "fixed-bed-periodic",
        "title": "Fixed bed, periodic across (4000 beads of 2 mm at 0.6 m/s, about half of U_mf)",
        "base": "tests/data/sim/fluidized_deep.json",
        "sets": {"/gas/background_velocity_m_s": 0.6, "/run/end_time_s": 0.4,
                 "/vessel/periodic": {"x": True, "y": True}, "/output/psd_sample_interval_s": 0.01},
        "observe": obs_fixed_bed, "key": "dp_over_drag_law", "answer": lambda: 1.0,
        "answer_text": "Koch-Hill at the exact solid fraction of the bed's interior",
        "sweeps": [
            ("cells (4x2x20, 8x4x40, 12x6x60)", ["/gas/grid/nx", "/gas/grid/ny", "/gas/grid/nz"],
             [[4, 2, 20], [8, 4, 40], [12, 6, 60]], None),
            ("mapping kernel", ["/gas/mapping_kernel"], ["trilinear", "cube", "smooth"], None),
            ("smooth kernel width (cells)", ["/gas/mapping_kernel", "/gas/mapping_width_cells"],
             [["smooth", 2.0], ["smooth", 3.0], ["smooth", 5.0]], None),
            ("flow step", ["/numerics/flow_dt_s"], [2e-4, 1e-4, 5e-5], None),
        ],
    },
    {
        "name": "fixed-bed",
        "title": "Fixed bed between walls (the same bed in its 40 x 20 mm vessel, free-slip gas walls)",
        "base": "tests/data/sim/fluidized_deep.json",
        "sets": {"/gas/background_velocity_m_s": 0.6, "/run/end_time_s": 0.4,
                 "/output/psd_sample_interval_s": 0.01},
        "observe": obs_fixed_bed, "key": "dp_over_drag_law", "answer": lambda: 1.0,
        "answer_text": "Koch-Hill at the exact solid fraction of the bed's interior",
        "sweeps": [
            ("cells (4x2x20, 8x4x40, 12x6x60)", ["/gas/grid/nx", "/gas/grid/ny", "/gas/grid/nz"],
             [[4, 2, 20], [8, 4, 40], [12, 6, 60]], None),
        ],
    },
    {
        "name": "fluidized", "title": "Fluidized bed pressure drop (4000 beads of 2 mm at 2 m/s)",
        "base": "tests/data/sim/fluidized_deep.json",
        "sets": {"/run/end_time_s": 1.5, "/output/psd_sample_interval_s": 0.005,
                 "/output/checkpoint_interval_s": 0.05, "/output/keep_checkpoints": 40},
        "observe": obs_fluidized, "key": "dp_over_weight_and_inertia", "answer": lambda: 1.0,
        "answer_text": "buoyant weight per area of the solids above the bottom cell centres plus "
        "the rate of change of their momentum (time average 0.2-1.5 s)",
        "sweeps": [
            ("flow step", ["/numerics/flow_dt_s"], [2e-4, 1e-4, 5e-5], None),
            ("cells (4x2x20, 8x4x40, 12x6x60)", ["/gas/grid/nx", "/gas/grid/ny", "/gas/grid/nz"],
             [[4, 2, 20], [8, 4, 40], [12, 6, 60]], None),
            ("mapping kernel", ["/gas/mapping_kernel"], ["trilinear", "cube", "smooth"], None),
        ],
    },
    {
        "name": "umf", "title": "U_mf by a ramp (4000 beads of 2 mm settled for 0.3 s, then 0 to 2 m/s)",
        "base": "tests/data/sim/fluidized_deep.json",
        "sets": {"/output/keep_checkpoints": 50, "/gas/start_time_s": 0.3},
        "observe": obs_umf, "key": "umf_over_uniform", "keys": ["umf_over_uniform", "umf_over_layered"],
        "answer": lambda: 1.0,
        "answer_text": "the closed-form Koch-Hill U_mf of the packed bed's interior voidage (uniform), and "
        "the U at which the Koch-Hill drag over its own voidage profile carries its buoyant weight (layered)",
        "sweeps": [
            ("ramp time", ["/gas/ramp_time_s", "/run/end_time_s", "/output/psd_sample_interval_s",
                           "/output/checkpoint_interval_s"],
             [[0.25, 0.55, 0.0025, 0.025], [0.5, 0.8, 0.005, 0.05], [1.0, 1.3, 0.01, 0.1]], None),
        ],
    },
    {
        "name": "capture", "title": "Capture in a sprayed bed (1500 beads, 235 um droplets at 1 g/s, "
        "a 45 degree cone from the middle of the bed)",
        "base": "tests/data/service/sprayed.json",
        "sets": {"/run/end_time_s": 0.2, "/spray/nozzles/0/position_m": [0.03, 0.01, 0.02],
                 "/spray/nozzles/0/cone_half_angle_deg": 45.0},
        "observe": obs_capture, "key": "capture_height_m", "keys": ["capture_height_m", "captured_fraction"],
        "answer": None,
        "reference": {"/spray/substep_radii": 0.125},
        "answer_text": "the run at sub-steps of 0.125 particle radii",
        "sweeps": [("droplet sub-step (particle radii)", ["/spray/substep_radii"], [4.0, 2.0, 1.0, 0.5, 0.25], None),
                   ("seed (the statistical floor)", ["/run/seed"], [4, 5], None)],
    },
    {
        "name": "haff", "title": "Homogeneous cooling (4096 spheres, e = 0.9, solid fraction 0.1)",
        "base": HAFF, "sets": {}, "observe": obs_haff, "key": "cooling_per_collision",
        "answer": lambda: (1 - 0.9 ** 2) / 3, "answer_text": "Haff: (1 - e^2)/3 per collision per sphere",
        "sweeps": [("TC threshold t_c (s)", ["/collisions/tc_s"], [1e-3, 3e-4, 1e-4, 1e-5, 1e-6, 0.0], None)],
        "quick": [("TC threshold t_c (s)", ["/collisions/tc_s"], [1e-3, 1e-4, 0.0], None)],
    },
    {
        "name": "pressure", "title": "Hard-sphere pressure (4096 elastic spheres, solid fraction 0.3)",
        "base": "jobs/elastic-gas.json",
        "sets": {"/output/keep_checkpoints": 100, "/output/checkpoint_interval_s": 0.0025},
        "observe": obs_pressure, "key": "Z", "answer": lambda: carnahan_starling(0.3),
        "answer_text": "Carnahan-Starling Z(0.3) = 3.974",
        "sweeps": [("run length (s)", ["/run/end_time_s"], [0.0075, 0.0125, 0.0225, 0.0425, 0.0825], "error")],
        # h = 1 / averaging time (the first checkpoint, at 2.5 ms, ends the melt-in): a
        # statistical error falls as h^(1/2).
        "h": lambda v: 1.0 / (v - 0.0025),
    },
    {
        "name": "spout", "title": "Sprayed spout bed (6000 beads of 2.5 mm, 0.45 s; window 0.35-0.45 s)",
        "base": "jobs/spout-bed-spray.json", "sets": SPOUT_SETS, "observe": obs_spout,
        "key": "bed_height_m", "keys": ["bed_height_m", "fountain_height_m", "growth_per_area_kg_m2"],
        "answer": None,
        "reference": {"/numerics/flow_dt_s": 2.5e-5, "/collisions/tc_s": 1e-6, "/spray/substep_radii": 0.5},
        "answer_text": "the run at flow step 2.5e-5 s, t_c 1e-6 s, sub-steps of 0.5 radii",
        "sweeps": [
            ("flow step", ["/numerics/flow_dt_s"], [1e-4, 5e-5], None),
            ("cells (20x3x133, 30x3x200)", ["/gas/grid/nx", "/gas/grid/nz"], [[20, 133], [30, 200]], None),
            ("mapping kernel", ["/gas/mapping_kernel"], ["trilinear", "smooth"], None),
            ("TC threshold t_c (s)", ["/collisions/tc_s"], [1e-4, 1e-5], None),
            ("droplet sub-step (particle radii)", ["/spray/substep_radii"], [2.0, 1.0], None),
            ("seed (the statistical floor)", ["/run/seed"], [7, 8], None),
        ],
    },
]

# ---------------------------------------------------------------------------------------------
# Running.


def scene_path(scene, root_base):
    base = scene["base"]
    if isinstance(base, dict):
        path = os.path.join(root_base, scene["name"], "scene.json")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        text = json.dumps(base, indent=1)
        if not os.path.exists(path) or open(path).read() != text:
            open(path, "w").write(text)
        return path, base["id"]
    path = os.path.join(REPO, base)
    return path, json.load(open(path))["id"]


def set_args(sets):
    out = []
    for k, v in sets.items():
        out += ["--set", f"{k}={json.dumps(v)}"]
    return out


def resolved_sha(exe, path, sets):
    """The SHA-256 of the resolved manifest (`spoutdem validate`): two override sets that make
    the same scene (a swept value equal to the base's) share one run."""
    r = subprocess.run([exe, "validate", path] + set_args(sets), capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{path} with {sets}: {r.stdout}{r.stderr}")
    for word in r.stdout.replace(")", " ").split():
        if len(word) >= 12 and all(c in "0123456789abcdef" for c in word):
            return word
    raise SystemExit(f"no manifest sha256 in: {r.stdout}")


def run_one(exe, scene, overrides, root_base, analyse_only=False):
    """Runs the scene with the overrides in its own root, keyed by the resolved manifest's hash
    (reused if a run of the same resolved manifest finished before); returns (root, run id, run
    folder, wall s), or None with analyse_only when it has not finished."""
    sets = dict(scene["sets"])
    sets.update(overrides)
    path, run_id = scene_path(scene, root_base)
    sha = resolved_sha(exe, path, sets)
    for done in glob.glob(os.path.join(root_base, scene["name"], "*", "work_precision.json")):
        rec = json.load(open(done))
        if "sha" not in rec:  # a record of an earlier version of this tool
            rec["sha"] = resolved_sha(exe, path, rec["sets"])
            json.dump(rec, open(done, "w"), indent=1)
        if rec["sha"] == sha:
            return os.path.dirname(done), rec["run_id"], rec["run_dir"], rec["wall_s"]
    if analyse_only:
        return None
    root = os.path.join(root_base, scene["name"], sha)
    shutil.rmtree(root, ignore_errors=True)
    os.makedirs(root)
    cmd = [exe, "run", path, "--root", root] + set_args(sets)
    print(f"[{scene['name']}] {' '.join(f'{k}={json.dumps(v)}' for k, v in overrides.items()) or 'base'}",
          flush=True)
    t0 = time.perf_counter()
    with open(os.path.join(root, "stdout.txt"), "w") as log:
        r = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed with exit {r.returncode}; see {root}/stdout.txt")
    run_dir = os.path.join(root, "runs", run_id)
    json.dump({"run_id": run_id, "run_dir": run_dir, "wall_s": wall, "sets": sets, "sha": sha},
              open(os.path.join(root, "work_precision.json"), "w"), indent=1)
    return root, run_id, run_dir, wall


def fit_order(hs, errs, floor):
    """Least-squares slope of log err against log h over the points above `floor`."""
    pts = [(math.log(h), math.log(e)) for h, e in zip(hs, errs) if e > floor and e > 0]
    if len(pts) < 2:
        return float("nan")
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def study(exe, root_base, scenes, quick, analyse_only=False):
    results = []
    for sc in scenes:
        keys = sc.get("keys", [sc["key"]])
        sweeps = sc.get("quick", sc["sweeps"]) if quick else sc["sweeps"]
        ref = None
        if sc["answer"] is None:
            r = run_one(exe, sc, sc["reference"], root_base, analyse_only)
            if r is None:
                continue
            ref_obs = sc["observe"](r[0], r[1], r[2])
            ref = {k: ref_obs[k] for k in keys}
            ref_wall = r[3]
        else:
            ref = {sc["key"]: sc["answer"]()}
            ref_wall = None
        entry = {"scene": sc["name"], "title": sc["title"], "answer_text": sc["answer_text"],
                 "answer": ref, "reference_wall_s": ref_wall, "sweeps": []}
        for name, pointers, values, ordered in sweeps:
            pts = []
            for v in values:
                vs = v if len(pointers) > 1 else [v]
                ov = dict(zip(pointers, vs))
                r = run_one(exe, sc, ov, root_base, analyse_only)
                if r is None:
                    continue
                root, rid, run, wall = r
                obs = sc["observe"](root, rid, run)
                err = {k: abs(obs[k] / ref[k] - 1.0) for k in ref}
                pts.append({"value": v, "overrides": ov, "wall_s": wall, "observables": obs, "error": err})
            if not pts:
                continue
            sw = {"name": name, "ordered": ordered, "points": pts}
            hfun = sc.get("h", lambda v: v)
            hs = [hfun(p["value"]) for p in pts]
            if ordered == "richardson":
                # Successive differences of the observable itself: the order of convergence to
                # the method's own limit, whatever offset the model leaves against the answer.
                q = [p["observables"][sc["key"]] for p in pts]
                sw["order"] = fit_order(hs[:-1], [abs(a - b) for a, b in zip(q, q[1:])], 0.0)
            elif ordered == "error":
                sw["order"] = fit_order(hs, [p["error"][sc["key"]] for p in pts], 0.0)
            entry["sweeps"].append(sw)
        results.append(entry)
    return results


# ---------------------------------------------------------------------------------------------
# Report.


def fmt_value(v):
    if isinstance(v, list):
        return " ".join(fmt_value(x) for x in v) if any(isinstance(x, str) for x in v) else \
            "x".join(f"{x:g}" for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def point_label(sweep_name, v):
    # The ramp sweep sets four keys together; its ramp time names the point.
    if sweep_name == "ramp time":
        return f"{v[0]:g} s"
    return fmt_value(v)


def report(results, out, quick):
    os.makedirs(out, exist_ok=True)
    json.dump(results, open(os.path.join(out, "results.json"), "w"), indent=1, default=float)
    lines = ["<!-- generated by tools/work_precision.py; do not edit -->", "# Work-precision study: results", "",
             "Written by `tools/work_precision.py" + (" --quick" if quick else "") + "`; what each "
             "scene measures and why is in [../work-precision.md](../work-precision.md). Error = "
             "|observable / answer - 1|; wall time of the whole run on this machine (one thread).", ""]
    for e in results:
        if not e["sweeps"]:
            continue
        keys = list(e["answer"].keys())
        lines += [f"## {e['title']}", "", f"Answer: {e['answer_text']} = " +
                  ", ".join(f"{k} {v:.6g}" for k, v in e["answer"].items()) +
                  (f" (reference run: {e['reference_wall_s']:.0f} s)" if e["reference_wall_s"] else ""), "",
                  f"![{e['scene']}]({e['scene']}.png)", ""]
        head = "| setting | value | wall s | " + " | ".join(f"{k} | error" for k in keys) + " |"
        lines += [head, "|" + "---|" * (3 + 2 * len(keys))]
        for sw in e["sweeps"]:
            for p in sw["points"]:
                cells = " | ".join(f"{p['observables'][k]:.6g} | {p['error'][k]:.2e}" for k in keys)
                lines.append(f"| {sw['name']} | {point_label(sw['name'], p['value'])} | {p['wall_s']:.1f} | {cells} |")
        orders = [f"{sw['name']}: {sw['order']:.2f}" for sw in e["sweeps"] if "order" in sw]
        if orders:
            lines += ["", "Observed order: " + "; ".join(orders) + "."]
        lines.append("")
    open(os.path.join(out, "README.md"), "w").write("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plots", file=sys.stderr)
        return
    for e in results:
        if not e["sweeps"]:
            continue
        keys = list(e["answer"].keys())
        fig, axes = plt.subplots(1, len(keys), figsize=(5.5 * len(keys), 4.2), squeeze=False)
        for ax, k in zip(axes[0], keys):
            for sw in e["sweeps"]:
                w = [p["wall_s"] for p in sw["points"]]
                er = [max(p["error"][k], 1e-7) for p in sw["points"]]
                ax.loglog(w, er, "o-", label=sw["name"])
                for p, x, y in zip(sw["points"], w, er):
                    ax.annotate(point_label(sw["name"], p["value"]), (x, y), fontsize=7, xytext=(3, 3),
                                textcoords="offset points")
            ax.set_xlabel("wall time (s)")
            ax.set_ylabel(f"relative error of {k}")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle(e["title"], fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"{e['scene']}.png"), dpi=90)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(REPO, "build"))
    ap.add_argument("--root", default="/var/tmp/spoutdem-wp")
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "work-precision"))
    ap.add_argument("--scenes", default="")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--analyse-only", action="store_true")
    a = ap.parse_args()
    exe = os.path.join(a.build, "bin", "spoutdem")
    names = [s for s in a.scenes.split(",") if s]
    scenes = [s for s in SCENES if not names or s["name"] in names]
    if a.quick:
        scenes = [s for s in scenes if "quick" in s]
    unknown = set(names) - {s["name"] for s in SCENES}
    if unknown:
        raise SystemExit(f"unknown scene(s): {', '.join(sorted(unknown))}; "
                         f"known: {', '.join(s['name'] for s in SCENES)}")
    results = study(exe, a.root, scenes, a.quick, a.analyse_only)
    report(results, a.out, a.quick)
    print(f"report: {os.path.join(a.out, 'README.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
