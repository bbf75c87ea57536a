#!/usr/bin/env python3
"""qdstard command line: exit codes, error messages naming the field, summary.json agreeing with the
exit code. Standard library only.

usage: cli_test.py QDSTARD WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

QDSTARD, WORK = sys.argv[1], sys.argv[2]
failures = []


def run(*args, stdin=None):
    p = subprocess.run([QDSTARD, *args], input=stdin, capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def scene_file(name, text):
    path = os.path.join(WORK, name)
    with open(path, "w") as f:
        f.write(text)
    return path


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)

rc, out, _ = run("--help")
expect(rc == 0 and "run" in out and "demo" in out, f"--help: rc={rc}")
rc, out, _ = run("--version")
expect(rc == 0, f"--version: rc={rc}")
rc, _, _ = run()
expect(rc == 2, f"no subcommand: rc={rc}")
rc, _, _ = run("frobnicate")
expect(rc == 2, f"unknown subcommand: rc={rc}")
rc, _, _ = run("run", "--out", WORK)
expect(rc == 2, f"run without scene: rc={rc}")
rc, _, err = run("run", os.path.join(WORK, "missing.json"), "--out", os.path.join(WORK, "o"))
expect(rc == 2 and "cannot read" in err, f"missing scene file: rc={rc} {err!r}")
rc, _, _ = run("run", scene_file("n.json", '{"noh": {}}'), "--out", os.path.join(WORK, "o"), "--threads", "-1")
expect(rc == 2, f"negative threads: rc={rc}")

typo = scene_file("typo.json", '{"dimension": 1, "solver": {"shceme": "GSPH"}, "noh": {}}')
rc, _, err = run("run", typo, "--out", os.path.join(WORK, "typo"))
expect(rc == 2 and "solver.shceme" in err and "scheme" in err, f"typo: rc={rc} {err!r}")
expect(not os.path.exists(os.path.join(WORK, "typo")), "typo: no output directory for an invalid scene")

bad_enum = scene_file("enum.json", '{"solver": {"riemann": "HLLC"}, "noh": {}}')
rc, _, err = run("run", bad_enum, "--out", os.path.join(WORK, "enum"))
expect(rc == 2 and "solver.riemann" in err and "EXACT" in err, f"bad enum: rc={rc} {err!r}")

bad_range = scene_file("range.json", '{"dimension": 4, "noh": {}}')
rc, _, err = run("run", bad_range, "--out", os.path.join(WORK, "range"))
expect(rc == 2 and "dimension" in err, f"out of range: rc={rc} {err!r}")

tiny = ('{"name": "tiny", "dimension": 1, "t_end": 0.01, "shock_tube": {"left": {"density": 1, '
        '"velocity": 0, "pressure": 1}, "right": {"density": 0.125, "velocity": 0, "pressure": 0.1}, '
        '"particles": 64}}')
out_dir = os.path.join(WORK, "tiny")
rc, out, err = run("run", "-", "--out", out_dir, "--threads", "1", stdin=tiny)
expect(rc in (0, 3), f"tiny run: rc={rc} {err!r}")
summary_path = os.path.join(out_dir, "summary.json")
expect(os.path.exists(summary_path), "tiny run: summary.json written")
if os.path.exists(summary_path):
    with open(summary_path) as f:
        s = json.load(f)
    expect(s["ok"] == (rc == 0), f"summary ok={s['ok']} but rc={rc}")
    expect(s["scene"]["name"] == "tiny", "summary carries the scene")
    for key in ("steps", "wall_seconds", "particles", "t_end", "energy_relative_error", "final_snapshot",
                "metrics", "physics", "scene"):
        expect(key in s, f"summary key {key}")
    if rc == 3:
        expect(s.get("error") and s["error"] in err, "failed run: reason in summary and on stderr")
    else:
        expect(os.path.exists(s["final_snapshot"]), "final snapshot exists")
        expect(os.path.exists(os.path.join(out_dir, "snapshots.xdmf")), "xdmf written")
    leftovers = [n for n in os.listdir(out_dir) if n.startswith(".")]
    expect(not leftovers, f"no temporary files left: {leftovers}")

if failures:
    print(f"{len(failures)} failure(s)", file=sys.stderr)
    sys.exit(1)
shutil.rmtree(WORK, ignore_errors=True)
print("qdstard command line behaves")
