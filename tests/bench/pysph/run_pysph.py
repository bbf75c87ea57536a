#!/usr/bin/python3
"""Speed/accuracy reference measurements of PySPH's GSPH scheme.

Runs two of PySPH's own gas-dynamics examples (Debian package python3-pysph,
PySPH 1.0b1) with ``--scheme gsph`` and reports, per configuration, one JSON
object: wall time of the time loop (PySPH's own "Run took" line, which
excludes setup and Cython compilation), number of steps, microseconds per
particle-step and the particle-averaged L1 error of density against the exact
solution.

    /usr/bin/python3 tests/bench/pysph/run_pysph.py            # everything
    /usr/bin/python3 tests/bench/pysph/run_pysph.py --only sod --sod-n 720
    /usr/bin/python3 tests/bench/pysph/run_pysph.py --only noh

Must run with Debian's /usr/bin/python3 (python3-pysph is installed there, not
for a pyenv python). Results are merged into results.json beside this file
(a JSON list, keyed on problem/particles/threads) and printed as JSON lines.

The examples are run in a subprocess through a three-line driver that builds
the example's Application class and calls ``app.run(argv)``: that is exactly
``/usr/bin/python3 -m pysph.examples.gas_dynamics.<name> ARGS`` minus the
example's matplotlib ``post_process()`` (which only writes 300-dpi PNGs).
"""

import argparse
import glob
import json
import math
import os
import re
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results.json")
PY = "/usr/bin/python3"

DRIVER = ("import sys; from pysph.examples.gas_dynamics.{mod} import {cls} "
          "as A; A(fname=\"{mod}\").run(sys.argv[1:])")


# --------------------------------------------------------------------------
# Exact Riemann solver (Toro, ch. 4) for the ideal-gas Euler equations.
# --------------------------------------------------------------------------
def _pressure_function(p, rho_k, p_k, c_k, g):
    """f_K(p) and its derivative for the wave on side K."""
    if p > p_k:  # shock
        a = 2.0 / ((g + 1.0) * rho_k)
        b = (g - 1.0) / (g + 1.0) * p_k
        s = math.sqrt(a / (p + b))
        f = (p - p_k) * s
        df = s * (1.0 - 0.5 * (p - p_k) / (b + p))
    else:  # rarefaction
        f = 2.0 * c_k / (g - 1.0) * ((p / p_k) ** ((g - 1.0) / (2.0 * g)) - 1.0)
        df = 1.0 / (rho_k * c_k) * (p / p_k) ** (-(g + 1.0) / (2.0 * g))
    return f, df


def riemann_star(rl, ul, pl, rr, ur, pr, g):
    cl, cr = math.sqrt(g * pl / rl), math.sqrt(g * pr / rr)
    # two-rarefaction guess, then Newton
    z = (g - 1.0) / (2.0 * g)
    p = ((cl + cr - 0.5 * (g - 1.0) * (ur - ul)) /
         (cl / pl ** z + cr / pr ** z)) ** (1.0 / z)
    for _ in range(100):
        fl, dfl = _pressure_function(p, rl, pl, cl, g)
        fr, dfr = _pressure_function(p, rr, pr, cr, g)
        pn = max(p - (fl + fr + ur - ul) / (dfl + dfr), 1e-12)
        if abs(pn - p) / (0.5 * (pn + p)) < 1e-14:
            p = pn
            break
        p = pn
    fl, _ = _pressure_function(p, rl, pl, cl, g)
    fr, _ = _pressure_function(p, rr, pr, cr, g)
    u = 0.5 * (ul + ur) + 0.5 * (fr - fl)
    return p, u


