#!/usr/bin/env python3
"""tools/study_findings.py on synthetic summaries built with known answers: each rule F1 ... F6
gives agree for data made to follow the finding, disagree for data made to contradict it, and
not resolvable where the rule says so; the e-folding length of an exact exponential is recovered
to round-off; the command line writes the table and the JSON.

usage: test_study_findings.py SPOUTDEM_BINARY REPO (the binary is not used)"""

import json
import math
import os
import subprocess
import sys
import tempfile

import tools_path  # beside this script

repo = sys.argv[2]
sf = tools_path.tools(repo, "study_findings")

failures = []


def check(cond, msg):
    if not cond:
        failures.append(msg)
        print("FAIL:", msg)


def psd(first_mean, last_mean, first_sd, last_sd):
    return {"mean_shifted": abs(last_mean - first_mean) >= 1e-9, "first_mean_m": first_mean,
            "last_mean_m": last_mean, "mean_shift_m": last_mean - first_mean,
            "sd_ratio": last_sd / first_sd if first_sd > 1e-9 else None,
            "sd_change_m": last_sd - first_sd}


def bands(masses):
    return [{"distance_band": i, "band_inner_m": 0.01 * i, "mass_gained_kg": m}
            for i, m in enumerate(masses) if m > 0]


# F1: a pure shift (d^2 growth) agrees; a proportional scaling (d^3 growth) disagrees.
mu, sd, dd = 2.5e-3, 2e-4, 7e-6
shift = {"psd": psd(mu, mu + dd, sd, sd)}
scale = {"psd": psd(mu, mu * (1 + dd / mu), sd, sd * (1 + dd / mu))}
still = {"psd": psd(mu, mu, sd, sd)}
v, parts = sf.f1({"a": shift})
check(v == "agree", f"F1 pure shift: {v} {parts}")
v, parts = sf.f1({"a": scale})
check(v == "disagree", f"F1 proportional: {v} {parts}")
v, _ = sf.f1({"a": still})
check(v == "not resolvable", f"F1 no shift: {v}")
v, _ = sf.f1({"a": shift, "b": scale})
check(v == "mixed", f"F1 two jobs that differ: {v}")

# F2: an exact exponential from its peak band outwards (L = 3 cm) agrees and gives L back.
L = 0.03
peak = 2
m = [0.2e-6, 0.6e-6] + [1e-6 * math.exp(-0.01 * k / L) for k in range(30)]
fit = sf.fit_decay(bands(m))
check(abs(-1.0 / fit["slope_1_m"] - L) < 1e-9 * L, f"F2: L {-1 / fit['slope_1_m']} vs {L}")
check(fit["slope_se_1_m"] < 1e-9, f"F2: se of an exact exponential {fit['slope_se_1_m']}")
tot = sum(m)
acc, d50 = 0.0, None
for i, x in enumerate(m):  # independent d50: linear inside the band
    if acc + x >= 0.5 * tot:
        d50 = 0.01 * i + 0.01 * (0.5 * tot - acc) / x
        break
    acc += x
check(abs(fit["d50_m"] - d50) < 1e-12, f"F2: d50 {fit['d50_m']} vs {d50}")
# Noise on a decay: still agree; a rise: disagree; a flat profile: not resolvable.
noisy = [x * (1.0 + 0.1 * math.sin(7.0 * k)) for k, x in enumerate(m)]
v, parts = sf.f2({"a": {"spout_distance": bands(noisy)}})
check(v == "agree", f"F2 noisy decay: {v} {parts}")
rise = [1e-6] + [1e-7 * math.exp(0.01 * k / L) for k in range(1, 20)]
v, parts = sf.f2({"a": {"spout_distance": bands(rise)}})
check(v == "disagree", f"F2 rise: {v} {parts}")
flat = [1e-6 * (1.0 + 0.05 * (-1) ** k) for k in range(20)]
v, parts = sf.f2({"a": {"spout_distance": bands(flat)}})
check(v == "not resolvable", f"F2 flat: {v} {parts}")
v, _ = sf.f2({"a": {"spout_distance": bands([1e-6, 1e-7])}})
check(v == "not resolvable", f"F2 two bands: {v}")

# F3: k within 2 standard errors of 2 agrees; k = 3 disagrees; a mono bed is not resolvable.
v, _ = sf.f3({"a": {"growth_exponent": {"resolvable": True, "k": 2.15, "k_se": 0.1,
                                        "particles": 500}}})
check(v == "agree", f"F3 k 2.15 ± 0.1: {v}")
v, _ = sf.f3({"a": {"growth_exponent": {"resolvable": True, "k": 3.0, "k_se": 0.1,
                                        "particles": 500}}})
check(v == "disagree", f"F3 k 3 ± 0.1: {v}")
v, _ = sf.f3({"a": {"growth_exponent": {"resolvable": False, "reason": "mono"}}})
check(v == "not resolvable", f"F3 mono: {v}")

