#!/usr/bin/env python3
"""The dashboard in a real browser (issue 35): headless Chromium opens the page of `spoutdem
serve` on a small finished root and on a root with a job still running, reads the numbers the
page shows (table cells and the data its charts draw) and compares them with the catalogue,
queried here with the test's own SQL over a read-only sqlite3 connection, with status.json and
with the snapshots (h5py, numpy percentiles), never with the server's JSON.

usage: test_dashboard_browser.py SPOUTDEM SOURCE_DIR OUT_DIR

Finished root: tests/data/service/sprayed.json run to 0.2 s with snapshots, a regime.json in its
run folder, the study's report (tools/growth_analysis.py, tools/study_findings.py --json), and a
job that failed (its snapshot folder is a file: an I/O error the catalogue records).
Running root: the same bed to 5 s under `spoutdem worker`, paused with SIGSTOP once the catalogue
holds two checkpoints' rows and status.json says running (the job is running, its catalogue
state is `running`, and nothing moves while the page is read), then resumed with SIGCONT and
stopped with SIGTERM (exit 3, resumable). Screenshots: OUT_DIR/dashboard.png (finished root,
the one docs/dashboard.md shows: copy it to docs/dashboard.png) and OUT_DIR/dashboard-running.png.
The page's load time (navigation start to the first full render) is printed, never asserted.
"""

import csv
import io
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

from serve_helpers import (POLL_S, Browser, Server, catalog, finished_root, log,
                           run, sprayed_manifest)

# What the page shows, as the page holds it: each table cell's data-k and data-value (the SI
# value it formats), the data arrays of each uPlot chart, each plot's SQL and CSV link.
READ_PAGE = r"""(() => {
  const cells = (sel) => Object.fromEntries([...document.querySelectorAll(sel + " td[data-k]")]
      .map((td) => [td.dataset.k, { value: td.dataset.value ?? null, text: td.textContent }]));
  const jobs = {};
  for (const tr of document.querySelectorAll("#jobs tbody tr")) {
    jobs[tr.dataset.job] = Object.fromEntries([...tr.querySelectorAll("td")]
        .map((td) => [td.dataset.k, { value: td.dataset.value ?? null, text: td.textContent }]));
  }
  const charts = Object.fromEntries(Object.entries(window.dashboardCharts)
      .map(([k, u]) => [k, u.data.map((s) => Array.from(s))]));
  const plots = Object.fromEntries([...document.querySelectorAll(".plot")].map((p) => [
      p.id.replace("plot-", ""),
      { rows: Number(p.dataset.rows), sql: p.querySelector("pre").textContent,
        csv: p.querySelector(".tools a").getAttribute("href"),
        canvas: p.querySelector("canvas") !== null }]));
  const findings = [...document.querySelectorAll("#findings-table tr[data-finding]")].map((tr) =>
      [tr.dataset.finding, tr.querySelector("td[data-k=verdict]").textContent]);
  return JSON.stringify({
    title: document.getElementById("job-title").textContent,
    regime: document.querySelector("#regime [data-k=regime]").textContent,
    jobs: jobs, summary: cells("#summary"), charts: charts, plots: plots, findings: findings,
    figures: [...document.querySelectorAll("#figures img")].map((i) => i.getAttribute("src")),
    timing: cells("#plot-timing"),
  });
})()"""


def close(a, b, rel=1e-12, what=""):
    assert a is not None and b is not None, (what, a, b)
    assert math.isclose(float(a), float(b), rel_tol=rel, abs_tol=0.0), (what, a, b)


def close_lists(page, ref, rel=1e-12, what=""):
    assert len(page) == len(ref), (what, len(page), len(ref))
    for i, (a, b) in enumerate(zip(page, ref)):
        if b is None:
            assert a is None, (what, i, a)
        else:
            close(a, b, rel, f"{what}[{i}]")


