#!/usr/bin/env python3
"""qdstard serve + the qdstar CLI end to end over loopback TCP (the real binaries):
submit, deduplicate, watch, complete, export a snapshot (read back with h5py, and with yt given a bounding box, where installed),
kill -9 mid-job and restart (the result equals an uninterrupted `qdstard run`, bit for bit),
SIGTERM drain (the running job is requeued, then completes after a restart), cancel, a small
Q_D* sweep and its curve, bad input (INVALID_ARGUMENT naming the field, database unchanged),
and SQLite integrity afterwards; faults found under test (F2 temporaries of an interrupted write
removed at start-up, F5 another job's checkpoint refused, F6 a fresh store beside job folders refused,
F7 FetchSnapshot refusing truncated, altered, linked and folder snapshots); TLS and mTLS with the test
CA of deploy/make_certs.sh (where openssl is installed) and the refusal of a plaintext non-loopback
listen. Standard library only (h5py optional).

Limits per user (unfinished jobs, call rate, watch streams) and 2,000 idle watch streams that must
not cost a thread each (counted in /proc), with tests/e2e/watch_many.

usage: service_test.py QDSTARD QDSTAR WORK_DIR [WATCH_MANY]
"""
import hashlib
import json
import re
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_checks import expect, finish, free_port, integrity  # noqa: E402

QDSTARD, QDSTAR, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
WATCH_MANY = sys.argv[4] if len(sys.argv) > 4 else None


