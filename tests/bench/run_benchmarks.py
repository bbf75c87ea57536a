#!/usr/bin/env python3
"""Run the qdstar hydro benchmark matrix and write docs/benchmarks.md (+ docs/benchmarks_sod.png).

    /usr/bin/python3 tests/bench/run_benchmarks.py [--bench build/tests/bench/qdstar_bench] [--quick]
        [--pysph tests/bench/pysph/results.json]   # PySPH numbers to set beside ours (same machine)

Each configuration runs in its own process (peak RSS per run). Times are wall seconds of the whole
run (setup included); ns per particle-step = wall / (particles * steps).
"""
import argparse, json, os, platform, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(bench, problem, n, **kw):
    args = [bench, problem, str(n)] + [f"{k}={v}" for k, v in kw.items()]
    out = subprocess.run(args, capture_output=True, text=True)
    line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else "{}"
    rec = json.loads(line) if line.startswith("{") else {"ok": False, "error": out.stderr.strip()}
    rec["command"] = " ".join(os.path.relpath(a, ROOT) if a == bench else a for a in args)
    print(f"  {rec['command']}: ok={rec.get('ok')} wall={rec.get('wall_seconds')} L1={rec.get('l1_density')}",
          file=sys.stderr, flush=True)
    return rec


SCHEMES = [
    ("GSPH 2nd, linear V2, exact", dict(scheme="gsph", order=2, interp="linear", riemann="exact")),
    ("GSPH 2nd, linear V2, van Leer", dict(scheme="gsph", order=2, interp="linear", riemann="vanleer")),
    ("GSPH 2nd, linear V2, acoustic", dict(scheme="gsph", order=2, interp="linear", riemann="acoustic")),
    ("GSPH 2nd, cubic V2, exact", dict(scheme="gsph", order=2, interp="cubic", riemann="exact")),
    ("GSPH 2nd, point V2, exact", dict(scheme="gsph", order=2, interp="point", riemann="exact")),
    ("GSPH 1st, linear V2, exact", dict(scheme="gsph", order=1, interp="linear", riemann="exact")),
    # The old standard SPH (its 1D eta was 1.3, now 1.75): SCHEMES[-1] stays the SPH default.
    ("SPH old (constant alpha 1, no conductivity, symmetric work)", dict(scheme="sph", av_alpha_min=1, cond=0, symwork=1)),
    ("SPH (Wendland C2, switched Monaghan AV, conductivity)", dict(scheme="sph")),
]


def table(rows, cols):
    head = "| " + " | ".join(c[0] for c in cols) + " |\n|" + "---|" * len(cols) + "\n"
    body = ""
    for r in rows:
        body += "| " + " | ".join(c[1](r) for c in cols) + " |\n"
    return head + body


STD = [("scheme", lambda r: r["label"]), ("particles", lambda r: str(r.get("particles", ""))),
       ("steps", lambda r: str(r.get("steps", ""))), ("wall s", lambda r: f"{r.get('wall_seconds', 0):.2f}"),
       ("ns / particle-step", lambda r: f"{r.get('ns_per_particle_step', 0):.0f}"),
       ("L1 rho", lambda r: f"{r.get('l1_density', 0):.3e}"), ("L1 v", lambda r: f"{r.get('l1_velocity', 0):.3e}"),
       ("L1 P", lambda r: f"{r.get('l1_pressure', 0):.3e}"), ("energy error", lambda r: f"{r.get('energy_error', 0):.1e}")]


