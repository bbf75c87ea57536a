#!/usr/bin/env python3
"""The Slurm executor (issue 15) against a real single-node Slurm (deploy/slurm-local.sh, as root).

  slurm_test.py QDSTARD QDSTAR WORK

- a sweep of four small Q_D* searches (1,000-particle targets) completes through Slurm with the
  Q_D* values of the local executor, bit for bit; every trial ran as one batch job (one submission);
- qdstar cancel of a running job ends its batch job (scontrol: not running) and the job is CANCELLED;
- kill -9 of qdstard while batch jobs run, then a restart: it follows them again, every job
  completes, none was submitted twice, SQLite integrity ok;
- a batch job cancelled from outside (scancel) is requeued and resumes from its checkpoint: the
  result equals an uninterrupted run's;
- its node set DOWN under a running batch job and back (scontrol): the same, requeued and resumed;
- after the kill -9 and restart, every record of the followed jobs' journals is stored once;
- a worker that cannot start (--slurm-qdstard /nonexistent) fails its job with a reason saying so;
- --slurm-max-submissions 1 and a batch job cancelled from outside: the job fails, saying why;
- the server submits a search's next trial within 0.05 s of a trial's end (it follows the job
  folders by inotify); it prints how long a freed CPU waited for Slurm to start the next batch job;
- while a batch job runs, the server's CPU stays near zero (no busy polling).
Skipped (exit 0 with a message) where Slurm cannot be started (not root, no packages).
Standard library only.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from e2e_checks import expect, finish, free_port, integrity  # noqa: E402

QDSTARD, QDSTAR, WORK = (os.path.abspath(a) for a in sys.argv[1:4])
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
env = dict(os.environ, QDSTAR_SLURM_DIR=os.path.join(WORK, "slurm"))
started = subprocess.run(["bash", os.path.join(ROOT, "deploy", "slurm-local.sh"), "start"], env=env,
                         capture_output=True, text=True, timeout=600)
if started.returncode != 0:
    print(f"skip: a single-node Slurm cannot be started here: {started.stderr.strip()[-300:]}")
    sys.exit(0)
env["SLURM_CONF"] = os.path.join(env["QDSTAR_SLURM_DIR"], "slurm.conf")
os.environ.update(env)


class Server:
    def __init__(self, data, *extra):
        self.data, self.extra, self.port = data, extra, free_port()
        self.addr = f"127.0.0.1:{self.port}"

    def start(self):
        self.log = open(os.path.join(WORK, f"server-{self.port}-{time.time():.0f}.log"), "w")
        self.proc = subprocess.Popen([QDSTARD, "serve", "--data", self.data, "--listen", self.addr, "--checkpoint-seconds", "1",
                                      *self.extra], stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(300):
            if cli(self, "list", "--limit", "1")[0] == 0:
                return self
            time.sleep(0.1)
        raise RuntimeError("qdstard did not start")

    def term(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=120)

    def kill(self):
        self.proc.kill()
        self.proc.wait()


def cli(srv, *a, timeout=600):
    p = subprocess.run([QDSTAR, "--server", srv.addr, *a], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def get(srv, jid):
    rc, out, err = cli(srv, "get", jid, "-o", "json")
    return json.loads(out) if rc == 0 else {"state": "ERROR", "error": err}


def jobs(srv):
    rc, out, _ = cli(srv, "list", "--all", "-o", "json")
    return [json.loads(l) for l in out.splitlines() if l.strip()] if rc == 0 else []


def wait_state(srv, jid, states, timeout=900):
    deadline = time.time() + timeout
    while time.time() < deadline:
        j = get(srv, jid)
        if j.get("state") in states:
            return j
        time.sleep(0.5)
    return get(srv, jid)


def submit(srv, name, scene):
    path = os.path.join(WORK, name + ".json")
    with open(path, "w") as f:
        json.dump(scene, f)
    rc, out, err = cli(srv, "submit", path, "-o", "json")
    return json.loads(out.splitlines()[0]) if rc == 0 else {"error": err}


def slurm_state(slurm_id):
    p = subprocess.run(["scontrol", "show", "job", "-o", slurm_id], capture_output=True, text=True)
    for w in p.stdout.split():
        if w.startswith("JobState="):
            return w.split("=", 1)[1]
    return "gone"


def physics(summary):
    out = {k: v for k, v in summary.items() if k not in ("provenance", "job_id") and not k.endswith("_seconds")}
    if isinstance(out.get("metrics"), dict):
        out["metrics"] = {k: v for k, v in out["metrics"].items() if not k.endswith("_seconds")}
    return out


# QDSTAR_SLURM_SWEEP_PARTICLES (default 1000) sizes the sweep's targets, to measure Slurm's cost on
# longer trials (docs/benchmarks.md).
SWEEP = ["sweep", "--name", "slurm", "--radii", "3km,10km", "--materials", "basalt", "--speeds", "3000,5000",
         "--angles", "45", "--particles", os.environ.get("QDSTAR_SLURM_SWEEP_PARTICLES", "1000"), "-o", "json"]
LONG = {"dimension": 3, "collision": {"target": {"radius": 10000, "material": "basalt", "particles": 4000, "settle": False},
        "impactor": {"radius": 1500, "material": "basalt", "settle": False}, "speed": 3000, "angle_degrees": 45}}


def sweep_points(srv, timeout=1800):
    rc, out, err = cli(srv, *SWEEP)
    sid = json.loads(out.splitlines()[0])["id"] if rc == 0 else "x"
    cli(srv, "watch", sid, "-o", "json", timeout=timeout)
    points = {}
    for j in jobs(srv):
        if j.get("kind") == "qdstar":
            q = get(srv, j["id"])
            s = q.get("scene", {}).get("qdstar", {})
            points[(s.get("target", {}).get("radius"), s.get("speed"))] = q.get("qdstar")
    return sid, points


# --- a sweep: local, then Slurm, the same Q_D* bit for bit ------------------------------------------
t0 = time.time()
local = Server(os.path.join(WORK, "local"), "--workers", "2", "--threads-per-job", "1").start()
_, local_points = sweep_points(local)
local_wall = time.time() - t0
local.term()
t0 = time.time()
slurm = Server(os.path.join(WORK, "slurm-data"), "--executor", "slurm", "--workers", "2", "--threads-per-job", "1").start()
sid, slurm_points = sweep_points(slurm)
slurm_wall = time.time() - t0
# (3 km at 5 km/s fails alike in both at this resolution: the impactor's particle quantum is too coarse.)
expect(len(local_points) == 4 and sum(1 for v in local_points.values() if v) >= 3 and slurm_points == local_points,
       f"a sweep of four searches through Slurm: the local executor's Q_D*, bit for bit: {slurm_points} vs {local_points}")
trials = [get(slurm, j["id"]) for j in jobs(slurm) if j.get("kind") == "collision"]
expect(trials and all(t.get("executor") == "slurm" and t.get("slurm_submissions") == 1 and t.get("slurm_job_id") for t in trials),
       f"each of the {len(trials)} trials ran as one batch job: "
       f"{sorted(set((t.get('executor'), t.get('slurm_submissions')) for t in trials))}")
# The cost of Slurm is per trial (a batch job's launch, about 0.5-1 s here, and its end seen within
# 0.2 s), so on these 2-5 s trials it is tens of percent of the sweep; on trials of minutes it is not.
per_trial = (slurm_wall - local_wall) / max(1, len(trials))
print(f"sweep wall: local {local_wall:.1f} s, Slurm {slurm_wall:.1f} s ({100 * (slurm_wall / local_wall - 1):+.1f}%), "
      f"{per_trial:+.2f} s a trial over {len(trials)} trials")
expect(per_trial < 2.0, f"Slurm costs {per_trial:.2f} s a trial over the local executor (< 2 s)")


def controller_log(ids):
    """The sweep's batch jobs in slurmctld.log: submission, allocation and end times [s], by id."""
    out = {}
    for line in open(os.path.join(env["QDSTAR_SLURM_DIR"], "log", "slurmctld.log"), errors="replace"):
        m = re.match(r"\[[\d-]+T(\d+):(\d+):([\d.]+)\] (.*)", line)
        k = m and re.search(r"(submit_batch_job:|Allocate|Started|_job_complete:) JobId=(\d+)( done)?", m[4])
        if k and k[2] in ids and (k[1] != "_job_complete:" or k[3]):
            what = {"submit_batch_job:": "submit", "_job_complete:": "end"}.get(k[1], "start")
            out.setdefault(k[2], {})[what] = int(m[1]) * 3600 + int(m[2]) * 60 + float(m[3])
    return out


