#!/usr/bin/env python3
"""Gravity, collision and Q_D* benchmarks; writes the section between the markers
<!-- bodies:begin --> and <!-- bodies:end --> of docs/benchmarks.md (and docs/benchmarks_bodies.json).

    /usr/bin/python3 tests/bench/run_body_benchmarks.py [--build build] [--only gravity,qdstar,memory]
        [--qdstar "R:N:speed:angle,..."]   # Q_D* searches to run (default: the table below)
        [--only evrard --evrard 1000,4000,16000]   # Evrard collapse against its 1D reference
        [--threads N] [--rows-out F] [--rows-in F]  # Q_D* streams run side by side, merged later

Every run is its own process; wall seconds and peak RSS (wait4) are per process.
"""
import argparse, json, math, os, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BEGIN, END = "<!-- bodies:begin -->", "<!-- bodies:end -->"


def run_rss(args):
    """Run, return (stdout, stderr, wall, rc, peak RSS MiB)."""
    t0 = time.time()
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Read pipes on the side so that a chatty child cannot block.
    import threading
    bufs = {"out": "", "err": ""}
    def rd(name, f):
        bufs[name] = f.read()
    ts = [threading.Thread(target=rd, args=("out", p.stdout)), threading.Thread(target=rd, args=("err", p.stderr))]
    for t in ts: t.start()
    _, status, ru = os.wait4(p.pid, 0)
    for t in ts: t.join()
    return bufs["out"], bufs["err"], time.time() - t0, os.waitstatus_to_exitcode(status), ru.ru_maxrss / 1024.0


def gravity(build):
    exe = os.path.join(build, "tests/bench/qdstar_bench_gravity")
    rows = []
    for n in (10000, 30000, 100000, 300000, 1000000):
        out, _, _, _, rss = run_rss([exe, str(n), "uniform"])
        rec = json.loads(out.strip().splitlines()[-1]); rec["rss_mib"] = rss; rows.append(rec)
        print("gravity", rec, file=sys.stderr, flush=True)
    out, _, _, _, rss = run_rss([exe, "100000", "plummer"])
    rec = json.loads(out.strip().splitlines()[-1]); rec["rss_mib"] = rss; rows.append(rec)
    table = []
    for dist in ("uniform", "plummer"):
        for th, al in ((0.5, 0), (0.7, 0), (0.5, 2e-4), (0.7, 5e-4), (0.7, 1e-3)):
            out, _, _, _, _ = run_rss([exe, "100000", dist, str(th), str(al)])
            table.append(json.loads(out.strip().splitlines()[-1]))
    return {"scaling": rows, "criteria": table}


