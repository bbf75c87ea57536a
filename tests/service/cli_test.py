#!/usr/bin/env python3
"""qdstard command line: exit codes (a failed run exits 4, as a failed job in qdstar), error messages
naming the field, summary.json agreeing with the exit code, --out-dir (and the deprecated --out), the
--config file. Standard library only.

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
rc, _, _ = run("run", "--out-dir", WORK)
expect(rc == 2, f"run without scene: rc={rc}")
rc, out, _ = run("run", "--help")
usage = [l for l in out.splitlines() if l.startswith("Usage:")]
expect(rc == 0 and usage and usage[0].startswith("Usage: qdstard run ") and "--out-dir" in out and "-d," in out,
       f"run --help: the program's name, not its path, and --out-dir: {out[:200]!r}")
rc, _, err = run("run", scene_file("noout.json", '{"noh": {}}'))
expect(rc == 2 and "--out-dir" in err, f"run without an output directory: rc={rc} {err!r}")

# --config: INI read by CLI11, the serve options in [serve] (deploy/qdstard.conf). A data directory
# that cannot be created makes serve stop (exit 1) right after the options were read.
HERE = os.path.dirname(os.path.abspath(__file__))
DEPLOY_CONF = os.path.join(HERE, "..", "..", "deploy", "qdstard.conf")
no_data = os.path.join(scene_file("plainfile", ""), "data")
rc, _, err = run("serve", "--config", DEPLOY_CONF, "--data", no_data)
expect(rc == 1 and "cannot open" in err, f"serve --config deploy/qdstard.conf is read: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", scene_file("bad.conf", "[serve]\nworkerz = 2\n"), "--data", no_data)
expect(rc == 2 and "workerz" in err, f"serve --config with an unknown key: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", scene_file("old.conf", "workers = 2\n"), "--data", no_data)
expect(rc == 2 and "workers" in err and "[serve]" in err, f"serve --config without [serve]: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", scene_file("range.conf", "[serve]\nworkers = 0\n"), "--data", no_data)
expect(rc == 2 and "workers" in err, f"serve --config with a value out of range: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", scene_file("cli.conf", "[serve]\nworkers = 0\n"), "--workers", "2",
                 "--data", no_data)
expect(rc == 1, f"serve: the command line overrides the config file: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", scene_file("exec.conf", "[serve]\nexecutor = cluster\n"), "--data", no_data)
expect(rc == 2 and "executor" in err and "slurm" in err, f"serve --config with an unknown executor: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", scene_file("slurm.conf", "[serve]\nexecutor = slurm\nslurm-partition = compute\n"
                                                 "slurm-cpus = 8\nslurm-max-submissions = 3\n"), "--data", no_data)
expect(rc == 1 and "cannot open" in err, f"serve --config with the Slurm options is read: rc={rc} {err!r}")
rc, _, err = run("serve", "--config", os.path.join(WORK, "missing.conf"))
expect(rc == 2 and "missing.conf" in err, f"serve --config missing file: rc={rc} {err!r}")
rc, _, err = run("run", os.path.join(WORK, "missing.json"), "--out", os.path.join(WORK, "o"))
expect(rc == 2 and "cannot read" in err and "deprecated" in err, f"missing scene file (--out, the old name): rc={rc} {err!r}")
rc, _, _ = run("run", scene_file("n.json", '{"noh": {}}'), "--out-dir", os.path.join(WORK, "o"), "--threads", "-1")
expect(rc == 2, f"negative threads: rc={rc}")

typo = scene_file("typo.json", '{"dimension": 1, "solver": {"shceme": "GSPH"}, "noh": {}}')
rc, _, err = run("run", typo, "--out-dir", os.path.join(WORK, "typo"))
expect(rc == 2 and "solver.shceme" in err and "scheme" in err, f"typo: rc={rc} {err!r}")
expect(not os.path.exists(os.path.join(WORK, "typo")), "typo: no output directory for an invalid scene")

bad_enum = scene_file("enum.json", '{"solver": {"riemann": "HLLC"}, "noh": {}}')
rc, _, err = run("run", bad_enum, "--out-dir", os.path.join(WORK, "enum"))
expect(rc == 2 and "solver.riemann" in err and "EXACT" in err, f"bad enum: rc={rc} {err!r}")

bad_range = scene_file("range.json", '{"dimension": 4, "noh": {}}')
rc, _, err = run("run", bad_range, "--out-dir", os.path.join(WORK, "range"))
expect(rc == 2 and "dimension" in err, f"out of range: rc={rc} {err!r}")

tiny = ('{"name": "tiny", "dimension": 1, "t_end": 0.01, "shock_tube": {"left": {"density": 1, '
        '"velocity": 0, "pressure": 1}, "right": {"density": 0.125, "velocity": 0, "pressure": 0.1}, '
        '"particles": 64}}')
out_dir = os.path.join(WORK, "tiny")
rc, out, err = run("run", "-", "--out-dir", out_dir, "--threads", "1", stdin=tiny)
expect(rc in (0, 4), f"tiny run: rc={rc} {err!r}")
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
    if rc == 4:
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
