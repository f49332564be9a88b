#!/usr/bin/env python3
"""`spoutdem serve` answers bad requests with the right status and keeps serving (issue 35).

usage: test_serve_requests.py SPOUTDEM SOURCE_DIR

On a small finished root (tests/data/service/sprayed.json run by the real executable): path
traversal (.., encoded .., absolute, a symlink out of the root, hidden and unlisted files), an
unknown job and plot, a malformed id and format, a 100 kB query string, every write verb, an
unknown verb, a foreign Host header and a garbage request line are each answered with their
4xx; the catalogue file is byte for byte what it was; the server then still serves. It keeps
serving while a worker writes the catalogue (every answer 200 while the job runs), after
status.json is corrupted and after the run folder is removed; a non-loopback --bind warns. The
server is started and stopped (SIGTERM, exit 0) by its process id on a port the test picks.
"""

import hashlib
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time

from serve_helpers import POLL_S, Server, catalog, finished_root, log, run, sprayed_manifest


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def expect(server, method, path, status, headers=None, body=None):
    got, h, data = server.request(method, path, headers=headers, body=body)
    assert got == status, f"{method} {path[:80]}: {got} (expected {status}): {data[:200]}"
    log(f"  {method} {path[:70]} -> {got}")
    return h, data


def bad_requests(server, root):
    # Path traversal and files the server does not hand out: 403, never the file.
    for path in ["/files/../catalog.sqlite", "/files/..%2F..%2Fetc%2Fpasswd",
                 "/files/runs/sprayed/../../../etc/passwd", "/files/%2Fetc%2Fos-release",
                 "/files/escape.txt", "/files/runs/sprayed/.lock", "/files/catalog.sqlite",
                 "/files/runs/sprayed/checkpoints/ckpt_000000001000.h5"]:
        expect(server, "GET", path, 403)
    expect(server, "GET", "/files/runs/sprayed/nothing.json", 404)
    _, data = expect(server, "GET", "/files/runs/sprayed/manifest.json", 200)
    with open(os.path.join(root, "runs", "sprayed", "manifest.json"), "rb") as f:
        assert data == f.read()
    # Unknown and malformed names.
    expect(server, "GET", "/api/jobs/no-such-job", 404)
    expect(server, "GET", "/api/jobs/no-such-job/plots/psd", 404)
    expect(server, "GET", "/api/jobs/sprayed/plots/no-such-plot", 404)
    expect(server, "GET", "/api/jobs/bad%20id", 400)
    expect(server, "GET", "/api/jobs/" + "x" * 65, 400)
    expect(server, "GET", "/api/jobs/sprayed'%20OR%201=1--/plots/psd", 400)
    expect(server, "GET", "/api/jobs/sprayed/plots/psd?format=xml", 400)
    expect(server, "GET", "/no/such/page", 404)
    # A huge query string: the request line is refused (414), not read into memory.
    expect(server, "GET", "/api/jobs?q=" + "a" * 100_000, 414)
    # No endpoint writes: every write verb is 405 with Allow; a verb HTTP has not is 400.
    for verb in ["POST", "PUT", "DELETE", "PATCH", "OPTIONS"]:
        h, _ = expect(server, verb, "/api/jobs", 405, body=b"{}")
        assert h.get("Allow") == "GET, HEAD", h
    expect(server, "POST", "/api/jobs/sprayed/plots/psd", 405, body=b"x" * 100)
    expect(server, "FOO", "/api/jobs", 400)
    # A loopback server answers loopback Host names only (DNS rebinding).
    expect(server, "GET", "/api/jobs", 403, headers={"Host": "evil.example:80"})
    expect(server, "GET", "/api/jobs", 200, headers={"Host": f"localhost:{server.port}"})
    # Garbage on the socket: 400, the server goes on.
    with socket.create_connection(("127.0.0.1", server.port)) as s:
        s.sendall(b"\x00\xffhello there\r\n\r\n")
        reply = s.recv(4096)
    assert reply.startswith(b"HTTP/1.1 400"), reply[:100]
    log("  garbage request line -> 400")


def still_serves(server):
    jobs = server.get_json("/api/jobs")
    assert [j["job_id"] for j in jobs["jobs"]], jobs
    status, _, body = server.get("/")
    assert status == 200 and b"spoutdem" in body