def fit_order(rs):
    import math
    pts = [(math.log(r["particles"]), math.log(r["l1_density"])) for r in rs if r.get("ok") and r.get("l1_density", 0) > 0]
    if len(pts) < 2:
        return float("nan")
    xm = sum(p[0] for p in pts) / len(pts); ym = sum(p[1] for p in pts) / len(pts)
    sxy = sum((p[0] - xm) * (p[1] - ym) for p in pts); sxx = sum((p[0] - xm) ** 2 for p in pts)
    return -sxy / sxx


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", default=os.path.join(ROOT, "build/tests/bench/qdstar_bench"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="small sizes only (smoke test)")
    ap.add_argument("--pysph", default=os.path.join(ROOT, "tests/bench/pysph/results.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/benchmarks.md"))
    a = ap.parse_args()
    T = a.threads
    t0 = time.time()
    results = {}
    sizes = [200, 400, 800] if a.quick else [200, 400, 800, 1600, 3200]
    print("sod1d", file=sys.stderr)
    for label, kw in SCHEMES:
        results[label] = []
        for n in sizes:
            r = run(a.bench, "sod1d", n, threads=T, **kw); r["label"] = label; results[label].append(r)
    print("pysph-matched sod", file=sys.stderr)
    npy = 720 if a.quick else 7200
    match = []
    for th in (1, 2):
        for label, kw in SCHEMES[:1] + SCHEMES[-1:]:
            # This VM's speed drifts by up to 40% between runs: take the faster of two.
            rs = [run(a.bench, "sod1d", npy, threads=th, t_end=0.15, **kw) for _ in range(2)]
            r = min(rs, key=lambda x: x.get("wall_seconds", 1e99))
            r["label"] = f"{label}, {th} thread(s)"
            r["wall_seconds_runs"] = [x.get("wall_seconds") for x in rs]
            match.append(r)
    print("noh2d / noh3d / sedov3d / gresho2d / sod3d", file=sys.stderr)
    multi = []
    cases = [("noh2d", 50 if a.quick else 100), ("noh3d", 16 if a.quick else 24), ("sedov3d", 16 if a.quick else 24),
             ("gresho2d", 32 if a.quick else 64)]
    for prob, n in cases:
        for label, kw in (SCHEMES[0], SCHEMES[-1]):
            r = run(a.bench, prob, n, threads=T, **kw); r["label"] = f"{prob}: {label}"; multi.append(r)
    # Noh with a smaller smoothing length (eta = 0.8; PySPH's own Noh example chooses its h factor too).
    for label, kw in (("GSPH 2nd, cubic V2, exact, eta 0.8", dict(scheme="gsph", order=2, interp="cubic", eta=0.8)),
                      ("GSPH 2nd, linear V2, exact, eta 0.8", dict(scheme="gsph", order=2, interp="linear", eta=0.8))):
        r = run(a.bench, "noh2d", 50 if a.quick else 100, threads=T, **kw); r["label"] = f"noh2d: {label}"; multi.append(r)
    sod3d = {}
    for label, kw in (SCHEMES[0], SCHEMES[-1]):
        sod3d[label] = []
        for n in ([32, 64] if a.quick else [32, 64, 96, 128]):
            r = run(a.bench, "sod3d", n, threads=T, **kw); r["label"] = label; sod3d[label].append(r)
    print("basalt tube: effective gamma means", file=sys.stderr)
    till = []
    for mode in ("arith", "geom", "acoustic"):
        r = run(a.bench, "basalt1d", 800, threads=T, tillotson=mode); r["label"] = mode; till.append(r)
    print("memory", file=sys.stderr)
    mem = []
    for n in ([22, 47] if a.quick else [22, 47, 100]):
        r = run(a.bench, "sedov3d", n, threads=T, t_end=1e-7); r["label"] = f"sedov3d {n}^3"; mem.append(r)

    pysph = []
    if os.path.exists(a.pysph):
        with open(a.pysph) as f:
            pysph = json.load(f)
    md = []
    md.append("# qdstar benchmarks\n")
    md.append(f"Generated by `/usr/bin/python3 tests/bench/run_benchmarks.py` ({'quick' if a.quick else 'full'} matrix) on "
              f"{platform.node()} ({os.cpu_count()} cores), {time.strftime('%Y-%m-%d')}, in {time.time() - t0:.0f} s. "
              f"Threads: {T} unless stated. Wall time covers the whole run (set-up included); "
              "ns per particle-step = wall / (particles x steps). Each row's command is in the JSON dump "
              "`docs/benchmarks.json`.\n")
    md.append("## 1D Sod (t = 0.2, 8:1 equal-mass particles, L1 over |x - 0.5| < 0.45)\n")
    for label, rs in results.items():
        md.append(f"**{label}** (fitted order of L1(rho): {fit_order(rs):.2f})\n")
        md.append(table(rs, STD))
    md.append("![L1 density against wall time, 1D Sod](benchmarks_sod.png)\n")
    md.append("## Side by side with PySPH's GSPH (1D Sod, t = 0.15, 7,200 particles)\n")
    md.append("PySPH figures from `tests/bench/pysph/run_pysph.py` (Debian python3-pysph 1.0b1, its `sod_shocktube` "
              "example: same domain, particle counts, 8:1 spacing and window; its run time from its own log).\n")
    md.append(table(match, STD + [("wall s of both runs", lambda r: ", ".join(f"{w:.1f}" for w in r.get("wall_seconds_runs", [])))]))
    for p in pysph:
        md.append(f"- PySPH {p['problem']} {p['scheme']}: {p['particles']} particles, {p['steps']} steps, {p['threads']} thread(s), "
                  f"{p['wall_seconds']:.1f} s, {1000 * p['us_per_particle_step']:.0f} ns/particle-step, L1 rho {p['l1_density']:.3e} "
                  f"({p.get('l1_window', '')[:80]})\n")
    md.append("\n## 2D and 3D problems\n")
    md.append(table(multi, STD + [("metrics", lambda r: ", ".join(f"{k} {r[k]:.4g}" for k in ("shock_radius", "shock_radius_exact") if k in r))]))
    md.append("\n## 3D Sod as in SWIFT's example (x in [0, 2] periodic, gamma 5/3, t = 0.2, L1 over 0.5 < x < 1.5)\n")
    md.append("SWIFT (standard SPH, Wendland C2): L1 1.24e-2 at 73,728 particles in 15 s, 1.17e-2 at 589,824 in 199 s (2 threads).\n")
    for label, rs in sod3d.items():
        md.append(f"**{label}**\n")
        md.append(table(rs, STD))
    md.append("\n## Tillotson basalt tube: the seed's effective-gamma means against the acoustic solver\n")
    md.append("Basalt at 2 km/s onto basalt at rest, 800 particles, t = 50 us. Plateau = mean over the two shocked slabs.\n")
    ref = till[0].get("profile_density", [])
    rows = []
    for r in till:
        prof = r.get("profile_density", [])
        diff = max((abs(x - y) / y for x, y in zip(prof, ref)), default=float("nan")) if prof and ref else float("nan")
        r["maxdiff"] = diff
        rows.append(r)
    md.append(table(rows, [("Tillotson pair solver", lambda r: r["label"]), ("steps", lambda r: str(r.get("steps"))),
                           ("wall s", lambda r: f"{r.get('wall_seconds', 0):.2f}"),
                           ("plateau rho", lambda r: f"{r.get('plateau_density', 0):.2f}"),
                           ("plateau P", lambda r: f"{r.get('plateau_pressure', 0):.5g}"),
                           ("max |rho - rho_arith| / rho", lambda r: f"{r['maxdiff']:.2e}")]))
    md.append("\n## Memory (3D Sedov lattice, initialisation and a few steps)\n")
    md.append(table(mem, [("run", lambda r: r["label"]), ("particles", lambda r: str(r.get("particles"))),
                          ("peak RSS MB", lambda r: f"{r.get('peak_rss_bytes', 0) / 1e6:.0f}"),
                          ("bytes / particle", lambda r: f"{r.get('peak_rss_bytes', 0) / max(r.get('particles', 1), 1):.0f}")]))
    with open(a.out, "w") as f:
        f.write("\n".join(md))
    dump = {"sod1d": results, "pysph_match": match, "multi": multi, "sod3d": sod3d, "tillotson": till, "memory": mem}
    for r in till:
        r.pop("profile_density", None)
    with open(os.path.join(os.path.dirname(a.out), "benchmarks.json"), "w") as f:
        json.dump(dump, f, indent=1)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
        for label, rs in results.items():
            ok = [r for r in rs if r.get("ok")]
            ax[0].loglog([r["wall_seconds"] for r in ok], [r["l1_density"] for r in ok], "o-", label=label)
        ax[0].set_xlabel("wall time [s]"); ax[0].set_ylabel("L1 density"); ax[0].set_title("1D Sod, t = 0.2")
        ax[0].legend(fontsize=7); ax[0].grid(True, which="both", alpha=0.3)
        for label, rs in sod3d.items():
            ok = [r for r in rs if r.get("ok")]
            ax[1].loglog([r["wall_seconds"] for r in ok], [r["l1_density"] for r in ok], "o-", label="qdstar " + label)
        ax[1].loglog([15, 199], [1.24e-2, 1.17e-2], "k*--", label="SWIFT (reference figures)")
        ax[1].set_xlabel("wall time [s]"); ax[1].set_ylabel("L1 density"); ax[1].set_title("3D Sod (SWIFT setup)")
        ax[1].legend(fontsize=7); ax[1].grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(os.path.dirname(a.out), "benchmarks_sod.png"), dpi=110)
    except Exception as e:  # plotting is optional
        print("plot skipped:", e, file=sys.stderr)


if __name__ == "__main__":
    main()
