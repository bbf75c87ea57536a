#!/usr/bin/env python3
"""`qdstard work` (issue 15): one job run away from the store, reporting through files.

  work_test.py QDSTARD WORK

- a job folder with work.json runs to its end: end.json COMPLETED with the summary, the journal
  lists every snapshot written (name, size and SHA-256 of the file), progress.json holds the last
  progress, and no store was made;
- SIGTERM after a checkpoint: exit 130, end.json STOPPED; run again, it resumes from the checkpoint
  and its summary equals the uninterrupted run's (the provenance apart), bit for bit;
- a worker that cannot start (no work.json) exits 1 with end.json FAILED saying why; a bad job id
  exits 2.
Standard library only.
"""
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_checks import expect, finish  # noqa: E402

QDSTARD, WORK = sys.argv[1], sys.argv[2]
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
JOB = "job-00000000000000aa"
# A small collision (unsettled lattices) of several seconds: enough for checkpoints.
SCENE = {"dimension": 3, "snapshots": 2,
         "collision": {"target": {"radius": 10000, "material": "basalt", "particles": 1500, "settle": False},
                       "impactor": {"radius": 1500, "material": "basalt", "settle": False}, "speed": 3000, "angle_degrees": 45}}


def prepare(name):
    data = os.path.join(WORK, name)
    d = os.path.join(data, "jobs", JOB)
    os.makedirs(d)
    with open(os.path.join(d, "work.json"), "w") as f:
        json.dump({"id": JOB, "scene_json": json.dumps(SCENE), "checkpoint": "", "threads": 2, "checkpoint_seconds": 0.5}, f)
    return data, d


def work(data, *extra):
    return subprocess.Popen([QDSTARD, "work", "--data", data, "--job", JOB, *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def journal(d):
    path = os.path.join(d, "journal.jsonl")
    return [json.loads(l) for l in open(path)] if os.path.exists(path) else []


def physics(summary):
    """The summary without what measures the machine: the provenance and wall times (*_seconds)."""
    out = {k: v for k, v in summary.items() if k != "provenance" and not k.endswith("_seconds")}
    if isinstance(out.get("metrics"), dict):
        out["metrics"] = {k: v for k, v in out["metrics"].items() if not k.endswith("_seconds")}
    return out


# --- to its end ----------------------------------------------------------------------------------
data_a, dir_a = prepare("a")
p = work(data_a)
out, err = p.communicate(timeout=600)
end = json.load(open(os.path.join(dir_a, "end.json")))
expect(p.returncode == 0 and end.get("state") == "COMPLETED" and isinstance(end.get("summary"), dict),
       f"work runs the job to its end: rc={p.returncode} {end.get('state')} {end.get('error')} {err.strip()[-200:]}")
snaps = [r for r in journal(dir_a) if r["kind"] == "snapshot"]
files = sorted(f for f in os.listdir(dir_a) if f.startswith("snapshot_") and f.endswith(".hdf5"))
ok = [r for r in snaps if os.path.exists(os.path.join(data_a, r["path"])) and
      hashlib.sha256(open(os.path.join(data_a, r["path"]), "rb").read()).hexdigest() == r["sha256"] and
      os.path.getsize(os.path.join(data_a, r["path"])) == r["size"]]
expect(len(files) >= 2 and len(snaps) == len(files) == len(ok),
       f"the journal lists each snapshot with its size and SHA-256: {len(snaps)} records, {len(ok)} match, files {files}")
expect(any(r["kind"] == "checkpoint" for r in journal(dir_a)), "the journal records the checkpoints")
prog = json.load(open(os.path.join(dir_a, "progress.json")))
expect(int(prog.get("step", 0)) > 0, f"progress.json holds the last progress: step {prog.get('step')}")
expect(not os.path.exists(os.path.join(data_a, "qdstar.sqlite")), "work makes no store")

# --- stopped by SIGTERM, then resumed --------------------------------------------------------------
data_b, dir_b = prepare("b")
p = work(data_b)
deadline = time.time() + 300
while time.time() < deadline and not any(r["kind"] == "checkpoint" for r in journal(dir_b)) and p.poll() is None:
    time.sleep(0.05)
p.send_signal(signal.SIGTERM)
out, err = p.communicate(timeout=300)
end = json.load(open(os.path.join(dir_b, "end.json")))
expect(p.returncode == 130 and end.get("state") == "STOPPED" and os.path.exists(os.path.join(dir_b, "checkpoint.h5")),
       f"SIGTERM after a checkpoint: exit 130, end.json STOPPED: rc={p.returncode} {end.get('state')} {err.strip()[-160:]}")
p = work(data_b)
out, err = p.communicate(timeout=600)
end_b = json.load(open(os.path.join(dir_b, "end.json")))
a = json.load(open(os.path.join(dir_a, "end.json")))["summary"]
b = end_b.get("summary") or {}
diff = sorted(k for k in set(physics(a)) | set(physics(b)) if physics(a).get(k) != physics(b).get(k))
expect(p.returncode == 0 and end_b.get("state") == "COMPLETED" and not diff,
       f"run again, it resumes and ends with the uninterrupted run's summary: rc={p.returncode} {end_b.get('state')} "
       f"differs in {diff[:8]}")
expect("resum" in json.dumps(b.get("provenance", {})), f"its provenance says it resumed: {json.dumps(b.get('provenance'))[:200]}")

# --- a worker that cannot start ------------------------------------------------------------------
data_c = os.path.join(WORK, "c")
os.makedirs(os.path.join(data_c, "jobs", JOB))
p = work(data_c)
out, err = p.communicate(timeout=60)
end = json.load(open(os.path.join(data_c, "jobs", JOB, "end.json")))
expect(p.returncode == 1 and end.get("state") == "FAILED" and "could not start" in end.get("error", "") and "work.json" in end.get("error", ""),
       f"no work.json: exit 1, end.json FAILED saying why: rc={p.returncode} {end.get('error')}")
p = subprocess.run([QDSTARD, "work", "--data", data_c, "--job", "../../etc"], capture_output=True, text=True, timeout=60)
expect(p.returncode == 2 and "job id" in p.stderr, f"a bad job id: exit 2: rc={p.returncode} {p.stderr.strip()[:160]}")
finish()