def serves_while_written(exe, server, root, src):
    """A second job runs under a worker; every answer while it writes the catalogue is 200."""
    m = json.load(open(sprayed_manifest(src)))
    m["id"] = "written"
    m["run"]["end_time_s"] = 0.06
    path = os.path.join(root, "written.json")
    json.dump(m, open(path, "w"))
    run([exe, "submit", path, "--root", root])
    worker = subprocess.Popen([exe, "worker", "--root", root, "--until-idle"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    answers = 0
    states = set()
    while worker.poll() is None:
        for path in ["/api/jobs", "/api/jobs/written", "/api/jobs/written/plots/growth",
                     "/api/jobs/written/plots/psd?format=csv", "/api/jobs/written/plots/heights"]:
            status, _, body = server.get(path)
            assert status == 200, (path, status, body[:300])
            answers += 1
        states.add(next(j["state"] for j in server.get_json("/api/jobs")["jobs"]
                        if j["job_id"] == "written"))
    assert worker.wait() == 0
    log(f"  {answers} answers while the worker wrote, all 200; states seen {sorted(states)}")
    with catalog(root) as db:
        n = db.execute("SELECT count(*) FROM growth_events WHERE job_id = 'written'").fetchone()[0]
    # A cached summary may be kept for 20 times its cost after the job's last commit (docs).
    while server.get_json("/api/jobs/written")["summary"]["growth_events"] != n:
        time.sleep(POLL_S)


def thins_snapshots(server, root):
    """301 snapshots: every 4th and the newest (at most 129, a power-of-two stride)."""
    snaps = os.path.join(root, "runs", "sprayed", "snapshots")
    first = os.path.join(snaps, "particles_000000.h5")
    n_before = len([f for f in os.listdir(snaps) if f.startswith("particles_")])
    for k in range(n_before, 301):
        shutil.copyfile(first, os.path.join(snaps, f"particles_{k:06d}.h5"))
    with open(os.path.join(snaps, "particles_000301.h5"), "wb") as f:
        f.write(b"not HDF5: a snapshot being written")
    heights = server.get_json("/api/jobs/sprayed/plots/heights")
    names = sorted(r[4] for r in heights["rows"])
    expected = [f"particles_{k:06d}.h5" for k in range(0, 302, 4)]  # 0, 4, ..., 300
    assert names == expected, names
    assert len(heights["skipped"]) == 1 and "particles_000301.h5" in heights["skipped"][0], heights
    log(f"  302 snapshots: {len(names)} read, the unreadable newest named in skipped")


def survives_damage(server, root):
    status_json = os.path.join(root, "runs", "sprayed", "status.json")
    with open(status_json, "w") as f:
        f.write('{"state": "running", "progress": [[[[')  # a torn write
    job = next(j for j in server.get_json("/api/jobs")["jobs"] if j["job_id"] == "sprayed")
    assert not job["status"]["present"] and "unreadable" in job["status"]["error"], job["status"]
    assert server.get_json("/api/jobs/sprayed/plots/timing")["rows"] == []
    with open(status_json, "w") as f:
        f.write("[" * 100_000)  # nested past the bound
    assert not server.get_json("/api/jobs/sprayed")["status"]["present"]
    with open(status_json, "wb") as f:
        f.write(b'{"state": "\xff\xfe running"}')  # not UTF-8 (nor is the parser's message)
    assert not server.get_json("/api/jobs/sprayed")["status"]["present"]
    log("  corrupt status.json: reported unreadable, 200")
    shutil.rmtree(os.path.join(root, "runs", "sprayed"))
    job = server.get_json("/api/jobs/sprayed")
    assert job["state"] == "done" and not job["status"]["present"]
    heights = server.get_json("/api/jobs/sprayed/plots/heights")
    assert heights["rows"] == [] and "no particle snapshots" in heights["note"]
    assert server.get_json("/api/jobs/sprayed/plots/growth")["rows"]
    log("  run folder removed: the catalogue's plots still served, heights empty")


def main():
    exe, src = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp(prefix="spoutdem-serve-requests-")
    root = finished_root(exe, src, os.path.join(tmp, "root"))
    os.symlink("/etc/os-release", os.path.join(root, "escape.txt"))
    db = os.path.join(root, "catalog.sqlite")
    before = sha(db)
    server = Server(exe, root)
    try:
        log("bad requests:")
        bad_requests(server, root)
        still_serves(server)
        assert sha(db) == before, "the catalogue changed"
        log("the catalogue is byte for byte unchanged; the server still serves")
        log("while a worker writes:")
        serves_while_written(exe, server, root, src)
        log("damage:")
        thins_snapshots(server, root)
        survives_damage(server, root)
        still_serves(server)
    finally:
        server.stop()
    log(f"stopped by SIGTERM to pid {server.proc.pid}: exit 0")
    # Another address than loopback only when asked, with a warning.
    lan = Server(exe, root, extra=["--bind", "0.0.0.0"])
    lan.stop()
    assert "warn" in lan.output() and "no authentication" in lan.output(), lan.output()
    log("--bind 0.0.0.0: served with the warning")
    shutil.rmtree(tmp)
    print("serve requests: all passed")


if __name__ == "__main__":
    main()
