#!/usr/bin/env python3
"""The figures of issue 35 (not a test; docs/dashboard.md quotes its output): the page's load time
on a root whose catalogue holds 1e6 growth events, the server's memory, each endpoint's time.

usage: measure_dashboard.py SPOUTDEM SOURCE_DIR WORK_DIR [--events N] [--repeats R]

WORK_DIR (outside the work tree, e.g. /tmp/serve-1e6) gets a root made by the real executable
(tests/data/service/sprayed.json to 0.1 s, so the catalogue has the build's schema), to which
sqlite3 adds a job `big` with N synthetic growth events (times uniform over 0-10 s, positions in
the vessel, 1500 particles), 1000 psd_samples and liquid_balance rows, then runs ANALYZE. Each
repeat starts a fresh server (empty cache): the page's load time (navigation start to the first
full render, in Chromium) cold, then warm (reloaded, the same catalogue: cached answers), and
VmRSS / VmHWM of the server from /proc/PID/status. Then each endpoint alone, cold, by HTTP.
"""

import argparse
import os
import random
import shutil
import sqlite3
import statistics
import time

from serve_helpers import Browser, Server, finished_root, log


def build(exe, src, work, n_events):
    root = os.path.join(work, "root")
    db_path = os.path.join(root, "catalog.sqlite")
    if os.path.exists(db_path):
        with sqlite3.connect(db_path) as db:
            have = db.execute("SELECT count(*) FROM growth_events WHERE job_id = 'big'").fetchone()[0]
        if have == n_events:
            return root
        raise SystemExit(f"{root} exists with {have} events; remove it first")
    finished_root(exe, src, root)
    shutil.copytree(os.path.join(root, "runs", "sprayed"), os.path.join(root, "runs", "big"))
    rng = random.Random(35)
    db = sqlite3.connect(db_path)
    db.execute("PRAGMA foreign_keys = ON")
    cols = [r[1] for r in db.execute("PRAGMA table_info(jobs)")]
    row = dict(zip(cols, db.execute("SELECT * FROM jobs WHERE job_id = 'sprayed'").fetchone()))
    row.update(job_id="big", time_s=10.0, end_time_s=10.0, step=100000)
    db.execute(f"INSERT INTO jobs({','.join(cols)}) VALUES ({','.join('?' * len(cols))})",
               [row[c] for c in cols])
    db.execute("INSERT INTO particles SELECT 'big', particle_id, initial_diameter_m, initial_mass_kg "
               "FROM particles WHERE job_id = 'sprayed'")
    t0 = time.time()

    def events():
        for i in range(n_events):
            t = 10.0 * i / n_events + rng.random() * 1e-5
            d = 0.002 + 1e-7 * (i % 1000)
            yield ("big", i, t, rng.randrange(1500), 6.8e-9, d, d + 1e-9,
                   0.03 + rng.gauss(0, 0.004), 0.01 + rng.gauss(0, 0.003), abs(rng.gauss(0.05, 0.03)),
                   0.0, 0.0, 1.0, 0, i)

    db.executemany("INSERT INTO growth_events VALUES (" + ",".join("?" * 15) + ")", events())
    psd_cols = len(list(db.execute("PRAGMA table_info(psd_samples)")))
    lb_cols = len(list(db.execute("PRAGMA table_info(liquid_balance)")))
    for k in range(1000):
        t = 0.01 * k
        db.execute(f"INSERT INTO psd_samples VALUES ({','.join('?' * psd_cols)})",
                   ("big", k, t, 1500, 0.002 + 1e-7 * k, 1e-4, 0.0019, 0.002, 0.0021,
                    0.0123 + 1e-6 * k, 120.0 + 10 * rng.random())[:psd_cols])
        inj = 1e-3 * t
        db.execute(f"INSERT INTO liquid_balance VALUES ({','.join('?' * lb_cols)})",
                   ("big", k, t, 0, int(inj / 6.8e-9), int(0.99 * inj / 6.8e-9), 0, 0,
                    int(0.01 * inj / 6.8e-9), inj, 0.99 * inj, 0.0, 0.0, 0.01 * inj))
    db.commit()
    db.execute("ANALYZE")
    db.commit()
    db.close()
    log(f"built {n_events} events in {time.time() - t0:.1f} s; catalogue "
        f"{os.path.getsize(db_path) / 2**20:.0f} MiB")
    return root


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("exe")
    ap.add_argument("src")
    ap.add_argument("work")
    ap.add_argument("--events", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    root = build(a.exe, a.src, a.work, a.events)
    browser = Browser()
    cold, warm, rss, hwm = [], [], [], []
    try:
        for _ in range(a.repeats):
            server = Server(a.exe, root)
            try:
                cold.append(browser.open(server.url("/?job=big&refresh=0")))
                warm.append(browser.open(server.url("/?job=big&refresh=0&again=1")))
                m = server.rss_kib()
                rss.append(m["VmRSS"])
                hwm.append(m["VmHWM"])
            finally:
                server.stop()
    finally:
        browser.close()
    print(f"page load, cold cache: {' '.join(f'{x:.0f}' for x in cold)} ms "
          f"(median {statistics.median(cold):.0f})")
    print(f"page load, warm cache: {' '.join(f'{x:.0f}' for x in warm)} ms "
          f"(median {statistics.median(warm):.0f})")
    print(f"server VmRSS {' '.join(map(str, rss))} KiB, VmHWM {' '.join(map(str, hwm))} KiB")
    server = Server(a.exe, root)
    try:
        for path in ["/api/jobs", "/api/jobs/big"] + [
                f"/api/jobs/big/plots/{p}" for p in
                ["pressure", "heights", "psd", "growth", "liquid", "growth_map", "timing"]]:
            t = time.perf_counter()
            status, _, body = server.get(path)
            dt = time.perf_counter() - t
            assert status == 200, (path, status)
            print(f"  {path}: {1e3 * dt:.0f} ms cold, {len(body)} bytes")
        m = server.rss_kib()
        print(f"server after every endpoint once: VmRSS {m['VmRSS']} KiB, VmHWM {m['VmHWM']} KiB")
    finally:
        server.stop()


if __name__ == "__main__":
    main()