def run_scene(exe, scene, threads=0):
    """`qdstard run` on one scene in a temporary folder: (summary, wall, rc, peak RSS MiB); a run without
    a summary gives {"ok": False, "error": the end of its stderr}."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.json")
        json.dump(scene, open(path, "w"))
        _, err, wall, rc, rss = run_rss([exe, "run", path, "--out-dir", os.path.join(d, "out"), "--threads", str(threads)])
        try:
            s = json.load(open(os.path.join(d, "out", "summary.json")))
        except Exception:
            s = {"ok": False, "error": err[-500:]}
    return s, wall, rc, rss


def qdstar(exe, specs, threads=0, rows_out=None):
    rows = []
    for R, N, v, ang in specs:
        scene = {"name": f"qdstar_R{R}_N{N}_v{v}_a{ang}", "dimension": 3,
                 "qdstar": {"target": {"radius": R, "material": "basalt", "particles": N}, "speed": v,
                            "angle_degrees": ang}}
        s, wall, rc, rss = run_scene(exe, scene, threads)
        rec = {"radius": R, "particles": N, "speed": v, "angle": ang, "wall": wall, "rss_mib": rss, "rc": rc,
               "ok": s.get("ok"), "error": s.get("error"), "qdstar": s.get("qdstar"),
               "resolution_limited": s.get("resolution_limited"),
               "qdstar_uncertainty": s.get("qdstar_uncertainty"), "q_rd_star": s.get("q_rd_star"),
               "qdstar_log_fit": s.get("qdstar_log_fit"), "metrics": s.get("metrics", {}), "runs": s.get("runs", []),
               "physics": s.get("physics", [])}
        rec["threads"] = threads
        rows.append(rec)
        if rows_out:  # after every search, so that a stream stopped early keeps what it finished
            json.dump(rows, open(rows_out, "w"), indent=1)
        print("qdstar", {k: rec[k] for k in ("radius", "particles", "speed", "angle", "wall", "ok", "qdstar")},
              file=sys.stderr, flush=True)
    return rows


def evrard(exe, counts, threads=0):
    """Evrard collapse through the bounce (standard SPH, Courant and force factors 0.1) against the 1D
    reference the run computes itself (analysis/evrard_reference: energies and the t = 0.8 profile)."""
    rows = []
    for n in counts:
        scene = {"name": f"evrard_{n}", "dimension": 3, "t_end": 1.2, "evrard": {"particles": n},
                 "solver": {"scheme": "SPH", "cfl": 0.1, "force_factor": 0.1}}
        s, wall, _, _ = run_scene(exe, scene, threads)
        m = s.get("metrics", {})
        rec = {"particles": s.get("particles"), "wall": wall, "ok": s.get("ok"), "error": s.get("error"),
               "steps": s.get("steps")}
        for k in ("energy_relative_error_max", "initial_total_energy", "profile_l1_log_rho", "profile_l1_v_r",
                  "profile_l1_log_u"):
            rec[k] = s.get(k)
        for k in ("kinetic_max", "thermal_max", "potential_min", "reference_kinetic_max", "reference_thermal_max",
                  "reference_potential_min"):
            rec[k] = m.get(k)
        rows.append(rec)
        print("evrard", rec, file=sys.stderr, flush=True)
    return rows


def memory(build, n):
    """One collision of n target particles (unsettled lattice), two hydro + gravity steps."""
    exe = os.path.join(build, "server/qdstard")
    scene = {"name": "memory", "dimension": 3, "t_end": 1e-3,
             "collision": {"target": {"radius": 1e5, "material": "basalt", "particles": n, "settle": False},
                           "impactor": {"radius": 1e4, "material": "basalt", "settle": False},
                           "speed": 3000, "angle_degrees": 45}}
    s, wall, _, rss = run_scene(exe, scene)
    return {"particles": s.get("particles"), "wall": wall, "rss_mib": rss, "ok": s.get("ok"), "steps": s.get("steps"),
            "error": s.get("error")}


def fmt(x, p=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{p}g}"


def write(res):
    L = [BEGIN, "", "## Self-gravity: tree against the direct sum (written by tests/bench/run_body_benchmarks.py)", ""]
    if "gravity" in res:
        g = res["gravity"]
        L += ["Cost on this 2-core machine (2 threads), uniform ball unless marked; error = relative force error "
              "against the direct sum on 1,000 random targets; the field pass uses |a| of a previous pass, as a "
              "simulation step does.", "",
              "| N | distribution | build (s) | field (s) | ns per particle | median error | 99th percentile | max | peak RSS (MiB) |",
              "|---|---|---|---|---|---|---|---|---|"]
        for r in g["scaling"]:
            L.append(f"| {r['n']:,} | {r['distribution']} | {r['build_s']:.3f} | {r['field_s']:.3f} | {r['ns_per_particle']:.0f} | "
                     f"{r['err_median']:.2e} | {r['err_p99']:.2e} | {r['err_max']:.2e} | {r['rss_mib']:.0f} |")
        L += ["", "Opening criteria at 100,000 particles:", "",
              "| distribution | theta | alpha | ns per particle | median | 99th percentile | max |", "|---|---|---|---|---|---|---|"]
        for r in g["criteria"]:
            L.append(f"| {r['distribution']} | {r['theta']} | {r['alpha']:g} | {r['ns_per_particle']:.0f} | {r['err_median']:.2e} | "
                     f"{r['err_p99']:.2e} | {r['err_max']:.2e} |")
    if "qdstar" in res:
        L += ["", "## Q_D* searches (strengthless basalt)", "",
              "`qdstard run` on a `qdstar` scene; Q_D* from the linear fit with its 1-sigma uncertainty; LS12 = "
              "Leinhardt & Stewart (2012) for the same geometry (c* = 1.9 / 5); BA99 = Benz & Asphaug (1999) "
              "basalt fit (with strength).", "",
              "| R (km) | N target | v (km/s) | angle | Q_D* (J/kg) | ± | log-fit Q_D* | Q*_RD | LS12 c*=1.9 | LS12 c*=5 | Q_D* / LS12 (1.9, 5) | BA99 | runs | threads | wall (s) | settle / hydro / gravity / analysis (s) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        ba = {3000: (3.5e7, -0.38, 0.3, 1.36), 5000: (9.0e7, -0.36, 0.5, 1.36)}
        res["qdstar"].sort(key=lambda r: (r["radius"], r["speed"], -r["angle"], r["particles"]))
        for r in res["qdstar"]:
            m = r["metrics"]
            b = ba.get(r["speed"])
            ba99 = (b[0] * (r["radius"] * 100) ** b[1] + b[2] * 2.7 * (r["radius"] * 100) ** b[3]) * 1e-4 if b else None
            split = " / ".join(fmt(m.get(k), 3) for k in ("settle_seconds", "hydro_seconds", "gravity_seconds", "analysis_seconds"))
            limited = r.get("resolution_limited") or "resolution-limited" in str(r["error"])
            status = " (resolution-limited)" if limited else ("" if r["ok"] else " (failed)")
            ratio = lambda k: (r["qdstar"] / m[k]) if r.get("qdstar") and m.get(k) else None
            L.append(f"| {r['radius']/1e3:g} | {r['particles']:,} | {r['speed']/1e3:g} | {r['angle']} | {fmt(r['qdstar'])}{status} | "
                     f"{fmt(r['qdstar_uncertainty'], 2)} | {fmt(r['qdstar_log_fit'])} | {fmt(r['q_rd_star'])} | "
                     f"{fmt(m.get('ls12_qdstar_c1.9'))} | {fmt(m.get('ls12_qdstar_c5'))} | "
                     f"{fmt(ratio('ls12_qdstar_c1.9'), 2)}, {fmt(ratio('ls12_qdstar_c5'), 2)} | {fmt(ba99)} | {len(r['runs'])} | "
                     f"{r.get('threads') or 2} | {r['wall']:.0f} | {split} |")
        L += ["", "Q_D* / LS12: the ratio to each law (the issue asks for the highest resolution within a factor of 3). "
              "threads: OpenMP threads of the run (rows with 1 ran as two or three streams side by side on the 2 cores, so "
              "their wall times are not speed measurements). The discussion follows the generated block.",
              "", "Runs of each search (Q in J/kg, M_lr/M_t):", ""]
        for r in res["qdstar"]:
            runs = ", ".join(f"{fmt(x.get('q'))}: {fmt(x.get('largest_remnant_mass_fraction'), 3)}" for x in r["runs"])
            L.append(f"- R = {r['radius']/1e3:g} km, N = {r['particles']:,}, {r['speed']/1e3:g} km/s, {r['angle']} deg"
                     f"{'' if r['ok'] else ' (failed: ' + str(r['error']) + ')'}: {runs}")
    if "evrard" in res:
        L += ["", "## Evrard collapse against the 1D reference", "",
              "Standard SPH, Courant and force factors 0.1, to t = 1.2 (through the bounce). Reference: the 1D "
              "Lagrangian solution with 1000 shells that the run computes (`analysis/evrard_reference`; its "
              "extremes agree to 0.1% with independent 1D solutions matched to HydroCode1D). L1: mass-weighted "
              "over the particles at t = 0.8, against the reference at each particle's radius.", "",
              "| N | max energy error | E_kin max (ref) | E_th max (ref) | E_pot min (ref) | L1 log10 rho | L1 v_r | L1 log10 u | steps | wall (s) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
        for r in res["evrard"]:
            L.append(f"| {r['particles']} | {fmt(r['energy_relative_error_max'], 2)} | {fmt(r['kinetic_max'])} "
                     f"({fmt(r['reference_kinetic_max'])}) | {fmt(r['thermal_max'])} ({fmt(r['reference_thermal_max'])}) | "
                     f"{fmt(r['potential_min'])} ({fmt(r['reference_potential_min'])}) | {fmt(r['profile_l1_log_rho'])} | "
                     f"{fmt(r['profile_l1_v_r'])} | {fmt(r['profile_l1_log_u'])} | {r['steps']} | {r['wall']:.0f} |")
    if "memory" in res:
        m = res["memory"]
        L += ["", "## Memory of a collision (hydro + gravity)", "",
              f"A {fmt(m['particles'], 7)}-particle collision (unsettled lattice bodies, two steps): peak RSS "
              f"{m['rss_mib']:.0f} MiB ({m['rss_mib'] * 1048576 / max(1, m['particles'] or 1):.0f} bytes per particle), "
              f"{m['wall']:.0f} s, ok = {m['ok']}."]
    L += ["", END]
    path = os.path.join(ROOT, "docs/benchmarks.md")
    text = open(path).read()
    block = "\n".join(L) + "\n"
    if BEGIN in text:
        a, b = text.index(BEGIN), text.index(END) + len(END)
        text = text[:a] + block.rstrip("\n") + text[b:]
    else:
        text = text.rstrip("\n") + "\n\n" + block
    open(path, "w").write(text)
    json.dump(res, open(os.path.join(ROOT, "docs/benchmarks_bodies.json"), "w"), indent=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--only", default="gravity,qdstar,memory")
    ap.add_argument("--qdstar", default="10000:1000:3000:45,10000:2000:3000:45,10000:4000:3000:45")
    ap.add_argument("--exe", default=None, help="qdstard to run the searches with (default: BUILD/server/qdstard)")
    ap.add_argument("--evrard", default="1000,4000,16000", help="particle counts of the Evrard runs (--only evrard)")
    ap.add_argument("--threads", type=int, default=0, help="OpenMP threads per search (0 = all cores)")
    ap.add_argument("--rows-out", default=None, help="write the new Q_D* rows to this file and stop (no docs)")
    ap.add_argument("--rows-in", action="append", default=[], help="Q_D* rows (from --rows-out) to merge into the docs")
    ap.add_argument("--memory-particles", type=int, default=1000000)
    ap.add_argument("--add-summary", action="append", default=[],
                    help="summary.json of a qdstar scene run separately (e.g. the 2e4-particle search), added as a row")
    a = ap.parse_args()
    prev = os.path.join(ROOT, "docs/benchmarks_bodies.json")
    res = json.load(open(prev)) if os.path.exists(prev) else {}
    only = a.only.split(",")
    key = lambda r: (r["radius"], r["particles"], r["speed"], r["angle"])
    if "gravity" in only: res["gravity"] = gravity(a.build)
    if "qdstar" in only:
        specs = [tuple(float(x) if i == 0 else int(x) for i, x in enumerate(s.split(":"))) for s in a.qdstar.split(",")]
        new = qdstar(a.exe or os.path.join(a.build, "server/qdstard"), specs, a.threads, a.rows_out)
        if a.rows_out:  # rows only (several streams run at once); merged later with --rows-in
            return
        # Rows of other geometries stay; a row of the same geometry is replaced.
        keys = {key(r) for r in new}
        res["qdstar"] = [r for r in res.get("qdstar", []) if key(r) not in keys] + new
    if "memory" in only: res["memory"] = memory(a.build, a.memory_particles)
    if "evrard" in only:
        res["evrard"] = evrard(a.exe or os.path.join(a.build, "server/qdstard"),
                               [int(x) for x in a.evrard.split(",")], a.threads)
    for path in a.rows_in:
        rows = json.load(open(path))
        keys = {key(r) for r in rows}
        res["qdstar"] = [r for r in res.get("qdstar", []) if key(r) not in keys] + rows
    for path in a.add_summary:
        s = json.load(open(path))
        q = s["scene"]["qdstar"]
        rec = {"radius": q["target"]["radius"], "particles": q["target"]["particles"], "speed": q["speed"],
               "angle": q.get("angle_degrees", 0), "wall": s.get("wall_seconds"), "rss_mib": None, "rc": 0,
               "ok": s.get("ok"), "error": s.get("error"), "qdstar": s.get("qdstar"),
               "resolution_limited": s.get("resolution_limited"),
               "qdstar_uncertainty": s.get("qdstar_uncertainty"), "q_rd_star": s.get("q_rd_star"),
               "qdstar_log_fit": s.get("qdstar_log_fit"), "metrics": s.get("metrics", {}), "runs": s.get("runs", []),
               "physics": s.get("physics", [])}
        res.setdefault("qdstar", [])
        res["qdstar"] = [r for r in res["qdstar"] if (r["radius"], r["particles"], r["speed"], r["angle"]) !=
                         (rec["radius"], rec["particles"], rec["speed"], rec["angle"])] + [rec]
    write(res)


if __name__ == "__main__":
    main()