def check_job(page, root, job_id):
    """Every number of the page for job_id against the catalogue, status.json and snapshots."""
    db = catalog(root)
    row = db.execute("SELECT state, time_s, end_time_s, worker FROM jobs WHERE job_id = ?",
                     (job_id,)).fetchone()
    cells = page["jobs"][job_id]
    assert cells["state"]["text"] == row[0], (cells["state"], row)
    close(cells["time_s"]["value"], row[1], 0, "catalogue time_s")
    close(cells["end_time_s"]["value"], row[2], 0, "end_time_s")
    assert cells["worker"]["text"] == row[3], (cells["worker"], row[3])
    with open(os.path.join(root, "runs", job_id, "status.json")) as f:
        st = json.load(f)
    close(cells["progress"]["value"], st["progress"], 0, "progress")
    close(cells["status_time_s"]["value"], st["time_s"], 0, "simulated time")
    close(cells["wall_s"]["value"], st["wall_s"], 0, "wall time")
    close(cells["steps_per_s"]["value"], st["steps_per_s"], 0, "steps/s")
    if row[0] == "running":
        close(cells["eta_s"]["value"], st["eta_s"], 0, "ETA")
    else:
        assert cells["eta_s"]["text"] == "–"

    # The summary above the plots.
    s = page["summary"]
    n_particles = db.execute("SELECT count(*) FROM particles WHERE job_id = ?", (job_id,)).fetchone()[0]
    assert int(s["particles"]["value"]) == n_particles
    samples = db.execute("SELECT time_s, mean_diameter_m, sd_diameter_m, bed_pressure_drop_Pa, "
                         "total_mass_kg FROM psd_samples WHERE job_id = ? ORDER BY time_s",
                         (job_id,)).fetchall()
    assert int(s["psd_samples"]["value"]) == len(samples)
    events = db.execute("SELECT time_s, droplet_mass_kg FROM growth_events WHERE job_id = ?",
                        (job_id,)).fetchall()
    assert len(events) > 0
    assert int(s["growth_events"]["value"]) == len(events), (s["growth_events"], len(events))
    close(s["merged_kg"]["value"], math.fsum(m for _, m in events), 1e-12, "merged mass")
    close(s["mean_diameter_m"]["value"], samples[-1][1], 0, "last mean diameter")
    close(s["bed_pressure_drop_Pa"]["value"], samples[-1][3], 0, "last pressure drop")

    # The charts' data, from the catalogue's rows by the test's own arithmetic.
    ch = page["charts"]
    close_lists(ch["psd"][0], [r[0] for r in samples], 0, "psd t")
    close_lists(ch["psd"][1], [r[1] * 1e3 for r in samples], 1e-12, "psd mean (mm)")
    close_lists(ch["psd"][4], [r[2] * 1e6 for r in samples], 1e-12, "psd sd (um)")
    close_lists(ch["pressure"][1], [r[3] for r in samples], 0, "pressure drop")
    m = json.loads(db.execute("SELECT manifest_json FROM jobs WHERE job_id = ?",
                              (job_id,)).fetchone()[0])
    g = -m["gravity_m_s2"][2]
    area = m["vessel"]["width_m"] * m["vessel"]["depth_m"]
    buoy = 1 - m["gas"]["density_kg_m3"] / m["particles"]["density_kg_m3"]
    close_lists(ch["pressure"][2], [r[4] * g * buoy / area for r in samples], 1e-12, "W/A")
    windows = {}
    for t, mass in events:
        w = math.floor(t / 0.1)
        n, tot = windows.get(w, (0, []))
        tot.append(mass)
        windows[w] = (n + 1, tot)
    keys = sorted(windows)
    # (the chart ends with an empty window after the last, which sets the bars' width)
    assert ch["growth"][1][-1] is None and ch["growth"][2][-1] is None
    close_lists(ch["growth"][0][:-1], [0.1 * k for k in keys], 1e-12, "growth windows")
    assert ch["growth"][1][:-1] == [windows[k][0] for k in keys], (ch["growth"][1], windows)
    close_lists(ch["growth"][2][:-1], [math.fsum(windows[k][1]) * 1e6 for k in keys], 1e-12, "mg")
    liquid = db.execute("SELECT sample_index, sum(injected_kg), sum(merged_kg) FROM liquid_balance "
                        "WHERE job_id = ? GROUP BY sample_index ORDER BY sample_index",
                        (job_id,)).fetchall()
    close_lists(ch["liquid"][1], [r[1] * 1e3 for r in liquid], 1e-12, "injected (g)")
    close_lists(ch["liquid"][2], [r[2] * 1e3 for r in liquid], 1e-12, "merged (g)")

    # Bed height and fountain top from the snapshots (numpy's percentiles of z).
    snaps = sorted(f for f in os.listdir(os.path.join(root, "runs", job_id, "snapshots"))
                   if f.startswith("particles_") and f.endswith(".h5"))
    assert len(snaps) >= 2
    ref_t, ref_bed, ref_top = [], [], []
    for f in snaps:
        with h5py.File(os.path.join(root, "runs", job_id, "snapshots", f), "r") as h:
            z = h["position_m"][:, 2]
            ref_t.append(float(h.attrs["time_s"]))
            ref_bed.append(100 * float(np.percentile(z, 95)))
            ref_top.append(100 * float(np.percentile(z, 99.9)))
    close_lists(ch["heights"][0], ref_t, 0, "snapshot times")
    close_lists(ch["heights"][1], ref_bed, 1e-12, "bed height (cm)")
    close_lists(ch["heights"][2], ref_top, 1e-12, "fountain top (cm)")

    # Time breakdown: status.json's timing_s.
    for stage, sec in st["timing_s"].items():
        close(page["timing"]["timing_" + stage]["value"], sec, 0, "timing " + stage)

    # Each SQL plot: the SQL shown beside it, run here, gives as many rows as the plot has; the
    # caller compares them with the plot's CSV download.
    downloads = []
    for name in ["pressure", "psd", "growth", "liquid", "growth_map"]:
        p = page["plots"][name]
        rows = db.execute(p["sql"]).fetchall()
        assert p["rows"] == len(rows), (name, p["rows"], len(rows))
        downloads.append((name, p["csv"], rows))
    events_in_map = db.execute(page["plots"]["growth_map"]["sql"]).fetchall()
    assert sum(r[3] for r in events_in_map) == len(events)
    assert page["plots"]["growth_map"]["canvas"]
    db.close()
    return downloads