def riemann_sample(s, rl, ul, pl, rr, ur, pr, g, star):
    """(rho, u, p) at similarity coordinate s = (x - x0)/t."""
    ps, us = star
    cl, cr = math.sqrt(g * pl / rl), math.sqrt(g * pr / rr)
    gm, gp = g - 1.0, g + 1.0
    if s <= us:  # left of contact
        if ps > pl:  # left shock
            sl = ul - cl * math.sqrt(gp / (2 * g) * ps / pl + gm / (2 * g))
            if s <= sl:
                return rl, ul, pl
            r = rl * (ps / pl + gm / gp) / (gm / gp * ps / pl + 1.0)
            return r, us, ps
        shl = ul - cl
        cs = cl * (ps / pl) ** (gm / (2 * g))
        stl = us - cs
        if s <= shl:
            return rl, ul, pl
        if s > stl:
            return rl * (ps / pl) ** (1.0 / g), us, ps
        c = 2.0 / gp * (cl + 0.5 * gm * (ul - s))
        u = 2.0 / gp * (cl + 0.5 * gm * ul + s)
        r = rl * (c / cl) ** (2.0 / gm)
        return r, u, pl * (c / cl) ** (2.0 * g / gm)
    # right of contact
    if ps > pr:  # right shock
        sr = ur + cr * math.sqrt(gp / (2 * g) * ps / pr + gm / (2 * g))
        if s >= sr:
            return rr, ur, pr
        r = rr * (ps / pr + gm / gp) / (gm / gp * ps / pr + 1.0)
        return r, us, ps
    shr = ur + cr
    cs = cr * (ps / pr) ** (gm / (2 * g))
    str_ = us + cs
    if s >= shr:
        return rr, ur, pr
    if s < str_:
        return rr * (ps / pr) ** (1.0 / g), us, ps
    c = 2.0 / gp * (cr - 0.5 * gm * (ur - s))
    u = 2.0 / gp * (-cr + 0.5 * gm * ur + s)
    r = rr * (c / cr) ** (2.0 / gm)
    return r, u, pr * (c / cr) ** (2.0 * g / gm)


def sod_exact_density(x, t, x0=0.0, g=1.4,
                      left=(1.0, 0.0, 1.0), right=(0.125, 0.0, 0.1)):
    import numpy as np
    rl, ul, pl = left
    rr, ur, pr = right
    star = riemann_star(rl, ul, pl, rr, ur, pr, g)
    return np.array([riemann_sample((xi - x0) / t, rl, ul, pl, rr, ur, pr,
                                    g, star)[0] for xi in x])


def noh2d_exact_density(r, t, g=5.0 / 3.0):
    import numpy as np
    rho_post = ((g + 1.0) / (g - 1.0)) ** 2  # 16 for gamma = 5/3
    rs = 0.5 * (g - 1.0) * t  # shock speed 1/3 for gamma = 5/3
    return np.where(r < rs, rho_post, 1.0 + t / np.maximum(r, 1e-300))


# --------------------------------------------------------------------------
# Running PySPH
# --------------------------------------------------------------------------
def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except OSError:
        return None


def pysph_run(mod, cls, args, threads, openmp, outdir):
    """Run one example; returns dict with timings parsed from its log."""
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    argv = list(args) + ["-d", outdir, "-q"]
    if openmp:
        argv.insert(0, "--openmp")
    cmd = [PY, "-c", DRIVER.format(mod=mod, cls=cls)] + argv
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    la0 = loadavg()
    t0 = time.time()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True)
    wall = time.time() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-4000:])
        raise RuntimeError("PySPH run failed: " + " ".join(cmd))
    log = open(os.path.join(outdir, mod + ".log")).read()
    setup = float(re.findall(r"Setup took: ([0-9.eE+-]+) secs", log)[-1])
    run = float(re.findall(r"Run took: ([0-9.eE+-]+) secs", log)[-1])
    shown = "OMP_NUM_THREADS=%d %s" % (threads, " ".join(
        shlex.quote(c) for c in cmd))
    return dict(setup=setup, run=run, process_wall=wall,
                cpu=(r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime),
                loadavg_before=la0, loadavg_after=loadavg(), command=shown)


def final_output(outdir, mod):
    from pysph.solver.utils import load
    files = sorted(glob.glob(os.path.join(outdir, mod + "_*.hdf5")) +
                   glob.glob(os.path.join(outdir, mod + "_*.npz")),
                   key=lambda f: int(re.findall(r"_(\d+)\.", f)[-1]))
    data = load(files[-1])
    return data["solver_data"], data["arrays"]["fluid"]


def measure(problem, mod, cls, args, threads, openmp, analyse, workdir):
    import numpy as np
    # 1) warm-up: one step, compiles/loads the generated Cython extension.
    warm_dir = os.path.join(workdir, problem + "_warm")
    warm = pysph_run(mod, cls, args + ["--max-steps", "1",
                                       "--disable-output"],
                     threads, openmp, warm_dir)
    # 2) timed run: only initial and final dumps (--pfreq huge).
    out_dir = os.path.join(workdir, problem + "_run")
    res = pysph_run(mod, cls, args + ["--pfreq", "100000000"],
                    threads, openmp, out_dir)
    sd, pa = final_output(out_dir, mod)
    n = int(pa.get_number_of_particles())
    steps = int(sd["count"])
    t = float(sd["t"])
    ok = bool(np.all(np.isfinite(pa.rho)))
    rec = dict(code="pysph", problem=problem, scheme="gsph", particles=n,
               steps=steps, t_end=t, threads=threads,
               wall_seconds=round(res["run"], 3),
               us_per_particle_step=round(1e6 * res["run"] / (n * steps), 4))
    rec.update(analyse(pa, t))
    rec.update(dict(
        command=res["command"],
        dt=float(sd["dt"]) if steps else None,
        finite=ok,
        cpu_seconds_process=round(res["cpu"], 3),
        setup_seconds_warmup=round(warm["setup"], 3),
        setup_seconds=round(res["setup"], 3),
        loadavg_before=res["loadavg_before"],
        loadavg_after=res["loadavg_after"],
        pysph_version=pysph_version(),
    ))
    return rec


