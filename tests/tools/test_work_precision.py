#!/usr/bin/python3
"""tools/work_precision.py --quick (the settling sphere's flow step, the cooling gas's TC
threshold) on the real executable: its answers equal independent computations, its observables
equal the runs' files read here, its errors fall as the flow step is refined (the method is first
order) and grow with the TC threshold (collisions inside t_c are elastic), and its plots are made.

usage: test_work_precision.py SPOUTDEM_BINARY REPO_DIR"""
import glob
import importlib.util
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

import h5py
import numpy as np

binary, repo = sys.argv[1], sys.argv[2]
spec = importlib.util.spec_from_file_location("wp", os.path.join(repo, "tools", "work_precision.py"))
wp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(wp)
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)


# 1. The settling answer against the closed form of m ds/dt = m g' - 3 pi mu d s - (3 pi mu d)(F3 rho d
# / (2 mu)) s^2 for the downward speed s: ds/dt = -b (s - s+)(s - s-) with s+ > 0 > s- the roots
# of b s^2 + a s - g' = 0, so s(t) = (s+ - R s-)/(1 - R), R = (s+/s-) exp(-b (s+ - s-) t).
d, rp, rf, mu, g = 0.0025, 2505.0, 1.2, 1.8e-5, 9.81
m = rp * math.pi / 6 * d ** 3
gp = g * (1 - rf / rp)
a = 3 * math.pi * mu * d / m
b = a * 0.5 * (0.0673 + 0.0232) * rf * d / mu
disc = math.sqrt(a * a + 4 * b * gp)
sp, sm = (-a + disc) / (2 * b), (-a - disc) / (2 * b)
r = (sp / sm) * math.exp(-b * (sp - sm) * 0.4)
closed = -(sp - r * sm) / (1 - r)
check(abs(wp.settling_reference(0.4) / closed - 1) < 1e-9,
      f"settling answer {wp.settling_reference(0.4)!r} = closed form {closed!r} (RK4 at 1e-5 s: 1e-9)")
check(abs(wp.carnahan_starling(0.3) - 3.9738) < 1e-4, "Carnahan-Starling Z(0.3) = 3.9738")

# 2. The exact slab volumes: a sphere cut at its equator has half its volume in each slab.
vol = wp.slab_solid_volume(np.array([1.0]), np.array([0.5]), np.array([0.0, 1.0, 2.0]))
check(np.allclose(vol, [math.pi / 12, math.pi / 12], rtol=1e-14), f"slab volumes {vol}")