def check_csv(server, name, link, rows):
    status, headers, body = server.get(link)
    assert status == 200 and "csv" in headers["Content-Type"], (name, status, headers)
    assert "attachment" in headers.get("Content-Disposition", "")
    records = list(csv.reader(io.StringIO(body.decode())))
    assert len(records) == len(rows) + 1, (name, len(records), len(rows))
    for rec, ref in zip(records[1:], rows):
        for a, b in zip(rec, ref):
            if b is None:
                assert a == ""
            else:
                close(a, b, 0, f"csv {name}")


def open_and_check(exe, root, job_id, browser, shot):
    server = Server(exe, root)
    try:
        load_ms = browser.open(server.url(f"/?job={job_id}&refresh=0"))
        page = json.loads(browser.evaluate(READ_PAGE))
        for name, link, rows in check_job(page, root, job_id):
            check_csv(server, name, link, rows)
        browser.screenshot(shot)
        mem = server.rss_kib()
    finally:
        server.stop()
    log(f"  page load {load_ms:.0f} ms (navigation start to the first full render); "
        f"server VmRSS {mem['VmRSS']} KiB, VmHWM {mem['VmHWM']} KiB; screenshot {shot}")
    return page


def failed_job(exe, src, root):
    """A job that fails when it runs: its snapshot folder is a file (an I/O error, exit 1)."""
    m = json.load(open(sprayed_manifest(src)))
    m["id"] = "broken"
    m["run"]["end_time_s"] = 0.02
    m["output"]["snapshot_interval_s"] = 0.01
    path = os.path.join(root, "broken.json")
    json.dump(m, open(path, "w"))
    run([exe, "submit", path, "--root", root])
    os.makedirs(os.path.join(root, "runs", "broken"))
    open(os.path.join(root, "runs", "broken", "snapshots"), "w").close()
    run([exe, "worker", "--root", root, "--until-idle"])