# Where the time goes: the server's part (a trial's end to the next submission) and Slurm's (a freed
# CPU waits for the controller's next scheduling pass, about once a second).
log = controller_log({t.get("slurm_job_id") for t in trials})
ends = sorted(v["end"] for v in log.values() if "end" in v)
subs = sorted(v["submit"] for v in log.values() if "submit" in v)
react = [min(s - e for s in subs if s >= e) for e in ends if any(0 <= s - e < 1.5 for s in subs)]
waits = [min(v["start"] for v in log.values() if v.get("start", -1) >= e) - e for e in ends
         if any(v.get("submit", 1e9) <= e + 0.3 and v.get("start", -1) >= e for v in log.values())]
react_median = sorted(react)[len(react) // 2] if react else 1e9
print(f"  the next batch job submitted {react_median:.3f} s after a trial's end (median of {len(react)}); "
      f"a freed CPU with a batch job waiting waited {sum(waits) / max(1, len(waits)):.2f} s for it "
      f"(mean of {len(waits)}, Slurm's scheduling passes)")
expect(react_median < 0.05, f"the server submits a search's next trial within 0.05 s of a trial's end: {react_median:.3f} s")

# --- the server's CPU while a batch job runs -----------------------------------------------------
j = submit(slurm, "long", LONG)
jid = j.get("id", "x")
wait_state(slurm, jid, ("RUNNING",), 120)
tick = os.sysconf("SC_CLK_TCK")


def server_cpu(pid):
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / tick


c0, w0 = server_cpu(slurm.proc.pid), time.time()
time.sleep(8)
cpu = (server_cpu(slurm.proc.pid) - c0) / (time.time() - w0)
expect(cpu < 0.02, f"while a batch job runs the server uses {100 * cpu:.2f}% of a CPU (< 2%)")

# --- scancel from outside: requeued, resumed, the uninterrupted result ----------------------------
deadline = time.time() + 300
while time.time() < deadline and not any(e.get("kind") == "checkpoint" or "checkpoint" in e.get("message", "")
                                         for e in get(slurm, jid).get("events", [])) and not get(slurm, jid).get("checkpoint"):
    if os.path.exists(os.path.join(slurm.data, "jobs", jid, "checkpoint.h5")):
        break
    time.sleep(0.2)
first = get(slurm, jid).get("slurm_job_id", "")
subprocess.run(["scancel", first], check=False)
done = wait_state(slurm, jid, ("COMPLETED", "FAILED", "CANCELLED"), 900)
resumed = any("resumed" in n for n in done.get("provenance", {}).get("notes", []))
expect(done.get("state") == "COMPLETED" and done.get("slurm_submissions") == 2 and done.get("slurm_job_id") != first and resumed,
       f"scancel from outside: requeued, a second batch job resumed it: {done.get('state')} submissions="
       f"{done.get('slurm_submissions')} resumed={resumed} {done.get('error', '')[:160]}")
ref = Server(os.path.join(WORK, "ref"), "--threads-per-job", "1").start()
rj = submit(ref, "long", LONG)
rdone = wait_state(ref, rj.get("id", "x"), ("COMPLETED", "FAILED"), 900)
ref.term()
a, b = physics(rdone), physics(done)
diff = sorted(k for k in set(a) | set(b) if k not in ("id", "state", "events", "progress", "created_at", "started_at", "finished_at",
                                                     "attempts", "executor", "slurm_job_id", "slurm_submissions", "summary",
                                                     "snapshots", "scene_hash", "scene")
              and a.get(k) != b.get(k))
expect(rdone.get("state") == "COMPLETED" and not diff, f"the resumed job's result equals an uninterrupted local run's: differs in {diff[:8]}")

# --- the node set DOWN under a running batch job, and back: requeued, resumed, the same result -----
NODE = subprocess.run(["sinfo", "-h", "-N", "-o", "%N"], capture_output=True, text=True).stdout.split()
j = submit(slurm, "node-down", dict(LONG, name="node-down"))
nid = j.get("id", "x")
wait_state(slurm, nid, ("RUNNING",), 120)
deadline = time.time() + 300
while time.time() < deadline and not os.path.exists(os.path.join(slurm.data, "jobs", nid, "checkpoint.h5")):
    time.sleep(0.2)
down_slurm = get(slurm, nid).get("slurm_job_id", "")
try:
    subprocess.run(["scontrol", "update", f"NodeName={NODE[0] if NODE else '?'}", "State=DOWN", "Reason=qdstar-test"], check=False)
    deadline = time.time() + 120
    while time.time() < deadline and slurm_state(down_slurm) in ("RUNNING", "COMPLETING"):
        time.sleep(0.5)
    killed_as = slurm_state(down_slurm)
    time.sleep(3)
finally:
    # (ReturnToService=2 has it back as soon as its slurmd answers; RESUME in case it has not.)
    subprocess.run(["scontrol", "update", f"NodeName={NODE[0] if NODE else '?'}", "State=RESUME"], check=False, capture_output=True)
nd = wait_state(slurm, nid, ("COMPLETED", "FAILED", "CANCELLED"), 900)
nd_resumed = any("resumed" in n for n in nd.get("provenance", {}).get("notes", []))
nd_diff = sorted(k for k in set(a) | set(physics(nd)) if k not in ("id", "name", "state", "events", "progress", "created_at", "started_at",
                                                                     "finished_at", "attempts", "executor", "slurm_job_id",
                                                                     "slurm_submissions", "summary", "snapshots", "scene_hash", "scene")
                 and a.get(k) != physics(nd).get(k))
expect(nd.get("state") == "COMPLETED" and nd.get("slurm_submissions") == 2 and nd_resumed and not nd_diff,
       f"its node set DOWN (batch job {killed_as}) and back: requeued, resumed, the uninterrupted result: {nd.get('state')} "
       f"submissions={nd.get('slurm_submissions')} resumed={nd_resumed} differs in {nd_diff[:8]} {nd.get('error', '')[:160]}")

# --- cancel of a running batch job -----------------------------------------------------------------
j = submit(slurm, "cancel-me", dict(LONG, name="cancel-me"))
cid = j.get("id", "x")
wait_state(slurm, cid, ("RUNNING",), 120)
time.sleep(2)
cslurm = get(slurm, cid).get("slurm_job_id", "")
cli(slurm, "cancel", cid)
c = wait_state(slurm, cid, ("COMPLETED", "FAILED", "CANCELLED"), 120)
expect(c.get("state") == "CANCELLED" and slurm_state(cslurm) not in ("RUNNING", "PENDING"),
       f"qdstar cancel ends the batch job: {c.get('state')}, Slurm {slurm_state(cslurm)}")

# --- kill -9 of the server while batch jobs run ----------------------------------------------------
ids = [submit(slurm, f"k{i}", dict(LONG, name=f"k{i}", collision=dict(LONG["collision"], speed=3000 + 100 * i))).get("id", "x")
       for i in range(2)]
for i in ids:
    wait_state(slurm, i, ("RUNNING",), 120)
time.sleep(3)
slurm.kill()
time.sleep(2)
slurm.start()
ends = [wait_state(slurm, i, ("COMPLETED", "FAILED", "CANCELLED"), 900) for i in ids]
expect(all(e.get("state") == "COMPLETED" and e.get("slurm_submissions") == 1 for e in ends),
       f"kill -9 and a restart: followed again, every job completes, none submitted twice: "
       f"{[(e.get('state'), e.get('slurm_submissions')) for e in ends]}")


def journal(data, jid, kind, key):
    try:
        lines = open(os.path.join(data, "jobs", jid, "journal.jsonl")).read().splitlines()
    except OSError:
        return []
    return [r[key] for r in map(json.loads, lines) if r.get("kind") == kind]


# What the restarted server read again from the journals is stored once: each snapshot, checkpoint
# and event of a journal shows in the job as often as in the journal.
once = []
for i, e in zip(ids, ends):
    snaps = [os.path.basename(p) for p in journal(slurm.data, i, "snapshot", "path")]
    cps, msgs = journal(slurm.data, i, "checkpoint", "path"), journal(slurm.data, i, "event", "message")
    evs = e.get("events", [])
    stored_cps = [ev for ev in evs if ev.get("kind") == "checkpoint"]
    stored_msgs = [ev.get("message") for ev in evs if ev.get("kind") == "message"]
    once.append((len(snaps), len(e.get("snapshots", [])), len(cps), len(stored_cps),
                 all(stored_msgs.count(m) == msgs.count(m) for m in msgs)))
expect(all(a and a == b and c and c == d and m for a, b, c, d, m in once),
       f"after the restart each journal record of the followed jobs is stored once "
       f"(snapshots, stored; checkpoints, stored; events): {once}")
slurm.term()
expect(integrity(slurm.data) == "ok", "the store passes integrity_check")

# --- a worker that cannot start --------------------------------------------------------------------
bad = Server(os.path.join(WORK, "bad"), "--executor", "slurm", "--slurm-qdstard", "/nonexistent/qdstard").start()
j = submit(bad, "bad", {"dimension": 1, "shock_tube": {"left": {"density": 1, "pressure": 1},
                                                        "right": {"density": 0.125, "pressure": 0.1}, "gamma": 1.4, "particles": 100}})
b = wait_state(bad, j.get("id", "x"), ("COMPLETED", "FAILED", "CANCELLED"), 120)
expect(b.get("state") == "FAILED" and "did not start" in b.get("error", "") and "/nonexistent/qdstard" in b.get("error", ""),
       f"a worker that cannot start fails its job saying so: {b.get('state')} {b.get('error', '')[:300]}")
bad.term()

# --- the submission limit: a job whose batch jobs keep ending before it does fails, saying why ----
lim = Server(os.path.join(WORK, "limit"), "--executor", "slurm", "--slurm-max-submissions", "1").start()
j = submit(lim, "limit", LONG)
lid = j.get("id", "x")
wait_state(lim, lid, ("RUNNING",), 120)
deadline = time.time() + 120
while time.time() < deadline and slurm_state(get(lim, lid).get("slurm_job_id", "")) != "RUNNING":
    time.sleep(0.2)
subprocess.run(["scancel", get(lim, lid).get("slurm_job_id", "")], check=False)
lj = wait_state(lim, lid, ("COMPLETED", "FAILED", "CANCELLED"), 300)
expect(lj.get("state") == "FAILED" and lj.get("slurm_submissions") == 1 and "--slurm-max-submissions" in lj.get("error", ""),
       f"--slurm-max-submissions 1 and its batch job cancelled from outside: FAILED, not submitted again: {lj.get('state')} "
       f"submissions={lj.get('slurm_submissions')} {lj.get('error', '')[:200]}")
lim.term()
subprocess.run(["bash", os.path.join(ROOT, "deploy", "slurm-local.sh"), "stop"], env=env, capture_output=True, timeout=120)
finish()