with tempfile.TemporaryDirectory() as tmp:
    root, out = os.path.join(tmp, "root"), os.path.join(tmp, "out")
    build = os.path.dirname(os.path.dirname(os.path.abspath(binary)))
    r = subprocess.run([sys.executable, os.path.join(repo, "tools", "work_precision.py"), "--quick",
                        "--build", build, "--root", root, "--out", out], capture_output=True, text=True)
    print(r.stdout[-3000:], r.stderr[-3000:])
    check(r.returncode == 0, f"work_precision.py --quick exit {r.returncode}")
    res = {e["scene"]: e for e in json.load(open(os.path.join(out, "results.json")))}
    check(set(res) == {"settling", "haff"}, f"quick scenes {sorted(res)}")

    # 3. Settling: each point's observable is its run's final velocity, read here; the error
    # falls as the step halves from 2 ms to 0.5 ms, and the successive differences halve with it
    # (the drag is evaluated at the start-of-step slip: first order). Below 0.5 ms the error
    # reaches the coupled model's own offset against the isolated-sphere ODE (~3e-5: the sphere's
    # own eps_p and the gas it drags), which is not a step error.
    pts = res["settling"]["sweeps"][0]["points"]
    exact = res["settling"]["answer"]["v_end"]
    rec = [json.load(open(f)) for f in glob.glob(os.path.join(root, "settling", "*", "work_precision.json"))]
    for p in pts:
        run = next(x["run_dir"] for x in rec if x["sets"].get("/numerics/flow_dt_s") == p["value"])
        last = sorted(glob.glob(os.path.join(run, "checkpoints", "ckpt_*.h5")))[-1]
        with h5py.File(last, "r") as h:
            v = float(h["particles/velocity_m_s"][0][2])
            t = float(h["sim/time_s"][()]) if "sim" in h and "time_s" in h["sim"] else float(h.attrs["time_s"])
        check(v == p["observables"]["v_end"], f"dt {p['value']}: v_end {p['observables']['v_end']} = file {v}")
        check(abs(t - 0.4) < 1e-12, f"dt {p['value']}: the run ended at 0.4 s ({t})")
        check(abs(p["error"]["v_end"] - abs(v / exact - 1)) < 1e-15, f"dt {p['value']}: error as defined")
    errs = [p["error"]["v_end"] for p in pts]
    check(errs[0] > errs[1] > errs[2], f"settling error falls as dt halves: {errs[:3]}")  # 0.5 ms: near the offset
    order = res["settling"]["sweeps"][0]["order"]
    check(0.8 < order < 1.2, f"observed order of the flow step {order:.3f} (first order: 0.8-1.2)")

    # 4. Cooling: the slope of ln T against 2 N_c / N recomputed here from every checkpoint; the
    # TC-free run within 3 % of Haff's (1 - e^2)/3 (4096 spheres, ~25 collisions each: the
    # statistical error of the slope and the homogeneous cooling state's non-Gaussian a2 ~ 1e-2
    # are each below 1 %); the error grows with t_c, since collisions within t_c are elastic.
    pts = res["haff"]["sweeps"][0]["points"]
    rec = [json.load(open(f)) for f in glob.glob(os.path.join(root, "haff", "*", "work_precision.json"))]
    for p in pts:
        run = next(x["run_dir"] for x in rec if x["sets"].get("/collisions/tc_s") == p["value"])
        c, lt = [], []
        for f in sorted(glob.glob(os.path.join(run, "checkpoints", "ckpt_*.h5"))):
            with h5py.File(f, "r") as h:
                vel, mass = h["particles/velocity_m_s"][:], h["particles/mass_kg"][:]
                n = len(mass)
                nc = float(h["sim/pair_collisions"][()]) if "sim" in h else float(h.attrs["pair_collisions"])
            mean = [sum(mass[i] * vel[i][k] for i in range(n)) / sum(mass) for k in range(3)]
            kt = sum(mass[i] * sum((vel[i][k] - mean[k]) ** 2 for k in range(3)) for i in range(n)) / (3 * n)
            c.append(2 * nc / n)
            lt.append(math.log(kt))
        cm, lm = sum(c) / len(c), sum(lt) / len(lt)
        slope = -sum((x - cm) * (y - lm) for x, y in zip(c, lt)) / sum((x - cm) ** 2 for x in c)
        got = p["observables"]["cooling_per_collision"]
        check(abs(got / slope - 1) < 1e-9, f"t_c {p['value']}: cooling {got} = recomputed {slope}")
    by_tc = {p["value"]: p["error"]["cooling_per_collision"] for p in pts}
    check(by_tc[0.0] < 0.03, f"TC off: cooling within 3 % of Haff ({by_tc[0.0]:.4f})")
    check(by_tc[0.0] < by_tc[1e-4] < by_tc[1e-3], f"error grows with t_c: {by_tc}")

    # 5. The report and the plots: README.md names both scenes; each PNG is a PNG of 5.5 x 4.2
    # inches at 90 dpi (495 x 378 pixels).
    md = open(os.path.join(out, "README.md")).read()
    check("Settling sphere" in md and "Homogeneous cooling" in md, "README.md has both scenes")
    for s in ("settling", "haff"):
        with open(os.path.join(out, f"{s}.png"), "rb") as f:
            head = f.read(24)
        check(head[:8] == b"\x89PNG\r\n\x1a\n", f"{s}.png is a PNG")
        w, h = struct.unpack(">II", head[16:24])
        check((w, h) == (495, 378), f"{s}.png is 495 x 378 ({w} x {h})")

    # 6. A finished run is not run again: a second call reuses every run (no new folder).
    before = sorted(glob.glob(os.path.join(root, "*", "*")))
    r2 = subprocess.run([sys.executable, os.path.join(repo, "tools", "work_precision.py"), "--quick",
                         "--build", build, "--root", root, "--out", out], capture_output=True, text=True)
    check(r2.returncode == 0 and "[settling]" not in r2.stdout, "a second call runs nothing again")
    check(sorted(glob.glob(os.path.join(root, "*", "*"))) == before, "and adds no run folder")

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