def pysph_version():
    import pysph
    return pysph.__version__


def analyse_sod(pa, t):
    import numpy as np
    x, rho, m = pa.x, pa.rho, pa.m
    sel = np.abs(x) < 0.45
    ex = sod_exact_density(x[sel], t)
    err = np.abs(rho[sel] - ex)
    vol = m[sel] / rho[sel]
    return dict(l1_density=float(err.mean()),
                l1_window="particles with |x| < 0.45 (interface x0 = 0, "
                          "domain [-0.5, 0.5]); mean over particles",
                l1_density_volume_weighted=float((err * vol).sum() /
                                                 vol.sum()),
                particles_in_window=int(sel.sum()))


def analyse_noh(pa, t):
    import numpy as np
    r = np.sqrt(pa.x ** 2 + pa.y ** 2)
    out = {}
    for rmax, key in ((0.5, "l1_density"), (0.4, "l1_density_r040")):
        sel = r < rmax
        err = np.abs(pa.rho[sel] - noh2d_exact_density(r[sel], t))
        out[key] = float(err.mean())
        out["particles_in_window" + ("" if rmax == 0.5 else "_r040")] = \
            int(sel.sum())
    out["l1_window"] = ("particles with r < 0.5; mean over particles. NB the "
                        "box is [-1,1]^2 with mirror walls, so at t=0.6 the "
                        "gas that should sit at 0.4 < r < 0.5 on the axes "
                        "(from r0 = r + t > 1) was never there: r < 0.4 is "
                        "the largest disc the box's inflow fills "
                        "(l1_density_r040)")
    return out


def sod_config(n_total):
    nl = int(round(n_total / 1.125))  # nr = nl * 0.125
    # The example's dt = 1e-4 is for nl = 640; a fixed dt is all GSPH offers
    # (it computes no CFL dt) and 1e-4 blows up at nl = 6400, so keep the
    # example's CFL number: dt = 1e-4 * 640 / nl.
    dt = 1e-4 * 640.0 / nl
    args = ["--scheme", "gsph", "--nl", str(nl), "--timestep", repr(dt)]
    return args


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", choices=["sod", "noh"], default=None)
    ap.add_argument("--sod-n", default="720,1440,2880,7200",
                    help="comma-separated total Sod particle counts")
    ap.add_argument("--sod-threads", type=int, default=1)
    ap.add_argument("--noh-threads", type=int, default=2)
    ap.add_argument("--keep", action="store_true",
                    help="keep the PySPH output directories")
    ap.add_argument("--no-save", action="store_true",
                    help="do not write results.json")
    opts = ap.parse_args()

    workdir = tempfile.mkdtemp(prefix="pysph_bench_")
    records = []
    try:
        if opts.only in (None, "sod"):
            for n in [int(s) for s in opts.sod_n.split(",") if s]:
                rec = measure("sod1d", "sod_shocktube", "SodShockTube",
                              sod_config(n), opts.sod_threads,
                              opts.sod_threads > 1, analyse_sod,
                              os.path.join(workdir, "sod%d" % n))
                print(json.dumps(rec), flush=True)
                records.append(rec)
        if opts.only in (None, "noh"):
            # The example hard-codes nx = ny = 100 (10,000 particles).
            rec = measure("noh2d", "noh", "NohImplosion",
                          ["--scheme", "gsph"], opts.noh_threads, True,
                          analyse_noh, os.path.join(workdir, "noh"))
            print(json.dumps(rec), flush=True)
            records.append(rec)
    finally:
        if opts.keep:
            sys.stderr.write("PySPH output kept in %s\n" % workdir)
        else:
            shutil.rmtree(workdir, ignore_errors=True)

    if not opts.no_save:
        old = []
        if os.path.exists(RESULTS):
            with open(RESULTS) as f:
                old = json.load(f)
        key = lambda r: (r["problem"], r["particles"], r["threads"])
        new_keys = {key(r) for r in records}
        merged = [r for r in old if key(r) not in new_keys] + records
        merged.sort(key=lambda r: (r["problem"], r["particles"], r["threads"]))
        with open(RESULTS, "w") as f:
            json.dump(merged, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
