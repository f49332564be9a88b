#!/usr/bin/python3
"""tools/spout_bed_report.py's standard error of a correlated mean against closed forms: an AR(1)
series x_k = phi x_{k-1} + noise has the integrated autocorrelation time (1 + phi) / (1 - phi)
and the variance of its n-sample mean sd^2 tau / n; independent samples have tau 1. Also its
wall time over all the processes of a run, read from a synthetic log.

usage: test_spout_bed_report.py SPOUTDEM_BINARY REPO_DIR (the binary is not used)"""
import sys

import numpy as np

import tools_path  # beside this script

repo = sys.argv[2]
sbr = tools_path.tools(repo, "spout_bed_report")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def ar1(phi, n, rng):
    x = np.empty(n)
    x[0] = rng.standard_normal() / np.sqrt(1 - phi * phi)  # stationary start
    for k in range(1, n):
        x[k] = phi * x[k - 1] + rng.standard_normal()
    return x


rng = np.random.default_rng(20261223)
# 1. tau of long AR(1) series: the estimator's statistical error at n = 2e5 is a few per cent;
# the truncation at the first negative rho loses the tail beyond it, under 2 % for these phi.
for phi in (0.0, 0.5, 0.8, 0.9):
    x = ar1(phi, 200_000, rng)
    se, tau = sbr.mean_standard_error(x)
    want = (1 + phi) / (1 - phi)
    print(f"phi {phi}: tau {tau:.3f} (want {want:.3f})")
    check(abs(tau / want - 1) < 0.08, f"phi {phi}: tau {tau:.3f}, want {want:.3f}")
    check(abs(se / (x.std() * np.sqrt(want / len(x))) - 1) < 0.05, f"phi {phi}: se {se}")

# 2. The standard error it gives matches the spread of the means of many short series (the
# use in the report: 101 snapshots with tau ~ 20): 400 series of 100 samples at phi 0.8.
means, ses = [], []
for _ in range(400):
    x = ar1(0.8, 100, rng)
    means.append(x.mean())
    ses.append(sbr.mean_standard_error(x)[0])
spread = float(np.std(means))
typical = float(np.sqrt(np.mean(np.square(ses))))
# short series underestimate tau (the mean is taken from the series itself); the check allows
# the known low bias of ~30 % at n / tau = 11 and fails on an estimator off by sqrt(tau) = 3
print(f"short series: rms se / spread of the means {typical / spread:.3f}")
check(0.55 < typical / spread < 1.15, f"short series: rms se {typical:.4f}, spread {spread:.4f}")

# 3. Edge cases: a constant series has se 0; fewer than 4 values give nan.
se, tau = sbr.mean_standard_error([2.0] * 10)
check(se == 0.0 and tau == 1.0, f"constant series: {se}, {tau}")
se, tau = sbr.mean_standard_error([1.0, 2.0, 3.0])
check(np.isnan(se) and np.isnan(tau), f"three values: {se}, {tau}")

# 4. The wall time over all processes from a run's log: each segment's last "wall" value, summed.
log = ["[..] info j: fresh start with 10 particles",
       "[..] info j: t = 0.1 / 1.0 s (10.0 %), step 10, wall 5.0 s, 2 steps/s, ETA 45.0 s",
       "[..] info j: t = 0.2 / 1.0 s (20.0 %), step 20, wall 2.5 min, 2 steps/s, ETA 10.0 min",
       "[..] info j: gas: 8 pressure iterations, bed pressure drop 1.0 Pa; time: gas 12 %",
       "[..] info j: resuming from ckpt_000000000010.h5 (t = 0.1 s, step 10); 0 rows rolled back",
       "[..] info j: t = 0.5 / 1.0 s (50.0 %), step 50, wall 1.50 h, 2 steps/s, ETA 1.0 h",
       "[..] info j: resuming from ckpt_000000000050.h5 (t = 0.5 s, step 50); 0 rows rolled back"]
wall, procs, t0 = sbr.wall_over_processes(log)
check(procs == 3 and abs(wall - (150.0 + 5400.0)) < 1e-9 and t0 == 0.0,
      f"log wall {wall} s over {procs} from t = {t0}")
wall, procs, t0 = sbr.wall_over_processes(
    ["[..] info j: starting from /x/ckpt_000000000100.h5 (job a, t = 0.6 s, step 100) with 9 particles",
     "[..] info j: t = 1.1 / 2.0 s, step 5, wall 7.0 s, 1 steps/s"])
check(procs == 1 and wall == 7.0 and t0 == 0.6, f"branch log wall {wall} s over {procs} from t = {t0}")

if failures:
    print(f"{len(failures)} failure(s)")
    sys.exit(1)
print("spout_bed_report: all checks passed")
