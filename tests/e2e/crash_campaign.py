#!/usr/bin/env python3
"""Crash campaign (issue 14): kill -9 qdstard at random moments during a small Q_D* sweep, restart it
each time, and check that nothing was lost or changed:
  - the sweep and every job in it end COMPLETED;
  - each Q_D* point (and its uncertainty, runs and status) equals, bit for bit, that of the same
    sweep run without interruption on a data directory of its own;
  - no temporary file (.NAME.tmp-PID) is left, and SQLite's integrity_check is ok after every kill.
Standard library only.

usage: crash_campaign.py QDSTARD QDSTAR WORK_DIR [--kills 20] [--seed 1]
"""
import argparse
import json
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_checks import expect, finish, free_port, integrity  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("qdstard")
ap.add_argument("qdstar")
ap.add_argument("work")
ap.add_argument("--kills", type=int, default=20)
ap.add_argument("--seed", type=int, default=1)
args = ap.parse_args()
SWEEP = ["sweep", "--name", "crash", "--radii", "3km,10km,30km", "--materials", "basalt", "--speeds", "3000",
         "--angles", "45", "--particles", "1500"]


def cli(addr, *a, timeout=600):
    p = subprocess.run([args.qdstar, "--server", addr, *a], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def start(data, port, log):
    proc = subprocess.Popen([args.qdstard, "serve", "--data", data, "--listen", f"127.0.0.1:{port}", "--workers", "1",
                             "--threads-per-job", "2", "--checkpoint-seconds", "0.5"], stdout=log, stderr=subprocess.STDOUT)
    for _ in range(300):
        if cli(f"127.0.0.1:{port}", "list", "--limit", "1", timeout=30)[0] == 0:
            return proc
        if proc.poll() is not None:
            raise RuntimeError(f"qdstard exited with {proc.returncode} at start (log {log.name})")
        time.sleep(0.05)
    raise RuntimeError("qdstard did not start")


def sweep_state(addr, sid):
    rc, out, _ = cli(addr, "get", sid, "-o", "json", timeout=30)
    return json.loads(out).get("state") if rc == 0 and out.strip() else None


def points(addr):
    rc, out, err = cli(addr, "curve", "--material", "basalt", "--speed", "3000", "--angle", "45", "-o", "json")
    if rc != 0:
        return {"error": err}
    keep = ("qdstar", "qdstar_uncertainty", "q_rd_star", "runs", "status", "particles")
    return {p["target_radius"]: {k: p.get(k) for k in keep} for p in json.loads(out).get("points", [])}


def all_jobs(addr):
    rc, out, _ = cli(addr, "list", "--all", "-o", "json")
    return [json.loads(l) for l in out.splitlines() if l.strip()] if rc == 0 else []


shutil.rmtree(args.work, ignore_errors=True)
os.makedirs(args.work)
log = open(os.path.join(args.work, "servers.log"), "w")

# The reference: the same sweep, uninterrupted.
ref_data, port = os.path.join(args.work, "ref"), free_port()
srv = start(ref_data, port, log)
addr = f"127.0.0.1:{port}"
t0 = time.time()
rc, out, err = cli(addr, *SWEEP, "-o", "json")
sid = json.loads(out.splitlines()[0])["id"] if rc == 0 else ""
cli(addr, "watch", sid, "-o", "json", timeout=1200)
reference, ref_wall = points(addr), time.time() - t0
expect(sweep_state(addr, sid) == "COMPLETED" and len(reference) == 3,
       f"the uninterrupted sweep completes in {ref_wall:.0f} s: {reference}")
srv.send_signal(signal.SIGTERM)
srv.wait(timeout=120)

# The campaign: after each start, once the server has made progress (a checkpoint written or a job
# finished since), kill -9 it at a random moment 0 to 1.5 s later, restart, until the kills are spent;
# then let the sweep finish. Waiting for progress keeps the campaign from killing each attempt of a
# job before its first checkpoint: the settling of a body (a few seconds at 1,500 particles) writes
# none, and 5 such attempts in a row fail a job by design (a job that keeps stopping the server must
# end). Kills 0.3 to 2.5 s apart without that wait failed 4 of 17 trials and changed the search.
def progress_marks(data):
    con = sqlite3.connect(os.path.join(data, "qdstar.sqlite"), timeout=30)
    try:
        return con.execute("select count(*) from events where kind = 'checkpoint' or "
                           "(kind = 'state' and message like 'COMPLETED%')").fetchone()[0]
    finally:
        con.close()


rng = random.Random(args.seed)
data, port = os.path.join(args.work, "crash"), free_port()
addr = f"127.0.0.1:{port}"
srv = start(data, port, log)
rc, out, err = cli(addr, *SWEEP, "-o", "json")
sid = json.loads(out.splitlines()[0])["id"] if rc == 0 else ""
expect(rc == 0 and sid, f"the sweep is submitted: rc={rc} {err.strip()[:160]}")
kills, bad_integrity, t0 = 0, [], time.time()
while kills < args.kills:
    marks, waited, polls = progress_marks(data), time.time(), 0
    while progress_marks(data) == marks and time.time() - waited < 300:
        polls += 1
        if polls % 20 == 0 and sweep_state(addr, sid) == "COMPLETED":
            break
        time.sleep(0.05)
    time.sleep(rng.uniform(0.0, 1.5))
    srv.send_signal(signal.SIGKILL)
    srv.wait()
    kills += 1
    if (r := integrity(data)) != "ok":
        bad_integrity.append(r)
    srv = start(data, port, log)
    if sweep_state(addr, sid) == "COMPLETED":
        print(f"the sweep completed after {kills} kills; submitting it again would only find it", flush=True)
        break
cli(addr, "watch", sid, "-o", "json", timeout=1800)
wall = time.time() - t0
expect(kills >= min(args.kills, 5), f"{kills} kill -9 during the sweep ({wall:.0f} s in all, {ref_wall:.0f} s uninterrupted)")
expect(not bad_integrity, f"integrity_check ok after every kill: {bad_integrity[:3]}")
expect(sweep_state(addr, sid) == "COMPLETED", f"the sweep completes: {sweep_state(addr, sid)}")
jobs = all_jobs(addr)
not_done = [(j["id"], j["state"]) for j in jobs if j.get("state") != "COMPLETED"]
expect(jobs and not not_done, f"every one of its {len(jobs)} jobs is COMPLETED: {not_done[:5]}")
got = points(addr)
expect(got == reference, f"every Q_D* point equals the uninterrupted sweep's bit for bit: {got} vs {reference}")
srv.send_signal(signal.SIGTERM)
rc = srv.wait(timeout=120)
expect(rc == 0, f"the last server drains and exits 0: rc={rc}")
left = [os.path.join(d, f) for d, _, fs in os.walk(data) for f in fs if ".tmp-" in f]
expect(not left, f"no temporary files left: {left[:5]}")
expect(integrity(data) == "ok", "integrity_check at the end")
finish()
