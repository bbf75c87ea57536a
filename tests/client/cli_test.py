#!/usr/bin/env python3
"""qdstar command line: exit codes and messages without a server (usage errors 2, unreachable 3),
then the gRPC paths against a fake server with canned answers (fake_server.cpp): get -o json with the
summary at the top level, submit, watch (JSON Lines events with -o json, plain lines in a log, exit
0/4/3), list paging (--limit 0: no limit), curve --plot, export, cancel. Standard library only.

usage: cli_test.py QDSTAR FAKE_SERVER WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

QDSTAR, FAKE, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
failures = []
ENV = {k: v for k, v in os.environ.items() if k != "QDSTAR_SERVER"}


def run(*args, stdin=None, env=None, cwd=None):
    p = subprocess.run([QDSTAR, *args], input=stdin, capture_output=True, text=True, timeout=60,
                       env=env or ENV, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def write(name, text):
    path = os.path.join(WORK, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def json_lines(out):
    try:
        return [json.loads(line) for line in out.splitlines()]
    except json.JSONDecodeError as e:
        failures.append(f"not JSON lines: {e}: {out[:200]!r}")
        return []


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)

# ---- without a server -------------------------------------------------------------------------
rc, out, _ = run("--help")
expect(rc == 0 and "submit" in out and "Exit codes" in out, f"--help: rc={rc}")
rc, out, _ = run("version")
expect(rc == 0 and out.startswith("qdstar "), f"version: rc={rc} {out!r}")
rc, out, _ = run("version", "-o", "json")
expect(rc == 0 and "version" in json.loads(out), f"version -o json: rc={rc}")
rc, _, _ = run()
expect(rc == 2, f"no subcommand: rc={rc}")
rc, _, _ = run("frobnicate")
expect(rc == 2, f"unknown subcommand: rc={rc}")
rc, _, err = run("get", "job-1", "-o", "xml")
expect(rc == 2 and "xml" in err, f"bad -o: rc={rc} {err!r}")
rc, _, err = run("submit", os.path.join(WORK, "missing.json"))
expect(rc == 2 and "cannot read" in err, f"missing scene: rc={rc} {err!r}")
typo = write("typo.json", '{"dimension": 1, "solver": {"shceme": "GSPH"}, "noh": {}}')
rc, _, err = run("submit", typo)
expect(rc == 2 and "solver.shceme" in err and "scheme" in err, f"unknown field: rc={rc} {err!r}")
rc, _, err = run("submit", write("bad.json", '{"noh": '))
expect(rc == 2 and "not valid JSON" in err, f"invalid JSON: rc={rc} {err!r}")
rc, _, err = run("submit", typo, "--label", "novalue")
expect(rc == 2, f"label without '=': rc={rc}")
rc, _, err = run("get", "nonsense")
expect(rc == 2 and "job-" in err, f"bad id: rc={rc} {err!r}")
rc, _, err = run("list", "--state", "DONE")
expect(rc == 2 and "DONE" in err, f"bad state: rc={rc} {err!r}")
rc, _, err = run("sweep", "--radii", "1e4")
expect(rc == 2 and "--speeds" in err, f"incomplete grid: rc={rc} {err!r}")
rc, _, err = run("sweep", "--radii", "10 miles", "--materials", "basalt", "--speeds", "3000", "--angles", "45",
                 "--particles", "1000")
expect(rc == 2 and "--radii" in err and "km" in err, f"sweep radius without a known unit: rc={rc} {err!r}")
rc, out, err = run("sweep", "--help")
expect(rc == 0 and "--radii" in out and "10km" in out, f"sweep --help names --radii and its unit: {out!r}")
rc, out, err = run("list", "--help")
expect(rc == 0 and "0: no limit" in out, f"list --help says what --limit 0 means: {out!r}")
rc, out, _ = run("list", "--help")
usage = [l for l in out.splitlines() if l.startswith("Usage:")]
expect(rc == 0 and usage == ["Usage: qdstar list [OPTIONS]"], f"usage line without the path: {usage!r}")
rc, _, err = run("curve", "--material", "basalt", "--speed", "3000", "--angle", "45", "--plot", "x.png")
expect(rc == 2 and ".svg" in err, f"curve --plot png: rc={rc} {err!r}")
rc, _, err = run("--tls-cert", os.path.join(WORK, "missing.pem"), "list")
expect(rc == 2 and "--tls-key" in err, f"--tls-cert without --tls-key: rc={rc} {err!r}")
rc, _, err = run("--tls-ca", os.path.join(WORK, "missing_ca.pem"), "list")
expect(rc == 2 and "--tls-ca" in err and "cannot read" in err, f"unreadable --tls-ca: rc={rc} {err!r}")
rc, _, err = run("render", os.path.join(WORK, "missing.hdf5"), "--out", "x.png")
expect(rc == 2, f"render missing file: rc={rc}")
rc, _, err = run("render", typo, "--out", "x.png")
expect(rc == 2 and "HDF5" in err, f"render non-HDF5 file: rc={rc} {err!r}")
rc, _, err = run("render", typo, "--out", "x.gif")
expect(rc == 2 and ".png" in err, f"render to gif: rc={rc} {err!r}")

rc, _, err = run("--server", "127.0.0.1:1", "--timeout", "2", "get", "job-0000000000000001")
expect(rc == 3 and "127.0.0.1:1" in err and "UNAVAILABLE" in err, f"unreachable: rc={rc} {err!r}")
rc, _, err = run("get", "job-0000000000000001", "--server", "127.0.0.1:1", "--timeout", "2")
expect(rc == 3 and "127.0.0.1:1" in err, f"unreachable, options after the subcommand: rc={rc} {err!r}")
rc, _, err = run("get", "job-0000000000000001", "--timeout", "2", env={**ENV, "QDSTAR_SERVER": "127.0.0.1:1"})
expect(rc == 3 and "127.0.0.1:1" in err, f"unreachable via QDSTAR_SERVER: rc={rc} {err!r}")
rc, _, err = run("watch", "job-0000000000000001", "--server", "127.0.0.1:1")
expect(rc == 3 and "127.0.0.1:1" in err, f"watch, unreachable: rc={rc} {err!r}")

# ---- against the fake server ------------------------------------------------------------------
fake = subprocess.Popen([FAKE], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
try:
    port = fake.stdout.readline().strip()
    S = ["--server", f"127.0.0.1:{port}"]

    rc, out, err = run("get", "job-0000000000000001", "-o", "json", *S)
    lines = json_lines(out)
    expect(rc == 0 and len(lines) == 1, f"get -o json: rc={rc} {err!r} {out!r}")
    if lines:
        j = lines[0]
        expect(j.get("id") == "job-0000000000000001" and j.get("state") == "COMPLETED", f"get: id/state {j}")
        expect(j.get("qdstar") == 12345.0 and j.get("largest_remnant_mass_fraction") == 0.5, "get: summary on top")
        expect(isinstance(j.get("runs"), list) and len(j["runs"]) == 2, "get: runs on top")
        expect(j.get("scene_hash") == "feed" and j.get("particles") == 20000, "get: Job fields, snake_case")
        expect("summary" in j and "events" in j, "get: the rest of the Job")
    rc, out, _ = run("get", "job-0000000000000001", *S)
    expect(rc == 0 and "COMPLETED" in out and "qdstar" in out and "runs:" in out, f"get table: {out!r}")
    rc, _, err = run("get", "job-0000000000000009", *S)
    expect(rc == 3 and "NOT_FOUND" in err, f"get unknown: rc={rc} {err!r}")
    rc, out, _ = run("get", "sweep-0000000000000001", "-o", "json", *S)
    expect(rc == 0 and json.loads(out)["state"] == "COMPLETED", f"get sweep: rc={rc}")

    scene = write("collision.json", '{"collision": {"target": {"radius": 1e4, "particles": 1000}, '
                  '"mass_ratio": 0.01, "speed": 3000, "angle_degrees": 45}}')
    rc, out, err = run("submit", scene, "-o", "json", "--label", "a=1", "--key", "k", "--priority", "7", *S)
    lines = json_lines(out)
    expect(rc == 0 and len(lines) == 1 and lines[0]["id"] == "job-00000000000000aa", f"submit: rc={rc} {err!r}")
    if lines:
        expect(lines[0].get("existing") is False and lines[0]["labels"] == {"a": "1"} and lines[0]["priority"] == 7,
               f"submit: fields {lines[0]}")
    rc, out, err = run("submit", "-", "--key", "dup", "-o", "json", *S, stdin=open(scene).read())
    expect(rc == 0 and json.loads(out)["existing"] is True and "exists" in err, f"submit stdin, existing: {rc}")
    slow = write("slow.json", '{"collision": {"target": {"radius": 1e4}, "mass_ratio": 0.01, "speed": 0}}')
    rc, _, err = run("submit", slow, *S)
    expect(rc == 3 and "qdstar: INVALID_ARGUMENT: collision.speed: must be > 0 and <= 1e5 m/s" in err,
           f"submit rejected: rc={rc} {err!r}")
    rc, out, err = run("submit", scene, "--watch", "-o", "json", *S)
    lines = json_lines(out)
    expect(rc == 0 and len(lines) == 4 and lines[-1]["state"] == "COMPLETED", f"submit --watch: rc={rc} {out!r}")

    rc, out, err = run("watch", "job-0000000000000001", "-o", "json", *S)
    lines = json_lines(out)
    expect(rc == 0 and [l["state"] for l in lines] == ["RUNNING", "RUNNING", "COMPLETED"], f"watch: {rc} {out!r}")
    if lines:
        expect(all(l.get("event") == "job" for l in lines), f"watch -o json: job events {lines}")
        expect(lines[0].get("messages") == ["trial 1: M_lr/M_t = 0.6"], "watch: messages")
        expect(lines[-1].get("qdstar") == 12345.0, "watch: the last line carries the summary")
    rc, out, err = run("watch", "job-0000000000000001", *S)  # not a terminal, -o table: plain lines
    expect(rc == 0 and "{" not in err and "job-0000000000000001: RUNNING\n" in err and
           "job-0000000000000001: trial 1: M_lr/M_t = 0.6\n" in err and "job-0000000000000001: COMPLETED\n" in err,
           f"watch in a log: plain lines on stderr: {err!r}")
    expect(len(err.splitlines()) == 4, f"watch in a log: state, message, one progress line, final state: {err!r}")
    expect(out.startswith("id ") and "COMPLETED" in out and "{" not in out, f"watch in a log: the job at the end {out!r}")
    rc, out, err = run("watch", "job-0000000000000002", *S)
    expect(rc == 4 and "FAILED" in err and "dt collapsed" in err, f"watch failed job: rc={rc} {err!r}")
    rc, out, err = run("watch", "job-0000000000000004", *S)
    expect(rc == 3 and "UNAVAILABLE" in err, f"watch draining: rc={rc} {err!r}")
    rc, out, err = run("watch", "sweep-0000000000000001", "-o", "json", *S)
    lines = json_lines(out)
    # Three updates: the first (every job and the sweep), one where only a fraction moved (nothing),
    # the last (both jobs completed, then the sweep).
    expect(rc == 0 and [l.get("event") for l in lines] == ["job", "job", "sweep", "job", "job", "sweep"],
           f"watch sweep -o json: events only for changes: rc={rc} {out!r}")
    if len(lines) == 6:
        expect([l["state"] for l in lines] == ["RUNNING"] * 3 + ["COMPLETED"] * 3, f"watch sweep: states {lines}")
        expect(lines[0]["id"] == "job-0000000000000001" and lines[1]["id"] == "job-0000000000000003" and
               lines[-1]["id"] == "sweep-0000000000000001" and lines[-1]["completed"] == 2, "watch sweep: the events")
    rc, out, err = run("watch", "sweep-0000000000000001", *S)  # a log: short plain lines
    log = err.splitlines()
    expect(rc == 0 and "{" not in err and len(log) == 6, f"watch sweep in a log: six lines: {err!r}")
    expect("job-0000000000000001 basalt R=10 km v=3000 m/s 45deg: trial 3 started" in log and
           "job-0000000000000001 basalt R=10 km v=3000 m/s 45deg: COMPLETED Q_D*=1.23e+04 J/kg after 2 trials" in log
           and log[-1] == "sweep-0000000000000001 COMPLETED: 2/2 points done", f"watch sweep in a log: {log}")
    expect("COMPLETED" in out and "{" not in out, f"watch sweep in a log: the sweep at the end on stdout {out!r}")

    rc, out, err = run("list", "-o", "json", *S)
    expect(rc == 0 and len(json_lines(out)) == 2 and "--all" in err, f"list one page: rc={rc} {err!r}")
    rc, out, _ = run("list", "--all", "-o", "json", *S)
    expect(rc == 0 and len(json_lines(out)) == 5, f"list --all: {out!r}")
    rc, out, _ = run("list", "--all", "--limit", "3", "-o", "json", *S)
    expect(rc == 0 and len(json_lines(out)) == 3, f"list --all --limit 3: {out!r}")
    rc, out, err = run("list", "--limit", "0", "-o", "json", *S)
    expect(rc == 0 and len(json_lines(out)) == 5 and "--all" not in err, f"list --limit 0: no limit: {out!r} {err!r}")
    rc, out, _ = run("list", "--label", "campaign=x", "-o", "json", *S)
    expect(rc == 0 and all(l["labels"] == {"campaign": "x"} for l in json_lines(out)), "list --label sent")
    rc, out, _ = run("list", *S)
    header = out.splitlines()[0].split() if out else []
    expect(header == ["ID", "STATE", "KIND", "PRIORITY", "PARTICLES", "CREATED", "PROGRESS", "RUNS", "RESULT"],
           f"list table header: {header}")
    rc, out, err = run("list", "--kind", "nothing", *S)
    expect(rc == 0 and out == "" and "no jobs" in err, f"list empty: {rc} {out!r}")
    rc, out, _ = run("list", "--sweeps", "-o", "json", *S)
    expect(rc == 0 and json_lines(out)[0]["id"] == "sweep-0000000000000001", "list --sweeps")
    rc, _, err = run("list", "--sweeps", "--kind", "x", *S)
    expect(rc == 2, f"list --sweeps --kind: rc={rc}")

    rc, out, err = run("sweep", "--name", "g", "--radii", "1e3,10km", "--materials", "basalt", "--speeds",
                       "3000", "--angles", "45", "--particles", "1000,2000", "-o", "json", *S)
    expect(rc == 0 and json.loads(out)["points"] == 4 and json.loads(out)["name"] == "g", f"sweep grid: {rc} {err!r}")
    rc, out, err = run("sweep", "--name", "g", "--grid-radii", "1e3", "--materials", "basalt", "--speeds",
                       "3000", "--angles", "45", "--particles", "1000", "-o", "json", *S)
    expect(rc == 0 and json.loads(out)["points"] == 1, f"sweep --grid-radii (the old name): {rc} {err!r}")
    sweep_file = write("sweep.json", '{"name": "f", "list": {"scenes": [{"qdstar": {"target": {"radius": 1e4}, '
                       '"speed": 3000, "angle_degrees": 45}}]}}')
    rc, out, err = run("sweep", "--file", sweep_file, "--priority", "3", "-o", "json", *S)
    expect(rc == 0 and json.loads(out)["points"] == 1 and json.loads(out)["priority"] == 3, f"sweep file: {err!r}")
    rc, out, err = run("sweep", "--file", sweep_file, "--speeds", "1", *S)
    expect(rc == 2, f"sweep --file with grid options: rc={rc}")

    rc, _, err = run("cancel", "job-0000000000000001", *S)
    expect(rc == 3 and "FAILED_PRECONDITION" in err, f"cancel finished: rc={rc} {err!r}")
    rc, out, _ = run("cancel", "job-00000000000000aa", "-o", "json", *S)
    expect(rc == 0 and json.loads(out)["state"] == "CANCELLED", f"cancel: rc={rc}")

    plot = os.path.join(WORK, "curve.svg")
    rc, out, err = run("curve", "--material", "basalt", "--speed", "3000", "--angle", "45", "--plot", plot, *S)
    expect(rc == 0 and "resolution-limited" in out and "gravity" in out, f"curve: rc={rc} {err!r}")
    expect(os.path.exists(plot) and open(plot).read().startswith("<?xml") and open(plot).read().count("<circle") >= 3,
           "curve --plot writes the SVG")
    rc, out, _ = run("curve", "--material", "basalt", "--speed", "3000", "--angle", "45", "-o", "json", *S)
    expect(rc == 0 and len(json.loads(out)["points"]) == 3, "curve -o json")

    export_dir = os.path.join(WORK, "export")
    os.makedirs(export_dir)
    rc, out, err = run("export", "job-0000000000000001", "-o", "json", *S, cwd=export_dir)
    path = os.path.join(export_dir, "snapshot_0001.hdf5")
    expect(rc == 0 and os.path.exists(path), f"export: rc={rc} {err!r}")
    if os.path.exists(path):
        data = open(path, "rb").read()
        expect(data == bytes(i % 251 for i in range(2621440)), "export: the bytes")
        expect(json.loads(out)["bytes"] == 2621440, "export -o json")
    rc, out, err = run("export", "job-0000000000000001", "--out", os.path.join(export_dir, "b.hdf5"), *S)
    expect(rc == 0 and os.path.getsize(os.path.join(export_dir, "b.hdf5")) == 2621440, f"export --out: {err!r}")
    rc, _, err = run("export", "job-0000000000000003", "--out", os.path.join(export_dir, "c.hdf5"), *S)
    expect(rc == 3 and "incomplete" in err and not os.path.exists(os.path.join(export_dir, "c.hdf5")),
           f"export incomplete: rc={rc} {err!r}")
    expect(not [n for n in os.listdir(export_dir) if n.startswith(".")], "export: no temporary files left")
    rc, _, err = run("export", "job-0000000000000001", "--name", "nope", *S)
    expect(rc == 3 and "NOT_FOUND" in err, f"export unknown snapshot: rc={rc}")
finally:
    fake.stdin.close()
    try:
        fake.wait(timeout=10)
    except subprocess.TimeoutExpired:
        fake.kill()

if failures:
    print(f"{len(failures)} failure(s)", file=sys.stderr)
    sys.exit(1)
shutil.rmtree(WORK, ignore_errors=True)
print("qdstar command line behaves")