class Server:
    def __init__(self, data, *extra, client=()):
        self.data, self.extra, self.client = data, extra, list(client)  # client: the CLI's TLS options
        self.port = free_port()
        self.addr = f"127.0.0.1:{self.port}"  # what the CLI connects to
        self.listen = self.addr               # what the server listens on
        self.proc = None

    def start(self):
        self.log = open(os.path.join(WORK, f"server-{self.port}-{time.time():.0f}.log"), "w")
        self.proc = subprocess.Popen([QDSTARD, "serve", "--data", self.data, "--listen", self.listen,
                                      "--workers", "1", "--threads-per-job", "2", *self.extra],
                                     stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(200):
            rc, _, _ = cli(*self.client, "list", "--limit", "1", server=self.addr, check=False)
            if rc == 0:
                return self
            time.sleep(0.1)
        raise RuntimeError("server did not start")

    def kill9(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def term(self, timeout=60):
        t0 = time.time()
        self.proc.send_signal(signal.SIGTERM)
        rc = self.proc.wait(timeout=timeout)
        return rc, time.time() - t0


def cli(*args, server=None, check=True, timeout=600):
    env = dict(os.environ)
    if server:
        env["QDSTAR_SERVER"] = server
    p = subprocess.run([QDSTAR, *args], capture_output=True, text=True, timeout=timeout, env=env)
    if check and p.returncode != 0:
        print(f"qdstar {' '.join(args)}: rc={p.returncode}\n{p.stderr}", file=sys.stderr)
    return p.returncode, p.stdout, p.stderr


def add_user(data, name, *flags):
    """`qdstard user add`: the new user's token."""
    p = subprocess.run([QDSTARD, "user", "add", name, *flags, "--data", data], capture_output=True, text=True, timeout=60)
    if p.returncode != 0:
        raise RuntimeError(f"user add {name}: {p.stderr}")
    return p.stdout.strip()


def threads_of(pid):
    with open(f"/proc/{pid}/status") as f:
        return int(next(l for l in f if l.startswith("Threads:")).split()[1])


def get_json(result):
    rc, out, _ = result
    return json.loads(out) if rc == 0 and out.strip() else {}


def get(server, job_id):
    rc, out, err = cli("get", job_id, "-o", "json", server=server)
    return json.loads(out) if rc == 0 else {"state": "ERROR", "error": err}


def wait_state(server, job_id, states, timeout=600):
    t0 = time.time()
    while time.time() - t0 < timeout:
        j = get(server, job_id)
        if j.get("state") in states:
            return j
        time.sleep(0.3)
    return get(server, job_id)


def wait_checkpointed(server, job_id, timeout=300):
    """Wait until the job runs and has written a checkpoint; the job then."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        j = get(server, job_id)
        if j.get("state") == "RUNNING" and any(e.get("kind") == "checkpoint" for e in j.get("events", [])):
            return j
        time.sleep(0.2)
    return get(server, job_id)


def scene_file(name, scene):
    path = os.path.join(WORK, name)
    with open(path, "w") as f:
        json.dump(scene, f)
    return path


def submit(server, path, *args):
    rc, out, err = cli("submit", path, "-o", "json", *args, server=server)
    return rc, (json.loads(out.splitlines()[0]) if rc == 0 and out.strip() else {}), err


def db_rows(data):
    con = sqlite3.connect(os.path.join(data, "qdstar.sqlite"))
    try:
        return {t: con.execute(f"select count(*) from {t}").fetchone()[0] for t in ("jobs", "events", "sweeps")}
    finally:
        con.close()


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
data = os.path.join(WORK, "data")

SOD = {"dimension": 1, "t_end": 0.2, "snapshots": 2, "shock_tube": {"left": {"density": 1, "velocity": 0, "pressure": 1},
       "right": {"density": 0.125, "velocity": 0, "pressure": 0.1}, "gamma": 1.4, "particles": 400}}
# A small collision (unsettled lattices) that takes several seconds: enough for checkpoints.
COLLISION = {"dimension": 3, "collision": {"target": {"radius": 10000, "material": "basalt", "particles": 1500, "settle": False},
             "impactor": {"radius": 1500, "material": "basalt", "settle": False}, "speed": 3000, "angle_degrees": 45}}

srv = Server(data, "--checkpoint-seconds", "1").start()

# --- submit, complete, deduplicate ---------------------------------------------------------------
sod = scene_file("sod.json", SOD)
rc, job, err = submit(srv.addr, sod, "--label", "case=sod")
expect(rc == 0 and job.get("id", "").startswith("job-") and job.get("state") in ("QUEUED", "RUNNING"), f"submit: rc={rc} {job} {err}")
j = wait_state(srv.addr, job["id"], ("COMPLETED", "FAILED"), 120)
expect(j.get("state") == "COMPLETED" and j.get("l1", {}).get("density", 1) < 0.05,
       f"sod completes with its summary at the top level: {j.get('state')} {j.get('l1')} {j.get('error')}")
rc, again, _ = submit(srv.addr, sod)
expect(rc == 0 and again.get("id") == job["id"] and again.get("existing") is True, f"identical scene returns the existing job: {again.get('id')} {again.get('existing')}")
rc, k1, _ = submit(srv.addr, sod, "--key", "k-1")
sod2 = scene_file("sod2.json", dict(SOD, t_end=0.1))
rc2, _, err2 = submit(srv.addr, sod2, "--key", "k-1")
expect(rc2 == 3 and "ALREADY_EXISTS" in err2, f"idempotency key reused with another scene: rc={rc2} {err2.strip()}")

# --- export a snapshot ---------------------------------------------------------------------------
snap = os.path.join(WORK, "sod_last.hdf5")
rc, _, err = cli("export", job["id"], "--out", snap, server=srv.addr)
expect(rc == 0 and os.path.getsize(snap) > 1000, f"export: rc={rc} {err.strip()}")
try:
    import h5py
    with h5py.File(snap, "r") as f:
        n = f["/Header"].attrs["NumPart_ThisFile"][0]
        expect(f["/PartType0/Coordinates"].shape == (n, 3) and abs(f["/Header"].attrs["Time"] - 0.2) < 1e-12,
               f"h5py reads the exported snapshot ({n} particles, t = {f['/Header'].attrs['Time']})")
except ImportError:
    print("h5py not installed: export read-back skipped")
try:
    import warnings
    warnings.filterwarnings("ignore")
    import numpy as np
    import yt
    yt.set_log_level(40)
    with h5py.File(snap, "r") as f:
        x = f["/PartType0/Coordinates"][:]
    ds = yt.load(snap, bounding_box=np.array([x.min(axis=0) - 1, x.max(axis=0) + 1]).T,
                 unit_base={"length": (1.0, "m"), "mass": (1.0, "kg"), "velocity": (1.0, "m/s")})
    ad = ds.all_data()
    expect(ad["PartType0", "Density"].size == len(x) and abs(float(ds.current_time) - 0.2) < 1e-9,
           f"yt loads the exported snapshot with a bounding box ({ad['PartType0', 'Density'].size} particles)")
except (ImportError, NameError):
    print("yt (python3-yt) or h5py not installed: yt read-back skipped")

# --- watch a collision to the end -----------------------------------------------------------------
col = scene_file("collision.json", COLLISION)
rc, cj, err = submit(srv.addr, col)
expect(rc == 0, f"submit collision: {err.strip()}")
t0 = time.time()
rc, out, err = cli("watch", cj["id"], "-o", "json", server=srv.addr)
lines = [json.loads(l) for l in out.splitlines() if l.strip()]
expect(rc == 0 and len(lines) >= 2, f"watch streams updates until the end: rc={rc} {len(lines)} lines {err.strip()[:200]}")
uninterrupted = get(srv.addr, cj["id"])
expect(uninterrupted.get("state") == "COMPLETED" and 0 < uninterrupted.get("largest_remnant_mass_fraction", 0) <= 1.3,
       f"collision completes: M_lr/M_t = {uninterrupted.get('largest_remnant_mass_fraction')}")
collision_wall = time.time() - t0

# --- the same scene with `qdstard run` (reference for the restart test) ----------------------------
ref_dir = os.path.join(WORK, "ref")
p = subprocess.run([QDSTARD, "run", col, "--out-dir", ref_dir, "--threads", "2"], capture_output=True, text=True, timeout=900)
ref = json.load(open(os.path.join(ref_dir, "summary.json")))
KEYS = ["largest_remnant_mass_fraction", "second_remnant_mass_fraction", "specific_impact_energy", "energy_relative_error", "steps"]
expect(all(ref[k] == uninterrupted[k] for k in KEYS), "the service's result equals `qdstard run` bit for bit: " +
       ", ".join(f"{k} {ref[k]!r} vs {uninterrupted[k]!r}" for k in KEYS))

# --- kill -9 mid-job, restart, same result ---------------------------------------------------------
col2 = scene_file("collision2.json", dict(COLLISION, name="restart"))
rc, kj, _ = submit(srv.addr, col2)
j = wait_checkpointed(srv.addr, kj["id"])
expect(j.get("state") == "RUNNING", f"job running with a checkpoint before the kill: {j.get('state')}")
srv.kill9()
expect(integrity(data) == "ok", "integrity_check after kill -9")
# What a kill -9 in the middle of a checkpoint write leaves (F2): removed at the next start.
gone = subprocess.Popen(["true"])
gone.wait()
orphan = os.path.join(data, "jobs", kj["id"], f".checkpoint.h5.tmp-{gone.pid}")
open(orphan, "w").write("partial")
srv = Server(data, "--checkpoint-seconds", "1").start()
expect(not os.path.exists(orphan), "the temporary file of an interrupted checkpoint write is removed at start-up")
j = wait_state(srv.addr, kj["id"], ("COMPLETED", "FAILED"), 600)
resumed = any("resumed" in e.get("message", "") or e.get("kind") == "restart" for e in j.get("events", []))
ref2_dir = os.path.join(WORK, "ref2")
subprocess.run([QDSTARD, "run", col2, "--out-dir", ref2_dir, "--threads", "2"], capture_output=True, text=True, timeout=900)
ref2 = json.load(open(os.path.join(ref2_dir, "summary.json")))
expect(j.get("state") == "COMPLETED" and resumed and all(ref2[k] == j.get(k) for k in KEYS),
       f"after kill -9 and a restart the job resumes and matches an uninterrupted run bit for bit: {j.get('state')} resumed={resumed} " +
       ", ".join(f"{k} {ref2[k]!r} vs {j.get(k)!r}" for k in KEYS))
notes = (j.get("provenance") or {}).get("notes", [])
expect(j.get("physics") == ref2.get("physics") and any(n.startswith("resumed from a checkpoint") for n in notes)
       and not any("resumed" in n for n in ref2.get("provenance", {}).get("notes", [])),
       f"the resumed job's physics reads as the uninterrupted run's; the resumption is in its provenance: {notes[:2]}")

# --- SIGTERM drain -------------------------------------------------------------------------------
col3 = scene_file("collision3.json", dict(COLLISION, name="drain"))
rc, dj, _ = submit(srv.addr, col3)
wait_state(srv.addr, dj["id"], ("RUNNING",), 120)
time.sleep(1.5)
rc, took = srv.term()
expect(rc == 0 and took < 30, f"SIGTERM drains and exits in {took:.1f} s with rc={rc}")
con = sqlite3.connect(os.path.join(data, "qdstar.sqlite"))
state = con.execute("select state from jobs where id = ?", (dj["id"],)).fetchone()[0]
con.close()
expect(state == "QUEUED", f"the drained job is back in the queue: {state}")
expect(integrity(data) == "ok", "integrity_check after the drain")
# The drained job's checkpoint, made stale (the layout of another version, as after an upgrade): the
# job starts again from t = 0 instead of failing.
con = sqlite3.connect(os.path.join(data, "qdstar.sqlite"))
cp_rel = con.execute("select checkpoint from jobs where id = ?", (dj["id"],)).fetchone()[0]
con.close()
expect(bool(cp_rel), "the drained job has a checkpoint")
stale = False
try:
    import h5py
    with h5py.File(os.path.join(data, cp_rel), "r+") as f:
        f.attrs["driver"] = "collision/0"
    stale = True
except ImportError:
    print("skip: h5py not installed, the stale-checkpoint restart is not checked")
srv = Server(data, "--checkpoint-seconds", "1").start()
j = wait_state(srv.addr, dj["id"], ("COMPLETED", "FAILED"), 600)
expect(j.get("state") == "COMPLETED", f"the drained job completes after the restart: {j.get('state')} {j.get('error')}")
if stale:
    expect(any("checkpoint not usable" in e.get("message", "") for e in j.get("events", [])),
           "a stale checkpoint restarts its job from t = 0 with an event saying so")

# --- another job's checkpoint copied over a drained job's (F5): unusable, the job starts from t = 0 ----
col5 = scene_file("collision5.json", dict(COLLISION, name="foreign checkpoint"))
rc, fj, _ = submit(srv.addr, col5)
wait_checkpointed(srv.addr, fj["id"])
rc, took = srv.term()
con = sqlite3.connect(os.path.join(data, "qdstar.sqlite"))
own_cp = con.execute("select checkpoint from jobs where id = ?", (fj["id"],)).fetchone()[0]
other_cp = con.execute("select checkpoint from jobs where id = ?", (kj["id"],)).fetchone()[0]
con.close()
expect(bool(own_cp) and bool(other_cp), f"both jobs have checkpoints: {own_cp!r} {other_cp!r}")
if own_cp and other_cp:
    shutil.copyfile(os.path.join(data, other_cp), os.path.join(data, own_cp))
srv = Server(data, "--checkpoint-seconds", "1").start()
j = wait_state(srv.addr, fj["id"], ("COMPLETED", "FAILED"), 600)
expect(j.get("state") == "COMPLETED" and any(f"written by {kj['id']}" in e.get("message", "") for e in j.get("events", [])),
       f"another job's checkpoint is refused with an event and the job completes from t = 0: {j.get('state')} {j.get('error')}")

# --- cancel --------------------------------------------------------------------------------------
col4 = scene_file("collision4.json", dict(COLLISION, name="cancel"))
rc, xj, _ = submit(srv.addr, col4)
wait_state(srv.addr, xj["id"], ("RUNNING",), 120)
rc, _, _ = cli("cancel", xj["id"], server=srv.addr)
j = wait_state(srv.addr, xj["id"], ("CANCELLED", "COMPLETED", "FAILED"), 60)
expect(j.get("state") == "CANCELLED", f"a running job is cancelled: {j.get('state')}")
rc, _, err = cli("cancel", xj["id"], server=srv.addr, check=False)
expect(rc == 3 and "FAILED_PRECONDITION" in err, f"cancelling a finished job: rc={rc} {err.strip()}")
rc, _, err = cli("get", "job-0000000000000000", server=srv.addr, check=False)
expect(rc == 3 and "NOT_FOUND" in err, f"unknown job: rc={rc} {err.strip()}")

# --- bad input: INVALID_ARGUMENT naming the field, nothing stored -----------------------------------
before = db_rows(data)
BAD = [
    ({"collision": {"target": {"radius": -1, "material": "basalt", "particles": 100}, "impactor": {"radius": 100}, "speed": 3000}, "dimension": 3}, "radius"),
    ({"collision": {"target": {"radius": 1e4, "material": "unobtainium", "particles": 100}, "impactor": {"radius": 100}, "speed": 3000}, "dimension": 3}, "material"),
    ({"collision": {"target": {"radius": 1e4, "material": "basalt", "particles": 100}, "impactor": {"radius": 100}, "speed": -5}, "dimension": 3}, "speed"),
    ({"collision": {"target": {"radius": 1e4, "material": "basalt", "particles": 5}, "impactor": {"radius": 100}, "speed": 3000}, "dimension": 3}, "particles"),
    ({"collision": {"target": {"radius": 1e4, "material": "basalt", "particles": 100}, "impactor": {"radius": 100}, "speed": 3000, "angle_degrees": 95}, "dimension": 3}, "angle"),
    ({"shock_tube": {"particles": 400, "gamma": 1.4, "left": {"density": -1, "pressure": 1}, "right": {"density": 1, "pressure": 1}}}, "density"),
    ({"dimension": 7, "noh": {}}, "dimension"),
    ({"solver": {"cfl": 2.0}, "noh": {}}, "cfl"),
    ({}, "scene"),
]
for i, (scene, field) in enumerate(BAD):
    path = scene_file(f"bad{i}.json", scene)
    rc, _, err = cli("submit", path, server=srv.addr, check=False)
    expect(rc == 3 and "INVALID_ARGUMENT" in err and field in err, f"bad input {i} ({field}): rc={rc} {err.strip()[:160]}")
expect(db_rows(data) == before, f"bad input leaves the database unchanged: {before} -> {db_rows(data)}")

# --- a small Q_D* sweep and its curve ----------------------------------------------------------------
t0 = time.time()
rc, out, err = cli("sweep", "--name", "e2e", "--radii", "10km", "--materials", "basalt", "--speeds", "3000",
                   "--angles", "45", "--particles", "400", "-o", "json", server=srv.addr)
sw = json.loads(out.splitlines()[0]) if rc == 0 else {}
expect(rc == 0 and sw.get("id", "").startswith("sweep-"), f"sweep submitted: rc={rc} {err.strip()[:200]}")
rc, out, err = cli("watch", sw.get("id", "x"), "-o", "json", server=srv.addr, check=False, timeout=900)
rc, out, err = cli("curve", "--material", "basalt", "--speed", "3000", "--angle", "45", "-o", "json",
                   "--plot", os.path.join(WORK, "curve.svg"), server=srv.addr)
curve = json.loads(out) if rc == 0 and out.strip() else {}
pts = curve.get("points", [])
expect(len(pts) == 1 and pts[0].get("qdstar", 0) > 0, f"curve has the sweep's Q_D* point ({time.time() - t0:.0f} s): {pts}")
expect(os.path.exists(os.path.join(WORK, "curve.svg")), "curve --plot writes the SVG")
svg = open(os.path.join(WORK, "curve.svg")).read() if os.path.exists(os.path.join(WORK, "curve.svg")) else ""
expect(all(s in svg for s in ("BA99 basalt, 3 km/s", "LS12 c*=1.9", "LS12 c*=5")) and "references" not in out,
       "the plot draws the server's reference laws; the JSON leaves their samples out")

# --- FetchSnapshot serves only the files it wrote (F7) ---------------------------------------------
def export_fails(job_id, name, why):
    out_file = os.path.join(WORK, f"refused_{name}")
    rc, _, err = cli("export", job_id, "--name", name, "--out", out_file, server=srv.addr, check=False)
    expect(rc != 0 and "DATA_LOSS" in err and not os.path.exists(out_file), f"export of {why} is refused: rc={rc} {err.strip()[:200]}")

snaps = get(srv.addr, job["id"]).get("snapshots", [])
expect(len(snaps) >= 2, f"the shock tube has two snapshots: {snaps}")
if len(snaps) >= 2:
    first = os.path.join(data, "jobs", job["id"], snaps[0])
    with open(first, "r+b") as f:
        f.truncate(os.path.getsize(first) // 2)
    export_fails(job["id"], snaps[0], "a truncated snapshot")
    second = os.path.join(data, "jobs", job["id"], snaps[1])
    os.remove(second)
    os.symlink("/etc/passwd", second)
    export_fails(job["id"], snaps[1], "a link out of the data directory")
    os.remove(second)
    os.makedirs(second)
    export_fails(job["id"], snaps[1], "a folder")
csnaps = get(srv.addr, cj["id"]).get("snapshots", [])
if csnaps:
    last = os.path.join(data, "jobs", cj["id"], csnaps[-1])
    with open(last, "r+b") as f:
        f.seek(os.path.getsize(last) // 2)
        b = f.read(1)
        f.seek(os.path.getsize(last) // 2)
        f.write(bytes([b[0] ^ 0x01]))
    export_fails(cj["id"], csnaps[-1], "a snapshot with one byte altered (same size)")

rc, took = srv.term()
expect(rc == 0, f"final SIGTERM: rc={rc} in {took:.1f} s")
expect(integrity(data) == "ok", "integrity_check at the end")
left = [os.path.join(d, f) for d, _, fs in os.walk(data) for f in fs if ".tmp-" in f]
expect(not left, f"no temporary files left in the data directory: {left[:5]}")

# --- TLS (issue 14 item 1): deploy/make_certs.sh's test CA ------------------------------------------
MAKE_CERTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "deploy", "make_certs.sh")
if shutil.which("openssl"):
    certs = os.path.join(WORK, "certs")
    subprocess.run(["bash", MAKE_CERTS, certs], check=True, capture_output=True, timeout=60)
    ca, scert, skey = (os.path.join(certs, f) for f in ("ca.pem", "server.pem", "server.key"))
    ccert, ckey = os.path.join(certs, "client.pem"), os.path.join(certs, "client.key")
    tls = ["--tls-ca", ca]
    tsrv = Server(os.path.join(WORK, "tls-data"), "--tls-cert", scert, "--tls-key", skey, client=tls).start()
    rc, tj, err = submit(tsrv.addr, sod, "--tls-ca", ca)
    j = wait_state(tsrv.addr, tj.get("id", "x"), ("COMPLETED", "FAILED"), 120) if rc == 0 else {}
    rc2, out2, _ = cli("--tls-ca", ca, "get", tj.get("id", "x"), "-o", "json", server=tsrv.addr, check=False)
    expect(rc == 0 and rc2 == 0 and json.loads(out2).get("state") == "COMPLETED",
           f"over TLS a job is submitted, run and read back: rc={rc} {err.strip()[:200]}")
    rc, _, err = cli("list", server=tsrv.addr, check=False, timeout=60)
    expect(rc == 3 and "UNAVAILABLE" in err, f"plaintext to the TLS port fails: rc={rc} {err.strip()[:200]}")
    env_ca = dict(os.environ, QDSTAR_SERVER=tsrv.addr, QDSTAR_TLS_CA=ca)
    p = subprocess.run([QDSTAR, "list", "--limit", "1"], capture_output=True, text=True, timeout=60, env=env_ca)
    expect(p.returncode == 0, f"QDSTAR_TLS_CA names the CA: rc={p.returncode} {p.stderr.strip()[:200]}")
    rc, _, err = cli("--tls", "list", server=tsrv.addr, check=False, timeout=60)
    expect(rc == 3, f"the system's roots do not trust the test CA: rc={rc} {err.strip()[:160]}")
    tsrv.term()
    msrv = Server(os.path.join(WORK, "tls-data"), "--tls-cert", scert, "--tls-key", skey, "--tls-client-ca", ca,
                  client=tls + ["--tls-cert", ccert, "--tls-key", ckey]).start()
    rc, _, err = cli("--tls-ca", ca, "list", server=msrv.addr, check=False, timeout=60)
    expect(rc == 3, f"mTLS: a client without a certificate is refused: rc={rc} {err.strip()[:160]}")
    rc, _, err = cli("--tls-ca", ca, "--tls-cert", ccert, "--tls-key", ckey, "list", server=msrv.addr, check=False)
    expect(rc == 0, f"mTLS: a client with a certificate the CA signed is served: rc={rc} {err.strip()[:160]}")
    msrv.term()

    # --- users and tokens over TLS (issue 14 item 2): each user sees only their own jobs ------------------
    adata = os.path.join(WORK, "auth-data")

    def user(*args):
        return subprocess.run([QDSTARD, "user", *args, "--data", adata], capture_output=True, text=True, timeout=60)

    p = user("add", "alice")
    alice = p.stdout.strip()
    expect(p.returncode == 0 and alice.startswith("qds_") and len(p.stdout.splitlines()) == 1,
           f"user add prints the token alone on stdout: rc={p.returncode} {p.stderr.strip()[:160]}")
    bob, root = user("add", "bob").stdout.strip(), user("add", "root", "--admin").stdout.strip()
    p = user("add", "alice")
    expect(p.returncode == 2 and "exists" in p.stderr, f"a second add of an active user is refused: rc={p.returncode}")
    p = user("add", "no/slash")
    expect(p.returncode == 2 and "user name" in p.stderr, f"a bad user name is refused: rc={p.returncode}")
    con = sqlite3.connect(os.path.join(adata, "qdstar.sqlite"))
    stored = " ".join(str(v) for row in con.execute("select * from users") for v in row)
    con.close()
    expect(all(t and t not in stored for t in (alice, bob, root)) and hashlib.sha256(alice.encode()).hexdigest() in stored,
           "the store keeps each token's SHA-256, never the token")
    # Failed tokens refill at 1 per 5 s here (default 1 per second), so that the checks of that limit
    # below do not depend on how fast this machine runs the CLI.
    asrv = Server(adata, "--tls-cert", scert, "--tls-key", skey, "--max-failed-auth-per-second", "0.2",
                  client=tls + ["--token", root]).start()
    A, B, R = tls + ["--token", alice], tls + ["--token", bob], tls + ["--token", root]

    def as_user(who, *args, check=False):
        return cli(*who, *args, server=asrv.addr, check=check, timeout=120)

    rc, out, err = as_user(A, "submit", sod, "-o", "json")
    aid = json.loads(out.splitlines()[0]).get("id", "") if rc == 0 else ""
    rc2, _, err2 = as_user(A, "watch", aid, "-o", "json")
    expect(rc == 0 and rc2 == 0 and aid.startswith("job-"),
           f"alice submits and watches her job to the end: rc={rc},{rc2} {(err + err2).strip()[:160]}")
    rc, out, _ = as_user(B, "submit", sod, "-o", "json")
    bid = json.loads(out.splitlines()[0])["id"] if rc == 0 else ""
    expect(rc == 0 and bid and bid != aid, f"bob's identical scene is his own job, not alice's: {bid} vs {aid}")
    for what, args in (("get", ["get", aid]), ("watch", ["watch", aid]),
                       ("export", ["export", aid, "--out", os.path.join(WORK, "stolen.hdf5")]), ("cancel", ["cancel", aid])):
        rc, _, err = as_user(B, *args)
        expect(rc == 3 and f"NOT_FOUND: no job {aid}" in err, f"bob's {what} of alice's job: NOT_FOUND: rc={rc} {err.strip()[:160]}")
    rc, _, err = as_user(B, "get", "job-00000000000000ff")
    expect(rc == 3 and "NOT_FOUND: no job job-00000000000000ff" in err, "an unknown id reads the same as another user's")
    expect(not os.path.exists(os.path.join(WORK, "stolen.hdf5")), "bob's export wrote no file")
    lists = {}
    for name, who in (("alice", A), ("bob", B), ("root", R)):
        rc, out, _ = as_user(who, "list", "-o", "json")
        lists[name] = {json.loads(l)["id"] for l in out.splitlines() if l.strip()} if rc == 0 else None
    expect(lists == {"alice": {aid}, "bob": {bid}, "root": {aid, bid}}, f"lists: each user their own, the admin all: {lists}")
    expect(get_json(as_user(R, "get", aid, "-o", "json")).get("owner") == "alice", "a job names its owner")
    rc, _, err = as_user(tls, "list")
    expect(rc == 3 and "UNAUTHENTICATED" in err and "--token" in err, f"no token: UNAUTHENTICATED: rc={rc} {err.strip()[:160]}")
    rc, _, err = as_user(tls + ["--token", "qds_" + "0" * 64], "list")
    expect(rc == 3 and "UNAUTHENTICATED" in err, f"an unknown token: UNAUTHENTICATED: rc={rc}")
    p = user("revoke", "bob")
    rc, _, err = as_user(B, "list")
    expect(p.returncode == 0 and rc == 3 and "UNAUTHENTICATED" in err,
           f"a revoked token stops working without a restart: rc={rc} {err.strip()[:160]}")
    rc, out, _ = as_user(A, "list", "-o", "json")
    expect(rc == 0 and aid in out, "the other users' tokens still work")
    p = user("list")
    expect(p.returncode == 0 and "revoked" in p.stdout and "admin" in p.stdout and alice not in p.stdout,
           f"user list shows roles and revocations, never tokens: {p.stdout.strip()[:300]}")
    # Missing or bad tokens are counted per client address: past the burst of 10 (refilled at 1 per
    # 5 s on this server), that address is refused before any token is looked up, a valid one
    # included; a refused call counts too, so it gets in only after a pause.
    errs = [as_user(tls + ["--token", "qds_" + "1" * 64], "list")[2] for _ in range(14)]
    limited = [e for e in errs if "RESOURCE_EXHAUSTED" in e and "--max-failed-auth-per-second" in e]
    expect("UNAUTHENTICATED" in errs[0] and len(limited) >= 2 and all("UNAUTHENTICATED" in e or e in limited for e in errs),
           f"bad tokens past the burst: RESOURCE_EXHAUSTED naming the limit ({len(limited)} of {len(errs)}): {errs[-1].strip()[:160]}")
    rc, _, err = as_user(A, "list")
    expect(rc == 3 and "RESOURCE_EXHAUSTED" in err, f"meanwhile a valid token from that address waits too: rc={rc}")
    time.sleep(6)
    rc, _, err = as_user(A, "list")
    expect(rc == 0, f"once the count has refilled, the valid token works again: rc={rc} {err.strip()[:160]}")
    asrv.term()
    with open(asrv.log.name) as f:
        log = f.read()
    expect("tokens required" in log and "reflection off" in log, "with users: tokens required, reflection off by default")
    port = free_port()
    p = subprocess.run([QDSTARD, "serve", "--data", os.path.join(WORK, "tls-data"), "--listen", f"0.0.0.0:{port}",
                        "--tls-cert", scert, "--tls-key", skey], capture_output=True, text=True, timeout=60)
    expect(p.returncode == 2 and "without users" in p.stderr,
           f"a non-loopback listen with TLS but no users refuses to start: rc={p.returncode} {p.stderr.strip()[:200]}")
    nsrv = Server(adata, "--tls-cert", scert, "--tls-key", skey, client=R)
    nsrv.listen = f"0.0.0.0:{nsrv.port}"
    nsrv.start()
    rc, _, _ = cli(*A, "list", server=nsrv.addr, check=False)
    expect(rc == 0, "with TLS and users it listens on 0.0.0.0")
    nsrv.term()
else:
    print("skip: the openssl command is not installed, TLS and tokens are not checked")
port = free_port()
p = subprocess.run([QDSTARD, "serve", "--data", os.path.join(WORK, "open-data"), "--listen", f"0.0.0.0:{port}"],
                   capture_output=True, text=True, timeout=60)
expect(p.returncode == 2 and "refusing to listen on 0.0.0.0" in p.stderr and "--insecure" in p.stderr,
       f"a non-loopback listen without TLS refuses to start: rc={p.returncode} {p.stderr.strip()[:200]}")
osrv = Server(os.path.join(WORK, "open-data"), "--insecure")
osrv.listen = f"0.0.0.0:{osrv.port}"
osrv.start()
rc, _, _ = cli("list", server=osrv.addr, check=False)
expect(rc == 0, "with --insecure it listens on 0.0.0.0 in plaintext")
osrv.term()

# --- limits per user (issue 14 item 4) ---------------------------------------------------------------
ldata = os.path.join(WORK, "limits-data")
carol, dave, lroot = add_user(ldata, "carol"), add_user(ldata, "dave"), add_user(ldata, "root", "--admin")
lsrv = Server(ldata, "--max-jobs-per-user", "2", "--max-watches-per-user", "2000", "--max-calls-per-second", "2000",
              client=["--token", lroot]).start()
C, D = ["--token", carol], ["--token", dave]
LONG = {"dimension": 3, "collision": {"target": {"radius": 10000, "material": "basalt", "particles": 20000, "settle": False},
        "impactor": {"radius": 1500, "material": "basalt", "settle": False}, "speed": 3000, "angle_degrees": 45}}
rc, long_job, err = submit(lsrv.addr, scene_file("long.json", LONG), *C)
rc2, queued_job, err2 = submit(lsrv.addr, scene_file("sod-queued.json", dict(SOD, name="queued")), *C)
rc3, _, err3 = submit(lsrv.addr, scene_file("sod-third.json", dict(SOD, name="third")), *C)
expect(rc == 0 and rc2 == 0 and rc3 == 3 and "RESOURCE_EXHAUSTED" in err3 and "--max-jobs-per-user" in err3,
       f"a user past their job limit gets RESOURCE_EXHAUSTED naming it: rc={rc},{rc2},{rc3} {err3.strip()[:200]}")
rc, dave_job, err = submit(lsrv.addr, scene_file("sod-dave.json", dict(SOD, name="dave")), *D)
expect(rc == 0, f"meanwhile another user's submission succeeds: rc={rc} {err.strip()[:160]}")
if WATCH_MANY:
    for _ in range(300):
        if get_json(cli("get", long_job.get("id", "x"), "-o", "json", "--token", lroot, server=lsrv.addr)).get("state") == "RUNNING":
            break
        time.sleep(0.2)
    time.sleep(1)
    before = threads_of(lsrv.proc.pid)
    many = subprocess.Popen([WATCH_MANY, lsrv.addr, queued_job.get("id", "x"), "2010", carol], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    report = []
    for line in many.stdout:
        if line.strip() == "ready":
            break
        report.append(line.strip())
    time.sleep(1)
    during = threads_of(lsrv.proc.pid)
    # Dave's own stream is not refused by carol's limit.
    one = subprocess.run([WATCH_MANY, lsrv.addr, dave_job.get("id", "x"), "1", dave], input="", capture_output=True,
                         text=True, timeout=120)
    many.stdin.close()
    many.wait(timeout=120)
    after = threads_of(lsrv.proc.pid)
    exhausted = [r for r in report if r.startswith("ended 8 ")]
    expect(report and report[0] == "open 2000" and exhausted and exhausted[0].split()[2] == "10" and "--max-watches-per-user" in exhausted[0],
           f"2,010 watch streams of one user: 2,000 open, 10 RESOURCE_EXHAUSTED naming the limit: {report[:3]}")
    expect(during - before < 50, f"2,000 idle watch streams do not cost a thread each: {before} threads before, {during} with them open, {after} after")
    expect(one.stdout.startswith("open 1"), f"another user's stream opens meanwhile: {one.stdout.strip()[:120]}")
else:
    print("skip: no watch_many given, idle watch streams are not counted")
for j in (long_job, queued_job, dave_job):
    cli("cancel", j.get("id", "x"), "--token", lroot, server=lsrv.addr, check=False)
rc, _ = lsrv.term()
expect(rc == 0, f"the limits server drains with rc={rc}")
rdata = os.path.join(WORK, "rate-data")
erin, frank = add_user(rdata, "erin"), add_user(rdata, "frank")
rsrv = Server(rdata, "--max-calls-per-second", "2", client=["--token", frank]).start()
codes = [cli("list", "--token", erin, server=rsrv.addr, check=False) for _ in range(16)]
refused = [e for rc, _, e in codes if rc == 3 and "RESOURCE_EXHAUSTED" in e]
rc, _, err = cli("list", "--token", frank, server=rsrv.addr, check=False)
expect(refused and "--max-calls-per-second" in refused[0] and sum(1 for c in codes if c[0] == 0) >= 10 and rc == 0,
       f"past the call rate a user gets RESOURCE_EXHAUSTED naming it ({len(refused)} of 16 refused), another is served: "
       f"{refused[0].strip()[:160] if refused else ''}")
rsrv.term()

# --- metrics (issue 14 item 5): Prometheus text on --metrics-listen -----------------------------------
def exposition_errors(text):
    """What breaks the text format 0.0.4: TYPE before samples, sample syntax, histogram buckets."""
    errors, types, buckets = [], {}, {}
    sample = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(?:[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\]|\\.)*",?)*\})? (-?[0-9.eE+]+|[+-]Inf|NaN)$')
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split(" ", 3)
            types[name] = kind
            continue
        if line.startswith("#") or not line:
            continue
        m = sample.match(line)
        if not m:
            errors.append(f"not a sample: {line!r}")
            continue
        name = m.group(1)
        base = re.sub(r"_(bucket|sum|count)$", "", name) if name not in types else name
        if base not in types:
            errors.append(f"{name}: no # TYPE before its samples")
        if name.endswith("_bucket"):
            labels = re.sub(r',?le="[^"]*"', "", m.group(2) or "")
            buckets.setdefault((base, labels), []).append(float(m.group(3)))
    for key, counts in buckets.items():
        if counts != sorted(counts):
            errors.append(f"{key}: buckets not cumulative {counts}")
    return errors


msrv = Server(data, "--metrics-listen", f"127.0.0.1:{free_port()}")
metrics_addr = msrv.extra[1]
msrv.start()
try:
    text = urllib.request.urlopen(f"http://{metrics_addr}/metrics", timeout=30).read().decode()
except OSError as e:
    text = ""
    print(f"metrics: {e}", file=sys.stderr)
errors = exposition_errors(text)
expect(text and not errors, f"the metrics endpoint serves valid Prometheus text ({len(text.splitlines())} lines): {errors[:3]}")
if shutil.which("promtool"):
    p = subprocess.run(["promtool", "check", "metrics"], input=text, capture_output=True, text=True)
    expect(p.returncode == 0, f"promtool check metrics: {p.stdout.strip()[:200]} {p.stderr.strip()[:200]}")
else:
    print("skip: promtool is not installed; the format is checked by this script only")
rc, out, _ = cli("list", "--all", "-o", "json", server=msrv.addr)
listed = {}
for line in out.splitlines():
    if line.strip():
        st = json.loads(line)["state"]
        listed[st] = listed.get(st, 0) + 1
served = {m.group(1): int(m.group(2)) for m in re.finditer(r'^qdstar_jobs\{state="(\w+)"\} (\d+)$', text, re.M)}
expect(rc == 0 and all(served.get(k, 0) == v for k, v in listed.items()) and sum(served.values()) == sum(listed.values()),
       f"the job counts of the metrics match `qdstar list`: {served} vs {listed}")
rc, _, _ = cli("get", "job-00000000000000aa", server=msrv.addr, check=False)
text = urllib.request.urlopen(f"http://{metrics_addr}/metrics", timeout=30).read().decode()
expect('qdstar_rpcs_total{method="GetJob",code="NOT_FOUND"} 1' in text, "the RPCs are counted by method and code")
msrv.term()

# --- a full disk (F8, F9, F10): a small tmpfs (root only) -------------------------------------------
full = os.path.join(WORK, "full")
os.makedirs(full, exist_ok=True)
mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=32m", "tmpfs", full], capture_output=True, text=True)
if mounted.returncode == 0:
    try:
        fsrv = Server(os.path.join(full, "data"), "--min-free-mb", "4").start()
        st = os.statvfs(full)
        filler = os.path.join(full, "filler")
        with open(filler, "wb") as f:  # leave about 6 MiB free
            f.write(b"\0" * max(0, st.f_bavail * st.f_frsize - (6 << 20)))
        filling = {"name": "fills-the-disk", "dimension": 1, "t_end": 0.2, "snapshots": 50,
                   "shock_tube": dict(SOD["shock_tube"], particles=5000)}  # about 0.5 MB a snapshot
        rc, fj, err = submit(fsrv.addr, scene_file("filling.json", filling))
        j = wait_state(fsrv.addr, fj.get("id", "x"), ("COMPLETED", "FAILED", "CANCELLED"), 300) if rc == 0 else {}
        expect(j.get("state") == "FAILED" and "no space left on device" in j.get("error", ""),
               f"a job that fills the disk fails with a reason naming the disk: {j.get('state')} {j.get('error', err)[:200]}")
        rc, _, err = cli("list", server=fsrv.addr, check=False)
        expect(rc == 0, f"on the full disk the server keeps answering: rc={rc}")
        rc, _, err = submit(fsrv.addr, sod)
        expect(rc == 3 and "RESOURCE_EXHAUSTED" in err and "no space left on device" in err and "--min-free-mb" in err,
               f"a submit on the full disk: RESOURCE_EXHAUSTED naming the disk: rc={rc} {err.strip()[:200]}")
        os.remove(filler)
        rc, ok_job, err = submit(fsrv.addr, sod)
        j = wait_state(fsrv.addr, ok_job.get("id", "x"), ("COMPLETED", "FAILED"), 120) if rc == 0 else {}
        expect(j.get("state") == "COMPLETED", f"space freed: jobs are taken and run again: {j.get('state')} {err.strip()[:160]}")
        rc, took = fsrv.term()
        expect(rc == 0, f"SIGTERM after a full disk exits 0 (F9): rc={rc} in {took:.1f} s")
        expect(integrity(os.path.join(full, "data")) == "ok", "the store on the once full disk passes integrity_check")
        # A search on a full disk: its trial fails for want of space, which is no result of the
        # physics; the search waits, RUNNING, saying why, and runs that trial again once there is room.
        ssrv = Server(os.path.join(full, "search-data"), "--min-free-mb", "0.5").start()
        st = os.statvfs(full)
        with open(filler, "wb") as f:  # about 0.8 MiB free: a submit passes, a trial's snapshot does not
            f.write(b"\0" * max(0, st.f_bavail * st.f_frsize - (800 << 10)))
        search = {"name": "search-on-a-full-disk", "dimension": 3,
                  "qdstar": {"target": {"radius": 10000, "material": "basalt", "particles": 400, "settle": False},
                             "speed": 3000, "angle_degrees": 45}}
        rc, sj, err = submit(ssrv.addr, scene_file("full-search.json", search))
        sid = sj.get("id", "x")
        expect(rc == 0, f"a search is taken with 0.8 MiB free: rc={rc} {err.strip()[:160]}")

        def trials(addr, parent):
            rc, out, _ = cli("list", "--parent", parent, "--all", "-o", "json", server=addr, check=False)
            return [json.loads(l) for l in out.splitlines() if l.strip()] if rc == 0 else []
        deadline = time.time() + 120
        while time.time() < deadline and not any(t.get("state") == "FAILED" for t in trials(ssrv.addr, sid)):
            time.sleep(0.5)
        time.sleep(6)  # a parked search is tried again every 5 s: it must stay parked
        ts, j = trials(ssrv.addr, sid), get(ssrv.addr, sid)
        waiting = [e for e in j.get("events", []) if "waiting for disk space" in e.get("message", "")]
        expect(len(ts) == 1 and ts[0].get("state") == "FAILED" and "no space left on device" in ts[0].get("error", "") and
               j.get("state") == "RUNNING" and waiting,
               f"the trial failed for the disk; the search waits, RUNNING, saying why: {[t.get('state') for t in ts]} "
               f"{j.get('state')} {[e.get('message') for e in j.get('events', [])][-2:]}")
        os.remove(filler)
        j = wait_state(ssrv.addr, sid, ("COMPLETED", "FAILED", "CANCELLED"), 600)
        ts = trials(ssrv.addr, sid)
        done = [t for t in ts if t.get("state") == "COMPLETED"]
        expect(j.get("state") == "COMPLETED" and j.get("qdstar", 0) > 0 and len(j.get("runs", [])) == len(done) == len(ts) - 1,
               f"space freed: the search runs that trial again and completes, the failed trial left out of its runs: "
               f"{j.get('state')} Q_D*={j.get('qdstar')} runs={len(j.get('runs', []))} trials={[t.get('state') for t in ts]} "
               f"{j.get('error', '')[:160]}")
        rc, took = ssrv.term()
        expect(rc == 0, f"SIGTERM after the search exits 0: rc={rc}")
    finally:
        subprocess.run(["umount", "-l", full], capture_output=True)
else:
    print(f"skip: cannot mount a tmpfs here ({mounted.stderr.strip()[:120]}): the full-disk test needs root")

# --- a fresh store beside job folders is refused at start-up (F6) ------------------------------------
orphaned = os.path.join(WORK, "orphaned")
shutil.copytree(os.path.join(data, "jobs"), os.path.join(orphaned, "jobs"))
open(os.path.join(orphaned, "qdstar.sqlite"), "w").close()
p = subprocess.run([QDSTARD, "serve", "--data", orphaned, "--listen", f"127.0.0.1:{free_port()}"], capture_output=True,
                   text=True, timeout=60)
expect(p.returncode != 0 and "missing or empty" in p.stderr and os.path.getsize(os.path.join(orphaned, "qdstar.sqlite")) == 0,
       f"a 0-byte store beside job folders is refused: rc={p.returncode} {p.stderr.strip()[:200]}")
print(f"collision job wall {collision_wall:.1f} s")
finish()