def running_root(exe, src, root):
    """A job whose catalogue state is running, its worker paused by SIGSTOP."""
    m = json.load(open(sprayed_manifest(src)))
    m["id"] = "live"
    m["run"]["end_time_s"] = 5.0
    m["output"]["snapshot_interval_s"] = 0.02
    os.makedirs(root)
    path = os.path.join(root, "live.json")
    json.dump(m, open(path, "w"))
    run([exe, "submit", path, "--root", root])
    worker = subprocess.Popen([exe, "worker", "--root", root, "--until-idle"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    status = os.path.join(root, "runs", "live", "status.json")
    while True:  # two checkpoints' rows committed, two snapshots, status.json running
        assert worker.poll() is None, "the worker ended early"
        try:
            with catalog(root) as db:
                state, step = db.execute("SELECT state, step FROM jobs WHERE job_id = 'live'").fetchone()
            with open(status) as f:
                st = json.load(f)
            snaps = [f for f in os.listdir(os.path.join(root, "runs", "live", "snapshots"))
                     if f.startswith("particles_")]
        except (OSError, ValueError, TypeError):
            time.sleep(POLL_S)
            continue
        if state == "running" and step >= 300 and st.get("state") == "running" and len(snaps) >= 2:
            break
        time.sleep(POLL_S)
    os.kill(worker.pid, signal.SIGSTOP)
    log(f"  worker {worker.pid} paused (SIGSTOP) at catalogue step {step}")
    return worker


def main():
    exe, src, out = sys.argv[1], sys.argv[2], sys.argv[3]
    os.makedirs(out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="spoutdem-serve-browser-")
    py = sys.executable

    done = finished_root(exe, src, os.path.join(tmp, "done"), end_time_s=0.2)
    with open(os.path.join(done, "runs", "sprayed", "regime.json"), "w") as f:
        json.dump({"regime": "fixed bed (test's regime.json)",
                   "evidence": {"bed_pressure_drop_over_weight": 0.3}}, f)
    run([py, os.path.join(src, "tools", "growth_analysis.py"), done])
    analysis = os.path.join(done, "analysis")
    run([py, os.path.join(src, "tools", "study_findings.py"), os.path.join(analysis, "summary.json"),
         "--json", os.path.join(analysis, "findings.json"), "--out",
         os.path.join(analysis, "findings.md")])

    failed_job(exe, src, done)

    browser = Browser()
    try:
        log("finished root:")
        page = open_and_check(exe, done, "sprayed", browser, os.path.join(out, "dashboard.png"))
        assert page["regime"] == "fixed bed (test's regime.json)", page["regime"]
        assert page["jobs"]["sprayed"]["regime"]["text"] == page["regime"]
        with open(os.path.join(analysis, "findings.json")) as f:
            findings = json.load(f)
        assert page["findings"] == [[k, v["verdict"]] for k, v in findings.items()], page["findings"]
        assert page["figures"] and all(s.startswith("/files/analysis/") for s in page["figures"])
        log(f"  findings {len(page['findings'])} rows, {len(page['figures'])} figures; regime shown")
        with catalog(done) as db:
            state, message = db.execute("SELECT state, message FROM jobs WHERE job_id = 'broken'").fetchone()
        assert state == "failed" and message
        assert page["jobs"]["broken"]["state"]["text"] == "failed"
        assert page["jobs"]["broken"]["message"]["text"] == message, page["jobs"]["broken"]
        log("  the failed job's state and last error as the catalogue has them")

        log("root with a running job:")
        live_root = os.path.join(tmp, "running")
        worker = running_root(exe, src, live_root)
        try:
            page = open_and_check(exe, live_root, "live", browser,
                                  os.path.join(out, "dashboard-running.png"))
        finally:
            os.kill(worker.pid, signal.SIGCONT)
            os.kill(worker.pid, signal.SIGTERM)
            rc = worker.wait()
        assert rc == 3, f"the worker stopped by SIGTERM exits 3, not {rc}"
        assert page["jobs"]["live"]["state"]["text"] == "running"
        assert page["regime"] == "not classified"
        log("  state running, ETA shown; worker resumed and stopped by SIGTERM (exit 3)")
    finally:
        browser.close()
    subprocess.run(["rm", "-rf", tmp], check=True)
    print("dashboard in the browser: all passed")


if __name__ == "__main__":
    main()