# F4: both kinds present agrees; no peak growth at all disagrees.
v, _ = sf.f4({"a": {"peak_constant": {"peak_share": 0.3, "bursts": 10, "peak_bursts": 3}}})
check(v == "agree", f"F4 share 0.3: {v}")
v, _ = sf.f4({"a": {"peak_constant": {"peak_share": 0.0, "bursts": 10, "peak_bursts": 0}}})
check(v == "disagree", f"F4 share 0: {v}")
v, _ = sf.f4({"a": {"peak_constant": {"peak_share": None}}})
check(v == "not resolvable", f"F4 no growth: {v}")


def mix(small, large, hit=100):
    return {"mixture": {"classes": {"small": {"peak_share": small, "particles_hit": hit},
                                    "large": {"peak_share": large, "particles_hit": hit}}}}


check(sf.f5({"d": mix(0.4, 0.2)})[0] == "agree", "F5 small more often peak")
check(sf.f5({"d": mix(0.2, 0.4)})[0] == "disagree", "F5 large more often peak")
check(sf.f5({"d": mix(0.4, 0.2, hit=5)})[0] == "not resolvable", "F5 too few hit")
check(sf.f5({"a": {"mixture": None}})[0] == "not resolvable", "F5 without a mixture")


# F6: growth per area rising with the mean diameter agrees; falling disagrees; neither is not
# resolvable; a mixture job is left out of the ordering.
def comp(pairs):
    jobs = {j: {"mixture": None} for j, _, _ in pairs}
    c = {j: {"job_id": j, "initial_mean_d0_m": d, "mean_growth_per_area_kg_m2": y}
         for j, d, y in pairs}
    return jobs, c


jobs, c = comp([("a", 2e-3, 1.0e-3), ("b", 2.5e-3, 1.2e-3), ("c", 3e-3, 1.3e-3)])
jobs["d"] = mix(0.4, 0.2)
c["d"] = {"job_id": "d", "initial_mean_d0_m": 2.4e-3, "mean_growth_per_area_kg_m2": 9.0}
check(sf.f6(jobs, c)[0] == "agree", f"F6 rising: {sf.f6(jobs, c)}")
jobs, c = comp([("a", 2e-3, 1.3e-3), ("b", 2.5e-3, 1.2e-3), ("c", 3e-3, 1.0e-3)])
check(sf.f6(jobs, c)[0] == "disagree", "F6 falling")
jobs["c"]["time_s"] = 2.0  # one job behind the others: unequal spray durations
check(sf.f6(jobs, c)[0] == "not resolvable", "F6 at different times")
jobs, c = comp([("a", 2e-3, 1.3e-3), ("b", 2.5e-3, 1.0e-3), ("c", 3e-3, 1.2e-3)])
check(sf.f6(jobs, c)[0] == "not resolvable", "F6 neither")
jobs, c = comp([("a", 2e-3, 1.3e-3), ("b", 2.5e-3, 1.0e-3)])
check(sf.f6(jobs, c)[0] == "not resolvable", "F6 two jobs")

# The command line on a summary file: the table has the six rows and the verdicts of the data.
with tempfile.TemporaryDirectory(prefix="spoutdem-sf-") as tmp:
    root = os.path.join(tmp, "root")
    os.makedirs(os.path.join(root, "analysis"))
    job = {"state": "done", "time_s": 5.0, "psd": shift["psd"],
           "spout_distance": bands(m),
           "growth_exponent": {"resolvable": True, "k": 2.0, "k_se": 0.05, "particles": 900},
           "peak_constant": {"peak_share": 0.25, "bursts": 40, "peak_bursts": 9},
           "mixture": None}
    summary = {"jobs": {"psd-x": job}, "comparison": []}
    with open(os.path.join(root, "analysis", "summary.json"), "w") as fh:
        json.dump(summary, fh)
    out, js = os.path.join(tmp, "f.md"), os.path.join(tmp, "f.json")
    r = subprocess.run([sys.executable, os.path.join(repo, "tools", "study_findings.py"), root,
                        "--out", out, "--json", js, "--caveat", "CAVEAT TEXT"],
                       capture_output=True, text=True)
    check(r.returncode == 0, f"the tool failed: {r.stderr[-2000:]}")
    if r.returncode == 0:
        md = open(out).read()
        rows = [ln for ln in md.splitlines() if ln.startswith("| F")]
        check(len(rows) == 6, f"{len(rows)} finding rows")
        # Five cells per row: no cell may hold a pipe of its own.
        check(all(ln.count("|") == 6 for ln in rows), f"a row with a stray pipe: {rows}")
        verdicts = json.load(open(js))
        want = {"F1": "agree", "F2": "agree", "F3": "agree", "F4": "agree",
                "F5": "not resolvable", "F6": "not resolvable"}
        got = {k: v["verdict"] for k, v in verdicts.items()}
        check(got == want, f"verdicts {got}")
        check("CAVEAT TEXT" in md and "psd-x (done at t = 5 s)" in md, "caveat and job line")
    r = subprocess.run([sys.executable, os.path.join(repo, "tools", "study_findings.py"),
                        os.path.join(tmp, "missing")], capture_output=True, text=True)
    check(r.returncode != 0 and "study_findings:" in r.stderr, "a missing summary is an error")

if failures:
    print(f"{len(failures)} failure(s)")
    sys.exit(1)
print("study_findings: all checks passed")
